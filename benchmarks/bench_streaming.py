"""Sets per second streamed by cylplan.hardware, against the raw stop-and-wait round trip on the same link.

Controllers: the Python emulator over TCP on 127.0.0.1 and over a pty, the C core on a pty, and the AVR
firmware in simavr (115200 baud) when the firmware tools are installed. The baseline, measured in the same
run on the same controller, writes a SET frame of the same size with pyserial and reads its ACK, nothing else.
"""

from __future__ import annotations

import pathlib
import sys
import time

import numpy as np
import serial

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cylplan.hardware import connect, start_emulator, stop_emulator  # noqa: E402
from cylplan.errors import HardwareError  # noqa: E402
from cylplan.hardware import protocol as p  # noqa: E402

from common import sized  # noqa: E402


def raw_rate(url: str, q: np.ndarray) -> float:
    port = serial.serial_for_url(url, timeout=30.0)  # a wait, not a measure: a loaded machine answers late
    try:
        seq = 1000
        port.write(p.encode(seq, "RES"))  # clears an e-stop a slow attempt before this one left
        port.read_until(b"\n", p.MAX_FRAME)
        seq = wait_while_homing(port, seq + 1)
        port.write(p.encode(seq, "BEG"))
        port.read_until(b"\n", p.MAX_FRAME)
        start = time.perf_counter()
        for k, qk in enumerate(q):
            seq += 1
            port.write(p.encode(seq, "SET", k, *p.joints_to_wire(qk)))
            line = port.read_until(b"\n", p.MAX_FRAME)
            assert b",ACK," in line, line
        return len(q) / (time.perf_counter() - start)
    finally:
        port.close()


def wait_while_homing(port, seq: int, timeout: float = 300.0) -> int:
    """Ask DIA until the controller is not homing (the AVR homes at power-on and after some resumes, slowly in
    simavr on a loaded machine); returns the next sequence number."""
    deadline = time.monotonic() + timeout
    while True:
        port.write(p.encode(seq, "DIA"))
        line = port.read_until(b"\n", p.MAX_FRAME)
        seq += 1
        if b"homing" not in line:
            return seq
        assert time.monotonic() < deadline, "the controller never finished homing"
        time.sleep(0.2)


def cylplan_rate(url: str, q: np.ndarray) -> float:
    with connect(url, timeout=0.5) as link:
        link.approach(q[0], speed_fraction=1.0, progress=False)
        start = time.perf_counter()
        run = link.stream(q, rate_hz=1000.0, progress=False)
        elapsed = time.perf_counter() - start
        assert run.status == "completed"
    return len(q) / elapsed


def trajectory(n: int) -> np.ndarray:
    """``n`` sets, each the same small move whatever ``n`` (slow enough for any controller at 1000 Hz)."""
    t = np.arange(n)[:, None] / 499
    return np.array([0.5, 100.0, 100.0, 0.0]) + t * np.array([0.05, 2.0, 2.0, 0.02])


def controllers():
    """(label, url, sets, close) of each controller there is here; the firmware's need their tools."""
    for transport in ("tcp", "pty"):
        process, url = start_emulator(transport=transport)
        yield f"Python emulator, {transport}", url, sized(500, 20), lambda process=process: stop_emulator(process)
    try:
        from tests.firmware_helpers import start
    except ImportError as error:
        print(f"  (firmware controllers skipped: {error})")
        return
    for kind, label, n in (("host", "C core on the host, pty", sized(500, 20)),
                           ("avr", "AVR firmware in simavr, pty", sized(150, 10))):
        try:
            controller = start(kind)
        except Exception as error:  # noqa: BLE001 - a failed start is reported, as a missing tool is
            print(f"  {label}: not started: {error}")
            continue
        except BaseException as error:  # pytest's skip, raised outside pytest: the tools are not installed
            if not hasattr(error, "msg"):
                raise
            print(f"  ({label} skipped: {error.msg})")
            continue
        yield label, controller.url, n, controller.close


ATTEMPTS = 3  #: a controller e-stops when the host falls behind its watchdog (a loaded machine): measure again


def measure(url: str, q: np.ndarray) -> tuple[float, float]:
    raw = max(raw_rate(url, q) for _ in range(sized(2, 1)))
    ours = max(cylplan_rate(url, q) for _ in range(sized(2, 1)))
    return ours, raw


def main() -> dict:
    print("Streaming: sets per second, cylplan.hardware Link.stream against raw pyserial SET/ACK round trips")
    results = {}
    for label, url, n, close in controllers():
        q = trajectory(n)
        try:
            for attempt in range(ATTEMPTS):
                try:
                    results[label] = ours, raw = measure(url, q)
                    break
                except (AssertionError, HardwareError) as error:  # an e-stop or a refused stream: again
                    reason = f"{type(error).__name__}: {error}"
            else:
                print(f"  {label:<34s} not measured in {ATTEMPTS} attempts ({reason})")
                continue
        finally:
            close()
        print(f"  {label:<34s} {ours:8.0f} sets/s   raw round trip {raw:8.0f} /s   ratio {ours / raw:5.2f}")
    return results


if __name__ == "__main__":
    main()
