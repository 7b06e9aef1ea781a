"""The real firmware binary: its size on each chip, and the ATmega2560 build in simavr streaming the paper's plan.

simavr runs the ELF avr-gcc built; the harness (firmware/sim) counts each axis's STEP pulses in the direction
of its DIR pin and closes each home switch where the joint really is. cylplan streams to it through
``connect("/dev/pts/N")`` like to any serial controller. Nothing here is mocked; no wall-clock time is asserted.
"""

import pathlib
import re
import shutil
import subprocess
import threading
import time

import numpy as np
import pytest

import cylplan
from cylplan.hardware import connect, resample
from cylplan.hardware import protocol as p

from .firmware_helpers import BUILD, FIRMWARE, make, missing, need_avr, start


def sizes(elf):
    """(flash, ram) in bytes from avr-size: flash = .text + .data, static RAM = .data + .bss."""
    out = subprocess.run(["avr-size", "-A", str(elf)], capture_output=True, text=True, check=True).stdout
    section = {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\w+)\s+(\d+)", out, re.M)}
    return section.get(".text", 0) + section.get(".data", 0), section.get(".data", 0) + section.get(".bss", 0)


@pytest.mark.parametrize("target, elf, flash_total, ram_total", [
    ("avr", "mega2560/cylplan.elf", 256 * 1024, 8 * 1024),
    ("core328", "core328/cylplan-core.elf", 32 * 1024, 2 * 1024),
])
def test_the_build_fits_in_half_of_the_chip(target, elf, flash_total, ram_total):
    need_avr()
    make(target)
    flash, ram = sizes(BUILD / elf)
    print(f"{elf}: flash {flash} B of {flash_total} ({100 * flash / flash_total:.1f}%), "
          f"static RAM {ram} B of {ram_total} ({100 * ram / ram_total:.1f}%)")
    assert 0 < flash <= flash_total // 2 and 0 < ram <= ram_total // 2
    quoted = f"{flash / 1000:.1f} kB of flash ({100 * flash / flash_total:.1f} %) and {ram} B of static RAM " \
             f"({100 * ram / ram_total:.1f} %)" if target == "avr" else \
        f"{flash / 1000:.1f} kB ({100 * flash / flash_total:.1f} %) and {ram} B ({100 * ram / ram_total:.1f} %)"
    assert quoted in (FIRMWARE / "README.md").read_text(), f"firmware/README.md should say: {quoted}"


@pytest.fixture
def avr():
    ctl = start("avr")
    yield ctl
    ctl.close()


def paper_plan(link, rate_hz):
    scene = cylplan.Scene.example("paper-six-obstacles")
    result = cylplan.plan(scene, seed=0)
    assert result.status == cylplan.Status.REACHED
    return resample(result.joints, link.max_speed, rate_hz)


def settle(link, still_for=20.0):
    """Wait while the controller moves. The deadline follows its progress, not the wall clock: it fails only
    when the measured joints stop changing for ``still_for`` seconds while the state still says "moving"
    (simavr may run slower than real time on a busy machine; a slow controller is not a stuck one)."""
    last, since = None, time.monotonic()
    while (status := link.status())["state"] == "moving":
        if status["measured"] != last:
            last, since = status["measured"], time.monotonic()
        assert time.monotonic() - since < still_for, f"the arm says moving but has not moved in {still_for:g} s"
        time.sleep(0.05)
    return status


def test_the_avr_streams_the_paper_plan_exactly_once_and_its_pulses_end_at_the_commanded_joints(avr):
    units = np.array(avr.config["units"])
    lo, hi = np.array(avr.config["lo"]), np.array(avr.config["hi"])
    with connect(avr.url, timeout=0.5) as link:
        assert link.name == "cylplan-avr"
        q = paper_plan(link, 50.0)
        link.approach(q[0], speed_fraction=1.0, progress=False)
        run = link.stream(q, rate_hz=50.0, progress=False)
        assert run.status == "completed"
        assert [entry[0] for entry in run.log] == list(range(len(q)))  # every set acknowledged once, in order
        status = settle(link)
        assert status["state"] == "idle" and status["last"] == len(q) - 1
    counted = avr.dump()
    wire_last = np.array(p.joints_to_wire(q[-1]))
    reached = np.array(counted["pos"]) * units  # joints integrated from the counted pulses, wire units
    assert np.all(np.abs(reached - wire_last) <= units), (reached, wire_last)
    assert np.all(np.array(counted["lowest"]) >= lo) and np.all(np.array(counted["highest"]) <= hi)
    assert sum(counted["pulses"]) > 1000  # it really moved
    time.sleep(0.3)
    assert avr.dump()["pos"] == counted["pos"]  # and stays there


def test_no_step_pulse_after_the_estop_is_answered(avr):
    with connect(avr.url, timeout=0.5) as link:
        q = paper_plan(link, 50.0)
        link.approach(q[0], speed_fraction=1.0, progress=False)
        results = {}
        streamer = threading.Thread(target=lambda: results.setdefault("run", link.stream(q, rate_hz=50.0,
                                                                                          progress=False)))
        streamer.start()
        try:
            time.sleep(1.5)
            moving = avr.dump()["pulses"]
            link.estop()
        finally:
            streamer.join(timeout=30)
        assert results["run"].status == "estopped" and 0 < results["run"].last_acknowledged < len(q) - 1
        assert link.status()["state"] == "estopped"
        time.sleep(0.5)
    counted = avr.dump()
    assert counted["est_replies"] >= 1 and counted["after_first_est"] == 0
    assert sum(counted["pulses"]) > sum(moving)  # it was moving when the e-stop came


def readme_build_lines() -> list[str]:
    from .test_documents import shell_lines

    return [line for line in shell_lines("firmware/README.md") if line.startswith("make -C firmware")]


def test_the_firmware_readme_build_lines_run_as_written(tmp_path):
    """`make -C firmware avr size` and `make -C firmware sketch`, as firmware/README.md writes them, in a copy
    of the checkout; `flash` needs a board on a USB port and is the one line not run."""
    need_avr()
    from . import doors

    repo = doors.clone(tmp_path / "clone")
    lines = readme_build_lines()
    assert lines[0] == "make -C firmware avr size" and any("flash" in line for line in lines)
    inline = "make -C firmware sketch"
    assert f"`{inline}`" in (FIRMWARE / "README.md").read_text()
    for line in [lines[0], inline]:
        done = doors.shell(line, repo, timeout=600)
        assert done.returncode == 0, f"{line}\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
        if "size" in line:
            assert (repo / "firmware" / "build" / "mega2560" / "cylplan.hex").is_file()
            assert "cylplan.elf" in done.stdout or "Program" in done.stdout or "text" in done.stdout, done.stdout
    assert (repo / "firmware" / "arduino" / "cylplan_controller" / "src").is_dir()


def test_the_power_on_handshake_line_answers_from_the_avr(avr):
    """The checklist's first line, as written, with the board's port replaced by the simulated board's pty."""
    from . import doors
    from .test_documents import inline_commands

    [line] = [c for c in inline_commands("firmware/README.md") if c.startswith("python -c") and "/dev/ttyACM0" in c]
    done = doors.shell(line.replace("/dev/ttyACM0", avr.url), doors.ROOT, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    name, rest = done.stdout.strip().split(" ", 1)
    assert name == "cylplan-avr" and "'state'" in rest


def test_the_arduino_sketch_compiles_with_arduino_mk(tmp_path):
    need_avr()
    if not (shutil.which("make") and (FIRMWARE / "arduino").exists()):
        missing("no sketch")
    if not pathlib.Path("/usr/share/arduino/Arduino.mk").exists() or \
            not pathlib.Path("/usr/share/arduino/hardware/arduino/avr/cores/arduino").exists():
        missing("Debian's arduino-mk and arduino-core-avr are not installed: the sketch is not compile-checked")
    sketch = FIRMWARE / "arduino" / "cylplan_controller"
    done = subprocess.run(["make", "-s", "-C", str(sketch), f"OBJDIR={tmp_path}/obj", "all"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert list((tmp_path / "obj").glob("cylplan_controller*.hex"))


SKETCH_COPIES = {"src/config.h": "config.h", "src/core/cylproto.c": "core/cylproto.c",
                 "src/core/cylproto.h": "core/cylproto.h", "src/core/motion.c": "core/motion.c",
                 "src/core/motion.h": "core/motion.h", "src/avr/board_avr.c": "avr/board_avr.c",
                 "src/avr/board_avr.h": "avr/board_avr.h", "src/avr/controller_avr.c": "avr/controller_avr.c",
                 "src/avr/controller_avr.h": "avr/controller_avr.h"}


def test_the_sketch_folder_holds_the_firmware_sources_as_they_are():
    """The sketch opens in the Arduino IDE as committed (no make): src/ is in git, and the same as firmware/."""
    sketch = FIRMWARE / "arduino" / "cylplan_controller"
    tracked = subprocess.run(["git", "ls-files", "src"], cwd=sketch, capture_output=True, text=True).stdout.split()
    assert sorted(tracked) == sorted(SKETCH_COPIES), tracked
    for copy, original in SKETCH_COPIES.items():
        assert (sketch / copy).read_bytes() == (FIRMWARE / original).read_bytes(), \
            f"{copy} differs from firmware/{original}: run `make -C firmware sketch` and commit"


def test_the_sketch_builds_as_the_arduino_ide_builds_it(tmp_path):
    """arduino-builder is the Arduino IDE's build engine: it compiles the sketch folder as the IDE's Verify
    does, from a copy of what git holds, with no make and no Makefile."""
    need_avr()
    builder = shutil.which("arduino-builder")
    hardware = "/usr/share/arduino/hardware"
    if not builder or not (pathlib.Path(hardware) / "arduino" / "avr" / "cores" / "arduino").is_dir():
        missing("arduino-builder and arduino-core-avr are not installed (apt-get install arduino-builder "
                "arduino-core-avr)")
    sketch = tmp_path / "cylplan_controller"
    shutil.copytree(FIRMWARE / "arduino" / "cylplan_controller", sketch,
                    ignore=shutil.ignore_patterns("Makefile", ".gitignore"))
    (tmp_path / "build").mkdir()
    done = subprocess.run([builder, "-compile", "-hardware", hardware, "-tools", f"{hardware}/tools",
                           "-tools", "/usr/share/arduino/tools", "-fqbn", "arduino:avr:mega:cpu=atmega2560",
                           "-build-path", str(tmp_path / "build"),
                           # Debian's Arduino core needs DECIMAL_DIG, which Debian's avr-libc does not define
                           # (the IDE's own toolchain on Windows and macOS does)
                           "-prefs=compiler.cpp.extra_flags=-DDECIMAL_DIG=17", str(sketch / "cylplan_controller.ino")],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "Sketch uses" in done.stdout and (tmp_path / "build" / "cylplan_controller.ino.hex").is_file()


def test_homing_takes_one_joint_at_a_time_in_order_ramps_up_and_backs_off(avr):
    """Power-on homing as the simulated board sees it: each joint's pulses in its own time span, in
    CYL_HOME_ORDER (q3, q2, q1, q4); each starts slowly (the first two pulses far apart) and speeds up; each
    reverses twice (toward the switch, back off, touch again); and ends where its switch closes."""
    with connect(avr.url, timeout=0.5) as link:  # connect waits while the controller homes
        assert link.diagnostics()["reason"] == "none" and all(link.diagnostics()["homed"])
        counted = avr.dump()
    order = sorted(range(4), key=lambda j: counted["homing_first"][j])
    assert order == [2, 1, 0, 3], counted["homing_first"]
    spans = [(counted["homing_first"][j], counted["homing_last"][j]) for j in order]
    assert all(a[1] < b[0] for a, b in zip(spans, spans[1:])), spans  # one joint at a time
    for j in range(4):
        assert counted["start_gap"][j] > 2 * counted["min_gap"][j], (j, counted["start_gap"], counted["min_gap"])
        assert counted["reversals"][j] == 2, counted["reversals"]
    assert counted["pos"] == avr.config["home"] and counted["disabled_steps"] == 0


def test_a_home_switch_that_never_closes_ends_in_an_estop_that_names_it():
    """q1's switch wire broken (the simulator never closes it): q3 and q2 home, q1 seeks over its whole range
    and gives up; the controller stays e-stopped with the joint as its reason, q4 never moves, and a stream is
    refused with the reason in words. RES homes again, and fails the same way."""
    ctl = start("avr", "--never-closes", "1")
    try:
        with connect(ctl.url, timeout=0.5) as link:
            diag = link.diagnostics()
            assert diag["reason"] == "home_q1_never_closed" and diag["homed"] == [False, True, True, False], diag
            assert link.status()["state"] == "estopped"
            counted = ctl.dump()
            assert counted["pulses"][3] == 0  # q4's turn never came
            units, lo, hi = (np.array(ctl.config[k]) for k in ("units", "lo", "hi"))
            assert counted["pulses"][0] > hi[0] - lo[0]  # q1 sought over its whole range
            with pytest.raises(cylplan.HardwareError, match="homing q1 failed: its home switch never closed"):
                link.stream([link.limits.mean(axis=1)], rate_hz=1.0, progress=False)
            with pytest.raises(cylplan.HardwareError, match="homing q1 failed"):
                link.clear_estop()
            assert link.diagnostics()["reason"] == "home_q1_never_closed"
    finally:
        ctl.close()


def test_res_after_an_estop_at_speed_homes_again_before_anything_moves(avr):
    """Steppers stopped at speed may lose steps: after such an e-stop, RES homes every joint again (the stream
    is forgotten: RES answers -1), and only then are sets taken."""
    with connect(avr.url, timeout=0.5) as link:
        lo, hi = link.limits[:, 0], link.limits[:, 1]
        near = lo + (hi - lo) * 0.02
        link.approach(near, speed_fraction=1.0, progress=False)
        streamer = threading.Thread(target=link.stream, args=([near, lo + (hi - lo) * 0.06],),
                                    kwargs={"rate_hz": 2.0, "progress": False})
        streamer.start()
        time.sleep(0.8)
        link.estop()
        streamer.join(timeout=30)
        reversals = avr.dump()["reversals"]
        link.clear_estop()  # waits while it homes
        assert link.status()["last"] == -1 and link.status()["state"] == "idle"
        counted = avr.dump()
        assert counted["pos"] == avr.config["home"]
        assert all(after >= before + 2 for after, before in zip(counted["reversals"], reversals))
        with pytest.raises(cylplan.HardwareError, match="cannot resume"):
            link.stream([near, near], rate_hz=1.0, start=1, progress=False)


def test_the_hardware_cell_says_the_arm_homed_again_after_an_estop_at_speed(avr, monkeypatch):
    """Notebook 08's cell on the simulated board: an e-stop in the middle of a stream, then Clear e-stop. The
    board homes again (its steppers were stopped at speed), and the cell says so and offers Stream, not
    Resume (the arm is at home, not where the stream stopped).

    The stream runs q2 and q3 at 90 % of their speed limit, so the board is still chasing its targets when
    the e-stop comes, however late a loaded machine sends the sets. A board that had caught up and stood
    still was stopped at rest, rightly offers Resume, and the test tries again (three times at most)."""
    from types import SimpleNamespace

    from cylplan import widgets as W

    monkeypatch.setattr(cylplan, "RUNNING_AS_TEST", False)
    t = np.arange(200)[:, None] / 199
    plan = SimpleNamespace(joints=np.array([0.05, 5.0, 5.0, -3.0]) + t * np.array([0.3, 358.2, 358.2, 0.5]))
    for attempt in range(3):
        cell = W.HardwareCell(plan, avr.url, rate_hz=50)
        try:
            cell.workspace_clear.value = True
            cell.stream()
            deadline = time.monotonic() + 120
            while not (cell.run is not None and cell.run.last_acknowledged > 40) and time.monotonic() < deadline:
                time.sleep(0.02)
            cell.estop()
            cell._thread.join(timeout=30)
            assert cell.state == "e-stopped"
            cell.clear_estop()
            said = cell.summary()
            if "press Resume" in said and attempt < 2:  # stopped at rest: not the case under test
                continue
            assert cell.state == "e-stop cleared" and "homed its joints again" in said, said
            assert "press Stream" in said and "Resume" not in said
            assert cell.link.status()["last"] == -1
            return
        finally:
            cell.close()
