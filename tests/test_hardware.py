"""The real mode over a real pty and real TCP on 127.0.0.1, to the emulator as a separate process (no mock)."""

import threading
import time

import numpy as np
import pytest
import serial
from hypothesis import given, settings
from hypothesis import strategies as st

import cylplan
from cylplan.hardware import check_stream, connect, start_emulator
from cylplan.hardware import protocol as p

ARM = cylplan.Arm()


def trajectory(n=1000):
    t = np.linspace(0, 1, n)[:, None]
    return np.array([0.5, 100.0, 100.0, 0.0]) + t * np.array([0.6, 100.0, 150.0, 0.2])


def executed(log_path):
    return [int(line.split()[1]) for line in log_path.read_text().splitlines() if line.startswith("set ")]


@pytest.fixture
def emulator(tmp_path):
    started = []

    def start(transport="tcp", **options):
        log = tmp_path / f"emulator-{len(started)}.log"
        process, url = start_emulator(options, transport=transport, log=log)
        started.append(process)
        return url, log

    yield start
    for process in started:
        process.terminate()
        process.wait(timeout=10)


# ------------------------------------------------------------------ protocol
def test_crc_check_value_and_round_trip():
    assert p.checksum(b"123456789") == 0x29B1
    frame = p.encode(7, "SET", 3, 1000, -2, 30, 4)
    assert frame.startswith(b"$7,SET,3,1000,-2,30,4*") and frame.endswith(b"\n")
    decoded = p.decode(frame)
    assert (decoded.seq, decoded.type, decoded.ints()) == (7, "SET", [3, 1000, -2, 30, 4])


@given(st.integers(0, 65535), st.lists(st.integers(-10**6, 10**6), min_size=1, max_size=5),
       st.integers(0, 200), st.integers(32, 126))
def test_any_single_damaged_byte_is_caught(seq, fields, where, byte):
    frame = bytearray(p.encode(seq, "SET", *fields))
    i = 1 + where % (len(frame) - 2)  # between '$' and the newline
    if frame[i] == byte:
        return
    frame[i] = byte
    with pytest.raises(p.ProtocolError):
        p.decode(bytes(frame))


@given(st.tuples(*(st.floats(float(lo), float(hi)) for lo, hi in ARM.limits)))
def test_wire_units_round_trip_within_half_a_unit(q):
    back = np.array(p.joints_from_wire(p.joints_to_wire(q)))
    half_unit = np.array([0.0005 * np.pi / 180, 0.0005, 0.0005, 0.0005 * np.pi / 180]) + 1e-12
    assert np.all(np.abs(back - np.array(q)) <= half_unit)


# -------------------------------------------------------------- streaming
@pytest.mark.parametrize("transport", ["pty", "tcp"])
def test_1000_sets_arrive_exactly_once_in_order(emulator, transport):
    url, log = emulator(transport)
    q = trajectory()
    with connect(url, timeout=0.05) as link:
        assert link.name == "cylplan-emulator"
        run = link.stream(q, rate_hz=1000, progress=False)
    assert run.status == "completed" and run.acknowledged == 1000 and run.last_acknowledged == 999
    assert executed(log) == list(range(1000))
    np.testing.assert_array_equal(run.commanded, q)
    # the encoders lag the commands (first-order servo, starting from mid-range) but catch up and follow them
    lag = np.abs(run.measured - run.commanded)
    assert lag[:10, 1].max() > 50.0 and lag[500:, 1].max() < 10.0


def test_dropped_frames_and_corrupted_bytes_still_arrive_exactly_once_in_order(emulator):
    url, log = emulator("pty", drop=0.05, corrupt=0.01, seed=4)
    with connect(url, timeout=0.02) as link:
        run = link.stream(trajectory(), rate_hz=1000, progress=False)
    assert run.status == "completed" and run.retries > 100  # the faults really happened
    assert executed(log) == list(range(1000))


def test_disconnect_mid_stream_names_the_last_set_and_resume_completes(emulator):
    url, log = emulator("tcp", disconnect_after=400)
    q = trajectory()
    with connect(url, timeout=0.02, retries=5) as link:
        with pytest.raises(cylplan.HardwareError) as info:
            link.stream(q, rate_hz=1000, progress=False)
    last = info.value.last_acknowledged
    assert last == 398 and "398" in str(info.value)  # set 399 was executed, its ACK lost with the link
    with connect(url, timeout=0.02) as link:
        run = link.stream(q, rate_hz=1000, start=last + 1, progress=False)
    assert run.status == "completed" and run.last_acknowledged == 999
    assert executed(log) == list(range(1000))  # 399 was not executed twice


def test_stall_mid_stream_ends_in_an_error_and_resume_completes(emulator):
    url, log = emulator("pty", stall_after=250, stall_seconds=1.5)
    q = trajectory()
    with connect(url, timeout=0.02, retries=10) as link:
        with pytest.raises(cylplan.HardwareError) as info:
            link.stream(q, rate_hz=1000, progress=False)
        assert info.value.last_acknowledged == 249  # the 250th set was acknowledged, then silence
        time.sleep(1.6)  # the device wakes up
        run = link.stream(q, rate_hz=1000, start=info.value.last_acknowledged + 1, progress=False)
    assert run.status == "completed"
    assert executed(log) == list(range(1000))


def test_estop_takes_effect_within_one_frame_period(emulator):
    url, log = emulator("tcp")
    rate = 50.0
    q = trajectory(400)
    with connect(url) as link:
        results = {}
        streamer = threading.Thread(target=lambda: results.setdefault("run", link.stream(q, rate_hz=rate, progress=False)))
        streamer.start()
        time.sleep(0.5)
        pressed = time.monotonic()
        link.estop()
        streamer.join(timeout=5)
        run = results["run"]
        assert run.status == "estopped"
        assert link.status()["state"] == "estopped"
        with pytest.raises(cylplan.HardwareError, match="e-stopped"):
            link.stream(q, rate_hz=rate, progress=False)
        link.clear_estop()
        assert link.status()["state"] != "estopped"
    lines = log.read_text().splitlines()
    stopped_at = float(next(line for line in lines if line.startswith("estop")).split()[1])
    assert stopped_at - pressed < 1.0 / rate
    after = lines[lines.index(next(line for line in lines if line.startswith("estop"))) + 1:]
    assert not [line for line in after if line.startswith("set ")]  # nothing executed after the e-stop
    assert executed(log)[-1] <= run.last_acknowledged + 1


def test_pause_resume_and_stop(emulator):
    url, log = emulator("tcp")
    q = trajectory(300)
    with connect(url) as link:
        results = {}
        streamer = threading.Thread(target=lambda: results.setdefault("run", link.stream(q, rate_hz=200, progress=False)))
        streamer.start()
        time.sleep(0.3)
        link.pause()
        time.sleep(0.1)
        paused_at = len(executed(log))
        time.sleep(0.4)
        assert len(executed(log)) == paused_at and 0 < paused_at < 300  # nothing moves while paused
        link.resume()
        streamer.join(timeout=10)
        assert results["run"].status == "completed" and executed(log) == list(range(300))
        results.clear()
        streamer = threading.Thread(target=lambda: results.setdefault("run", link.stream(q, rate_hz=200, progress=False)))
        streamer.start()
        time.sleep(0.3)
        link.stop()
        streamer.join(timeout=10)
        run = results["run"]
        assert run.status == "stopped" and 0 < run.last_acknowledged < 299


# ------------------------------------------------------------------ safety
def test_out_of_limit_set_is_refused_before_anything_is_sent(emulator):
    url, log = emulator("tcp")
    q = trajectory(50)
    q[30, 1] = 500.0  # q2 above 431.8 mm
    with connect(url) as link:
        with pytest.raises(cylplan.HardwareError, match=r"set 30: q2 = 500.000 mm is outside \[0.000, 431.800\] mm"):
            link.stream(q, rate_hz=50, progress=False)
    assert executed(log) == []


def test_too_fast_a_jump_is_refused(emulator):
    url, log = emulator("tcp")
    q = trajectory(50)
    q[10:, 0] += 0.5  # a 29 degree jump between two sets
    with connect(url) as link:
        with pytest.raises(cylplan.HardwareError, match="set 10: q1 would move at"):
            link.stream(q, rate_hz=50, progress=False)
    assert executed(log) == []


class RecordingPort:
    """A pyserial port that also keeps every byte written: what went onto the link."""

    def __init__(self, port):
        self.port, self.written = port, bytearray()

    def write(self, data):
        self.written += data
        return self.port.write(data)

    def __getattr__(self, name):
        return getattr(self.port, name)

    def __setattr__(self, name, value):
        if name in ("port", "written"):
            object.__setattr__(self, name, value)
        else:
            setattr(self.port, name, value)


@pytest.fixture(scope="module")
def shared_emulator():
    process, url = start_emulator(transport="tcp")
    yield url
    process.terminate()
    process.wait(timeout=10)


@settings(max_examples=25, deadline=None)
@given(st.integers(2, 12), st.integers(0, 11), st.integers(0, 3), st.floats(-60.0, 60.0), st.integers(0, 10**6))
def test_no_set_outside_the_limits_is_ever_written(shared_emulator, n, bad_set, joint, overshoot, seed):
    from cylplan.hardware.link import Link

    rng = np.random.default_rng(seed)
    lo, hi = ARM.limits[:, 0], ARM.limits[:, 1]
    q = lo + (hi - lo) * np.clip(0.5 + np.cumsum(rng.normal(0, 0.002, size=(n, 4)), axis=0), 0, 1)
    k = bad_set % n
    q[k, joint] = (hi[joint] if overshoot > 0 else lo[joint]) + overshoot * (0.02 if joint in (0, 3) else 1.0)
    port = RecordingPort(serial.serial_for_url(shared_emulator, timeout=0.05))
    link = Link(port, timeout=0.05)
    try:
        try:
            link.stream(q, rate_hz=200, progress=False)
        except cylplan.HardwareError:
            pass
    finally:
        port.port.close()
    for line in bytes(port.written).split(b"\n"):
        if b",SET," in line:
            sent = np.array(p.joints_from_wire(p.decode(line).ints()[1:]))
            assert np.all(sent >= lo - 1e-6) and np.all(sent <= hi + 1e-6)


def test_a_plan_resampled_for_the_rate_passes_the_check_and_keeps_its_path():
    from cylplan.hardware import resample

    scene = cylplan.Scene.example("paper-six-obstacles")
    field = cylplan.plan(scene, params=cylplan.PlannerParams(shortcut=False))
    speed = np.array([np.pi, 600, 600, np.pi])
    with pytest.raises(cylplan.HardwareError, match="q2 would move"):  # the field's q2 lifts are single jumps
        check_stream(field.joints, ARM.limits, speed, 50.0)
    for result in (field, cylplan.plan(scene)):
        assert result.status is cylplan.Status.REACHED, (result.status, result.message, result.cpu_seconds)
        q = resample(result.joints, speed, 50.0)
        assert check_stream(q, ARM.limits, speed, 50.0).shape == q.shape
        points = ARM.fk(q)  # named: pytest cannot show a compiled method inside a failed assertion
        report = cylplan.verify(cylplan.Plan(result.status, points, q), scene)
        assert report.ok, report.summary()


def test_connect_to_nothing_is_a_typed_error():
    with pytest.raises(cylplan.HardwareError, match="cannot open"):
        connect("/dev/does-not-exist")


def test_connect_allows_for_a_board_that_resets_when_its_port_opens(tmp_path):
    """Opening an Arduino's USB port resets it (DTR): its bootloader is silent for a second or two. The
    emulator plays that board (``boot_seconds``); under a USB port's name (a link ``ttyACM0`` to its pty),
    ``connect`` keeps asking HEL for 3 s and gets its answer; under a name that resets nothing it gives up
    after its usual attempts and says the controller was silent."""
    from cylplan.hardware.ports import stop_emulator

    silent, silent_url = start_emulator({"boot_seconds": 4.0}, transport="pty")
    booting, booting_url = start_emulator({"boot_seconds": 2.0}, transport="pty")
    try:
        with pytest.raises(cylplan.HardwareError, match="silent"):
            connect(silent_url, timeout=0.05, retries=20)
        usb = tmp_path / "ttyACM0"
        usb.symlink_to(booting_url)
        with connect(str(usb), timeout=0.05, retries=20) as link:
            assert link.name and link.status()["state"] == "idle"
    finally:
        stop_emulator(silent)
        stop_emulator(booting)


@pytest.mark.parametrize("url, resets", [
    ("/dev/ttyACM0", True), ("/dev/ttyUSB12", True), ("/dev/cu.usbmodem1101", True), ("COM3", True),
    ("/dev/pts/4", False), ("socket://127.0.0.1:5000", False), ("/dev/ttyS0", False), ("COM3x", False),
])
def test_which_ports_are_taken_for_a_board_that_resets_on_open(url, resets):
    from cylplan.hardware.link import _resets_on_open

    assert _resets_on_open(url) is resets
