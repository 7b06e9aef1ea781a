# %% [markdown]
# # Lesson 08 · Real mode: speed limits and the wire (§6)
#
# Goes with `notebooks/08-real-mode.ipynb` and `cylplan/hardware/PROTOCOL.md`. Before a plan
# is streamed to an arm, every motion is split so that no joint moves faster than its limit;
# then each joint set travels as one framed line with a CRC-16.
#
# The check runs your function in a process of its own, with numpy and Python's standard library
# but not cylplan: the `arm` it receives carries its numbers (`arm.d1`, `arm.a2`, `arm.a3`,
# `arm.d4`, `arm.q1_limits` … `arm.q4_limits`, `arm.limits`) and none of the library's methods.
# Each exercise states the CPU time the check allows for all its cases together.

# %% locked=true grade_id="imports"
import numpy as np

from cylplan.lessons import check

# %% [markdown]
# ## Exercise 1: resample a plan to the joint speed limits (2 points · the check allows 10 s of CPU time)
# `joints` is (N, 4); `max_speed` gives each joint's limit per second (rad/s, mm/s, mm/s,
# rad/s); one set is sent every 1/`rate_hz` seconds. Return joint sets that visit every planned
# set in order, on the straight joint-space lines between them, with no joint moving more than
# its `max_speed / rate_hz` from one set to the next.

# %% solution="resample"
def resample(joints, max_speed, rate_hz):
    ### BEGIN SOLUTION
    q = np.asarray(joints, dtype=float)
    allowed = np.asarray(max_speed, dtype=float) / rate_hz
    out = [q[0]]
    for a, b in zip(q[:-1], q[1:]):
        n = max(1, int(np.ceil((np.abs(b - a) / allowed).max())))
        out += [a + (b - a) * k / n for k in range(1, n + 1)]
    return np.array(out)
    ### END SOLUTION


# %% check="resample" points=2
feedback = check("resample", resample)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 2: one frame (2 points · the check allows 10 s of CPU time)
# Return the frame `$<seq>,<KIND>,<field>,…*<CRC>` followed by a newline, as bytes: the CRC is
# CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, no reflection, no final XOR) of
# the bytes between `$` and `*`, written as four upper-case hex digits.

# %% solution="frame"
def frame(seq, kind, fields):
    ### BEGIN SOLUTION
    body = ",".join([str(seq), kind, *map(str, fields)]).encode("ascii")
    crc = 0xFFFF
    for byte in body:
        crc ^= byte << 8
        for _ in range(8):
            carry = crc & 0x8000
            crc = (crc << 1) & 0xFFFF
            if carry:
                crc ^= 0x1021
    return b"$" + body + b"*" + f"{crc:04X}".encode("ascii") + b"\n"
    ### END SOLUTION


# %% check="frame" points=2
feedback = check("frame", frame)
print(feedback)
feedback.points(2)

# %% [markdown]
# ## Exercise 3: one stream to the controller (3 points · the check allows 10 s of CPU time)
# Stream `joint_sets` (N × 4: q1 rad, q2 mm, q3 mm, q4 rad) to a controller, as
# `cylplan/hardware/PROTOCOL.md` says. `send(frame)` writes one frame (bytes, from your `frame`
# above) and returns the controller's reply line, or `None` if no reply came back. Shake hands
# first (`HEL,1`; refuse a controller of another version and send nothing more), then `BEG`, then
# each set as `SET,<index>,<q1>,<q2>,<q3>,<q4>` in the wire's units (q1, q4 in millidegrees,
# q2, q3 in micrometres, rounded to integers). A reply may be lost and a frame damaged on the way
# (`NAK,…,checksum`): send it again, keeping the set's index, so that every set moves the arm
# exactly once. Any other refusal (`NAK` `estop`, `limits`, `gap`) ends the stream: stop, and
# never resume (`RES` is the operator's decision). Return the number of sets the controller
# acknowledged. The checker's controller is the emulator, with a fault or two in each case; it
# judges by what arrived and what moved.

# %% solution="stream"
def stream(send, joint_sets):
    ### BEGIN SOLUTION
    seq = 0

    def ask(kind, *fields):
        nonlocal seq
        for _attempt in range(10):
            reply = send(frame(seq, kind, fields))
            seq = (seq + 1) % 65536
            if reply is None:
                continue  # lost: send again (a SET keeps its index: it moves once)
            parts = reply.split(b"*")[0].lstrip(b"$").decode("ascii").split(",")
            if parts[1] == "NAK" and parts[-1] == "checksum":
                continue  # damaged on the way: send it again
            return parts[1], parts[2:]
        return None, []

    kind, fields = ask("HEL", 1)
    if kind != "HEL" or fields[0] != "1":
        return 0
    ask("BEG")
    done = 0
    for index, q in enumerate(joint_sets):
        wire = [round(q[0] * 180000 / np.pi), round(q[1] * 1000),
                round(q[2] * 1000), round(q[3] * 180000 / np.pi)]
        kind, _ = ask("SET", index, *wire)
        if kind != "ACK":
            break  # refused (estop, limits, gap) or the link is gone: stop
        done += 1
    return done
    ### END SOLUTION


# %% check="stream" points=3
feedback = check("stream", stream)
print(feedback)
feedback.points(3)
