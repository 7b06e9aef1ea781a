# %% [markdown]
# # 08 · Real mode: streaming the joint sets to a controller (§6)
#
# **Learning goals**
# 1. Send a planned path to an arm's controller, one joint set at a time, each acknowledged before the next.
# 2. Read commanded against measured joints.
# 3. Know what to check before a real arm moves.
#
# In the paper's real mode "each saved set is sequentially fed as command signals into the
# control system" (joint actuators, optical sensors, a PC). cylplan speaks a small line
# protocol (`cylplan/hardware/PROTOCOL.md`) that an Arduino-class board can implement: framed
# ASCII lines with a CRC, sequence numbers, acknowledgements, a joint-limit query, e-stop and
# resume. By default this notebook talks to the **emulator**, a separate process that behaves
# like the paper's controller (first-order servo per joint, quantised encoders).

# %%
import cylplan
from cylplan.widgets import HardwareCell

scene = cylplan.Scene.example("paper-six-obstacles")
result = cylplan.plan(scene, seed=0)

# %% [markdown]
# ## Where the arm is
# Change this one line for a real arm: a serial port such as `"/dev/ttyUSB0"`, or a networked
# controller such as `"socket://192.168.1.20:5000"`. On JupyterHub, Binder or any cloud kernel
# the kernel's machine has no USB port of yours: only a **networked** controller (`socket://…`)
# is reachable from there.
#
# No controller yet? `firmware/` in the repository is a reference one for an Arduino Mega 2560 with four
# step/direction drivers (a RAMPS 1.4 shield by default): it speaks this protocol, homes each joint on its
# switch and keeps every move within the joint speeds, accelerations and limits. `firmware/README.md` has the
# wiring, the one header to configure, flashing with `avrdude` or the Arduino IDE, and a first power-on
# checklist; then `URL = "/dev/ttyACM0"`.

# %%
URL = "cylplan://emulator"

# %% [markdown]
# ## Before a real arm moves
# - The workspace is clear of people and of anything the scene file does not list.
# - The scene's obstacles are where the file says, in the arm's own frame (x, y from the column's axis, mm).
# - The e-stop is within reach; the **E-stop** button below also works while the arm moves.
# - The controller's joint limits (`LIM`) match the arm; cylplan refuses any set outside them, and any step
#   faster than the joint speed limits, before sending anything.
#
# Until the box is ticked, **Stream** is a dry run: it connects, checks every set, and sends nothing.
# **E-stop** stops the arm at once and unticks the box; nothing moves again until you press
# **Clear e-stop**, tick the box again, and press **Resume** (or **Stream** to start over).

# %%
cell = HardwareCell(result, URL, rate_hz=100)
cell

# %% [markdown]
# A dry run first:

# %% tags=["nbval-check-output"]
cell.dry_run()
print("sent anything:", cell.run is not None)
print("sets ready:", len(cell.sets),
      "(the plan resampled so no joint exceeds its speed limit at 100 Hz)")

# %% [markdown]
# Now tick "the arm's workspace is clear" above (look at the arm first), then press **Stream**
# or run the next cell. Without the tick it stays a dry run and says so: code never ticks the
# box for you.

# %% tags=["nbval-check-output"]
cell.stream(wait=True)
print(cell.summary())

# %%
cell.figure()

# %% [markdown]
# Until a stream has run, the figure shows the commanded path alone. After one, it shows the
# measured joints too: the emulator's encoders lag the commands by the servo's time constant and
# are quantised to 0.01° and 0.01 mm.
#
# **From Python** the same is three lines:
# ```python
# from cylplan.hardware import connect, resample
# with connect("socket://192.168.1.20:5000") as link:
#     run = link.stream(resample(result.joints, link.max_speed, 50), rate_hz=50)
# ```
# A lost link raises `cylplan.HardwareError` naming the last acknowledged set;
# `link.stream(joints, start=that + 1)` resumes without executing any set twice.

# %%
cell.close()

# %% [markdown]
# ## Self-check
# A short quiz, not graded: answer in place and read the feedback.

# %%
from cylplan.widgets.quiz import quiz

quiz("08")
