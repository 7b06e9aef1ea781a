"""Hostile input, faults and misuse on the hardware side: a fuzzed emulator, a lying controller, killed parents.

Real processes, real TCP on 127.0.0.1, seeded generators; no test asserts a
wall-clock time beyond a generous timeout.
"""

import os
import random
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import psutil
import pytest

import cylplan
from cylplan.hardware import connect, start_emulator, stop_emulator
from cylplan.hardware import protocol as p

from .hardware_helpers import executed, trajectory

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))




def frame(seq_text, kind, fields=(), crc=None, end=b"\n"):
    """A frame from raw parts (any text), with its right CRC unless ``crc`` says otherwise."""
    body = ",".join([seq_text, kind, *fields]).encode("latin-1")
    ck = f"{p.checksum(body):04X}" if crc is None else crc
    return b"$" + body + b"*" + ck.encode("ascii") + end


class Reader:
    """Lines from a socket, with a deadline."""

    def __init__(self, sock):
        self.sock, self.buffer = sock, b""

    def line(self, timeout=10.0):
        deadline = time.monotonic() + timeout
        while b"\n" not in self.buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            self.sock.settimeout(remaining)
            try:
                chunk = self.sock.recv(4096)
            except socket.timeout:
                return None
            if not chunk:
                return b""
            self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return line + b"\n"


def open_emulator(tmp_path, *extra):
    """The emulator with its stderr captured (an internal error would be written there)."""
    log = tmp_path / "emulator.log"
    err = open(tmp_path / "emulator.err", "w")
    process = subprocess.Popen([sys.executable, "-u", "-m", "cylplan", "emulator", "--tcp", "0", "--log", str(log),
                                "--parent-pid", str(os.getpid()), *extra],
                               stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err, text=True, cwd=ROOT)
    line = process.stdout.readline().strip()
    assert line.startswith("listening on 127.0.0.1:"), line
    return process, int(line.rsplit(":", 1)[1]), log, tmp_path / "emulator.err"


# ------------------------------------------------------------ the emulator's answers, point by point
PROBE_SEQ = 4242


def ask(sock, reader, line):
    """Send ``line`` then a STA probe; return every reply that came before the probe's."""
    sock.sendall(line + p.encode(PROBE_SEQ, "STA"))
    replies = []
    while True:
        got = reader.line()
        assert got, f"the emulator stopped answering after {line[:80]!r}"
        decoded = p.decode(got)  # every reply is a valid frame
        assert len(got) <= p.MAX_FRAME
        if decoded.type == "STA" and decoded.seq == PROBE_SEQ:
            return replies
        replies.append(decoded)


BOUNDARY = [  # (line, expected reply (type, first field, reason) or None for silence), as PROTOCOL.md says
    (b"$1,SET*2019\n", ("NAK", "1", "format")),
    (frame("1", "SET"), ("NAK", "1", "format")),
    (frame("2", "SET", ["0", "1", "2", "3"]), ("NAK", "2", "format")),
    (frame("3", "SET", ["1" * 100]), ("NAK", "3", "format")),
    (frame("3", "SET", ["1" * 110]), None),                          # 127 bytes: longer than a frame, ignored
    (frame("4", "SET", ["+1", "0", "0", "0", "0"]), ("NAK", "4", "format")),
    (frame("5", "SET", ["1_2", "0", "0", "0", "0"]), ("NAK", "5", "format")),
    (frame("6", "SET", ["01", "0", "0", "0", "0"]), ("NAK", "6", "format")),
    (frame("7", "SET", ["2147483648", "0", "0", "0", "0"]), ("NAK", "7", "format")),
    (frame("8", "SET", ["x", "0", "0", "0", "0"]), ("NAK", "8", "format")),
    (frame("9", "LIM", ["1"]), ("NAK", "9", "format")),
    (frame("10", "HEL"), ("NAK", "10", "format")),
    (frame("11", "HEL", ["1"]), ("HEL", "1", "cylplan-emulator")),
    (frame("12", "ACK", ["0"]), ("NAK", "12", "unknown")),
    (frame("13", "XYZ"), ("NAK", "13", "unknown")),
    (frame("14", "hel", ["1"]), ("NAK", "14", "checksum")),        # a type is three capital letters
    (frame("15", "HEL", ["1"], crc="ffff"), ("NAK", "15", "checksum")),
    (frame("16", "HEL", ["1"]).lower().replace(b"hel", b"HEL"), ("NAK", "16", "checksum")),  # lower-case hex
    (frame("17", "HEL", ["1"], crc="0000"), ("NAK", "17", "checksum")),
    (frame("1" * 100, "HEL", ["1"], crc="0000"), None),              # a sequence number that cannot be read
    (frame("65536", "HEL", ["1"]), None),                            # outside 0-65535: not echoed modulo
    (frame("-1", "HEL", ["1"]), None),
    (frame("007", "HEL", ["1"]), None),
    (frame("65535", "HEL", ["1"]), ("HEL", "1", "cylplan-emulator")),
    (frame("0", "HEL", ["1"], end=b"\r\n"), ("HEL", "1", "cylplan-emulator")),
    (b"noise" + frame("18", "HEL", ["1"]), ("HEL", "1", "cylplan-emulator")),
    (b"", None),
    (b"\n", None),
    (b"*" * 200 + b"\n", None),
    (b"$" + b"9" * 30 + b"\n", None),
]


def test_every_boundary_frame_is_answered_as_the_protocol_says(tmp_path):
    process, port, log, err = open_emulator(tmp_path)
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:
            reader = Reader(sock)
            for line, expected in BOUNDARY:
                replies = ask(sock, reader, line)
                got = [(r.type, r.fields[0], r.fields[-1]) for r in replies]
                assert got == ([expected] if expected else []), line
            # the 120 bytes count the line ending: 120 with "\r\n" is a frame, 121 is not
            pad = lambda n: frame("19", "HEL", ["1"])[:1] + b" " * n + frame("19", "HEL", ["1"])  # noqa: E731
            fits = b" " * (p.MAX_FRAME - len(frame("19", "HEL", ["1"], end=b"\r\n"))) + frame("19", "HEL", ["1"],
                                                                                                end=b"\r\n")
            assert len(fits) == p.MAX_FRAME and [r.type for r in ask(sock, reader, fits)] == ["HEL"]
            assert ask(sock, reader, b" " + fits) == []
            assert ask(sock, reader, pad(5000)) == []
    finally:
        stop_emulator(process)
    assert err.read_text() == ""


def fuzz_lines(rng: random.Random, n: int):
    """Random and boundary frames with what PROTOCOL.md says a non-owner client gets back.

    Yields (line, expected) where expected is a (type, reason) tuple, None for
    silence, or "any-nak" for arbitrary bytes (a NAK,checksum or nothing).
    """
    ints = ["0", "-1", "1", "2147483647", "-2147483648", "2147483648", "-2147483649", "9" * 100, "+11", "1_2",
            "007", "", " 5", "1e3", "0x10", "-0", "abc"]
    seqs = ["0", "1", "65535", "65536", "-1", "1" * 100, "01", "+1", "", "a"]
    kinds = ["HEL", "LIM", "BEG", "STA", "RES", "SET", "ACK", "NAK", "XYZ", "hel", "SE", "SETX", ""]
    for _ in range(n):
        choice = rng.random()
        if choice < 0.25:  # arbitrary bytes, one line
            data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 160))).replace(b"\n", b"")
            yield data + b"\n", "any-nak"
            continue
        seq = rng.choice(seqs) if rng.random() < 0.4 else str(rng.randrange(0, 65536))
        if seq == str(PROBE_SEQ):
            seq = "1"
        kind = rng.choice(kinds)
        fields = [rng.choice(ints) if rng.random() < 0.3 else str(rng.randrange(-10**6, 10**6))
                  for _ in range(rng.choice([0, 0, 1, 1, 2, 4, 5, 5, 5, 6, 12]))]
        crc = None if rng.random() < 0.8 else rng.choice(["0000", "ffff", "12", "ZZZZ", "abcd"])
        line = frame(seq, kind, fields, crc=crc, end=rng.choice([b"\n", b"\r\n"]))
        seq_ok = p._SEQ.fullmatch(seq.encode()) is not None and int(seq) <= 65535
        if len(line) > p.MAX_FRAME:
            yield line, None
            continue
        if not seq_ok:
            expected = None
        elif crc is not None and crc != f"{p.checksum(line[1:line.rindex(b'*')]):04X}":
            expected = ("NAK", "checksum")
        elif len(kind) != 3 or not kind.isupper():
            expected = ("NAK", "checksum")  # does not parse as a frame
        elif kind not in ("HEL", "LIM", "BEG", "STA", "RES", "SET"):
            expected = ("NAK", "unknown")
        else:
            good = all(p._INT.fullmatch(f) and -2**31 <= int(f) < 2**31 for f in fields)
            count = {"HEL": 1, "SET": 5}.get(kind, 0)
            if not good or len(fields) != count:
                expected = ("NAK", "format")
            elif kind in ("BEG", "RES", "SET"):
                expected = ("NAK", "busy")  # the good client is in control of the stream
            else:
                expected = (kind, None)
        yield line, expected


def test_fuzzed_emulator_keeps_serving_a_good_client(tmp_path):
    process, port, log, err = open_emulator(tmp_path, "--idle-timeout", "3", "--max-clients", "8")
    url = f"socket://127.0.0.1:{port}"
    q = trajectory(200)
    streams, failures = [], []
    done = threading.Event()

    def good_client():  # streams again and again while the others attack
        try:
            with connect(url, timeout=0.2) as link:
                while not done.is_set() or not streams:
                    streams.append(link.stream(q, rate_hz=500, progress=False).status)
        except Exception as error:  # noqa: BLE001 (reported below)
            failures.append(repr(error))

    def fuzzer(seed):
        rng = random.Random(seed)
        with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:
            reader = Reader(sock)
            for line, expected in fuzz_lines(rng, 400):
                replies = ask(sock, reader, line)
                got = [(r.type, r.fields[-1] if r.type == "NAK" else None) for r in replies]
                if expected == "any-nak":
                    assert got in ([], [("NAK", "checksum")]), (line, got)
                else:
                    assert got == ([expected] if expected else []), (line, got)

    def flooder():  # 4 MB without a newline, then a frame: the line is dropped, the frame answered
        with socket.create_connection(("127.0.0.1", port), timeout=30) as sock:
            sock.sendall(b"A" * (4 << 20) + b"\n")
            assert [r.type for r in ask(sock, Reader(sock), p.encode(1, "HEL", 1))] == ["HEL"]

    good = threading.Thread(target=good_client)
    good.start()
    while not streams and good.is_alive():  # the good client is in control before the attack begins
        time.sleep(0.01)
    idle = socket.create_connection(("127.0.0.1", port), timeout=10)  # connects and says nothing
    errors = []

    def guarded(target, *args):
        try:
            target(*args)
        except BaseException as error:  # noqa: BLE001
            errors.append(repr(error))

    attackers = [threading.Thread(target=guarded, args=(fuzzer, seed)) for seed in (1, 2, 3)]
    attackers.append(threading.Thread(target=guarded, args=(flooder,)))
    for t in attackers:
        t.start()
    with connect(url, timeout=0.2) as other:  # meanwhile another host still gets its HEL and LIM
        assert other.name == "cylplan-emulator"
        assert failures == [] and good.is_alive(), failures
        with pytest.raises(cylplan.HardwareError, match="busy"):
            other.stream(q, rate_hz=100, progress=False)  # but not the stream the good client holds
    for t in attackers:
        t.join(timeout=120)
    done.set()
    good.join(timeout=60)
    idle.settimeout(20)
    assert idle.recv(100) == b""  # the silent client was disconnected after its idle timeout
    idle.close()
    rss = psutil.Process(process.pid).memory_info().rss
    alive = process.poll() is None
    stop_emulator(process)
    assert errors == [] and failures == []
    assert alive and streams and all(s == "completed" for s in streams)
    sets = executed(log)
    assert sets == list(range(200)) * len(streams)  # every stream exactly once, in order, throughout
    assert rss < 400 * 2**20  # the 4 MB line was not kept
    assert err.read_text() == ""


def test_more_clients_than_the_emulator_serves_are_told_busy(tmp_path):
    process, port, log, err = open_emulator(tmp_path, "--max-clients", "2")
    try:
        socks = [socket.create_connection(("127.0.0.1", port), timeout=10) for _ in range(2)]
        for s in socks:
            s.sendall(p.encode(1, "HEL", 1))
            assert p.decode(Reader(s).line()).type == "HEL"
        extra = socket.create_connection(("127.0.0.1", port), timeout=10)
        reply = Reader(extra).line()
        assert p.decode(reply).fields == ("0", "busy")
        assert Reader(extra).line() in (b"", None)  # and hung up
        for s in socks + [extra]:
            s.close()
        deadline = time.monotonic() + 20  # a slot is free again once the emulator has seen the hang-ups
        while True:
            try:
                with connect(f"socket://127.0.0.1:{port}") as link:
                    assert link.name == "cylplan-emulator"
                break
            except cylplan.HardwareError:
                assert time.monotonic() < deadline
                time.sleep(0.1)
    finally:
        stop_emulator(process)


# ------------------------------------------------------------------------------------- the link
class LyingController:
    """A controller on 127.0.0.1 that answers with valid CRCs but whatever ``lie(kind, seq, honest)`` says."""

    def __init__(self, lie):
        self.lie = lie
        self.server = socket.socket()
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(4)
        self.url = f"socket://127.0.0.1:{self.server.getsockname()[1]}"
        self.last = -1
        threading.Thread(target=self._serve, daemon=True).start()

    def honest(self, kind, fields):
        if kind == "HEL":
            return ["1", "fake"]
        if kind == "LIM":
            lo, hi = cylplan.Arm().limits[:, 0], cylplan.Arm().limits[:, 1]
            return [str(v) for pair in zip(p.joints_to_wire(lo), p.joints_to_wire(hi)) for v in pair] + \
                   [str(v) for v in p.joints_to_wire([np.pi, 600, 600, np.pi])]
        if kind == "BEG":
            self.last = -1
            return ["-1"]
        if kind == "STA":
            return ["0", str(self.last), "0", "200000", "200000", "0"]
        if kind == "SET":
            self.last = int(fields[0])
            return [fields[0], "0", "200000", "200000", "0"]
        if kind == "DIA":
            return ["0", "0", "15", "none"]
        return [str(self.last)]

    def _serve(self):
        while True:
            try:
                conn, _ = self.server.accept()
            except OSError:
                return
            threading.Thread(target=self._client, args=(conn,), daemon=True).start()

    def _client(self, conn):
        buffer = b""
        with conn:
            while True:
                try:
                    chunk = conn.recv(4096)
                except OSError:
                    return
                if not chunk:
                    return
                buffer += chunk
                while b"\n" in buffer:
                    line, buffer = buffer.split(b"\n", 1)
                    request = p.decode(line)
                    kind = "ACK" if request.type == "SET" else request.type
                    out = self.lie(kind, request.seq, self.honest(request.type, request.fields))
                    if out is None:
                        out = frame(str(request.seq), kind, self.honest(request.type, request.fields))
                    try:
                        conn.sendall(out)
                    except OSError:
                        return

    def close(self):
        self.server.close()


def lie_about(target, replacement):
    """A lie: answer ``target`` requests with ``replacement(seq, honest)`` (bytes), the rest honestly."""
    return lambda kind, seq, honest: replacement(seq, honest) if kind == target else None


LIES = {
    "HEL with no fields": lie_about("HEL", lambda s, h: frame(str(s), "HEL")),
    "HEL of version 2": lie_about("HEL", lambda s, h: frame(str(s), "HEL", ["2", "fake"])),
    "HEL with a name of 40 characters": lie_about("HEL", lambda s, h: frame(str(s), "HEL", ["1", "x" * 40])),
    "LIM with 3 fields": lie_about("LIM", lambda s, h: frame(str(s), "LIM", h[:3])),
    "LIM with a text field": lie_about("LIM", lambda s, h: frame(str(s), "LIM", ["abc"] + h[1:])),
    "LIM low above high": lie_about("LIM", lambda s, h: frame(str(s), "LIM", [h[1], h[0]] + h[2:])),
    "LIM speed 0": lie_about("LIM", lambda s, h: frame(str(s), "LIM", h[:8] + ["0"] + h[9:])),
    "LIM of 100-digit numbers": lie_about("LIM", lambda s, h: frame(str(s), "LIM", ["9" * 100] * 1)),
    "NAK to BEG": lie_about("BEG", lambda s, h: frame(str(s), "NAK", [str(s), "limits"])),
    "busy to BEG": lie_about("BEG", lambda s, h: frame(str(s), "NAK", [str(s), "busy"])),
    "BEG with text": lie_about("BEG", lambda s, h: frame(str(s), "BEG", ["yes"])),
    "STA of state 7": lie_about("STA", lambda s, h: frame(str(s), "STA", ["7"] + h[1:])),
    "STA with no fields": lie_about("STA", lambda s, h: frame(str(s), "STA")),
    "ACK with text": lie_about("ACK", lambda s, h: frame(str(s), "ACK", [h[0], "a", "b", "c", "d"])),
    "ACK of another set": lie_about("ACK", lambda s, h: frame(str(s), "ACK", [str(int(h[0]) + 5)] + h[1:])),
    "NAK with an unknown reason": lie_about("ACK", lambda s, h: frame(str(s), "NAK", [h[0], "whatever"])),
    "NAK with no reason": lie_about("ACK", lambda s, h: frame(str(s), "NAK", [h[0]])),
    "a reply of another type": lie_about("ACK", lambda s, h: frame(str(s), "HEL", ["1", "fake"])),
    "replies to other sequence numbers": lie_about("ACK", lambda s, h: frame(str((s + 7) % 65536), "ACK", h)),
    "a megabyte without a newline": lie_about("ACK", lambda s, h: b"$" + b"7" * (1 << 20)),
    "bytes that are not ASCII": lie_about("HEL", lambda s, h: b"$\xff\xfe\x00*0000\n"),
    "DIA with 2 fields": lie_about("DIA", lambda s, h: frame(str(s), "DIA", h[:2])),
    "DIA homed 99": lie_about("DIA", lambda s, h: frame(str(s), "DIA", ["0", "0", "99", "none"])),
    "DIA with a negative count": lie_about("DIA", lambda s, h: frame(str(s), "DIA", ["-1", "0", "15", "none"])),
    "DIA with a reason of 40 characters": lie_about("DIA", lambda s, h: frame(str(s), "DIA", ["0", "0", "15", "x" * 40])),
}


@pytest.mark.parametrize("dia", ["honest", "NAK unknown"])
def test_the_fake_controller_without_a_lie_streams(dia):
    """The fake behind the lies is a good controller (so each lie below is what fails), also as one that
    predates DIA and refuses it: then diagnostics() is None and nothing else changes."""
    old = lie_about("DIA", lambda s, h: frame(str(s), "NAK", [str(s), "unknown"])) if dia == "NAK unknown" else \
        (lambda kind, seq, honest: None)
    liar = LyingController(old)
    try:
        with connect(liar.url, timeout=0.05, retries=5) as link:
            assert link.stream(trajectory(20), rate_hz=20, progress=False).status == "completed"
            assert (link.diagnostics() is None) == (dia == "NAK unknown")
    finally:
        liar.close()


@pytest.mark.parametrize("name", list(LIES))
def test_a_lying_controller_gets_a_hardware_error_and_nothing_else(name):
    liar = LyingController(LIES[name])
    try:
        with pytest.raises(cylplan.HardwareError) as info:
            with connect(liar.url, timeout=0.05, retries=5) as link:
                link.stream(trajectory(20), rate_hz=20, progress=False)
        assert str(info.value)
        assert "would move at" not in str(info.value)  # the lie failed it, not the host's own speed check
    finally:
        liar.close()


def test_a_lying_controller_from_a_seeded_generator_only_ever_raises_hardware_error():
    rng = random.Random(7)
    kinds = ["HEL", "LIM", "BEG", "STA", "ACK"]
    junk = ["", "-", "x", "1.5", "9" * 30, "-2147483649", "0", "-1", "65535", "7"]

    def lie(kind, seq, honest):
        if kind != target or rng.random() < 0.3:
            return None
        fields = list(honest)
        for _ in range(rng.randrange(1, 3)):
            action = rng.random()
            if action < 0.3 and fields:
                fields.pop(rng.randrange(len(fields)))
            elif action < 0.5:
                fields.insert(rng.randrange(len(fields) + 1), rng.choice(junk))
            elif fields:
                fields[rng.randrange(len(fields))] = rng.choice(junk)
        return frame(str(seq), rng.choice([kind, kind, kind, "NAK", "ZZZ"]), fields)

    for target in kinds * 2:
        liar = LyingController(lie)
        try:
            with connect(liar.url, timeout=0.05, retries=4) as link:
                link.stream(trajectory(10), rate_hz=20, progress=False)
        except cylplan.HardwareError as error:  # anything else is a failure of this test
            assert "would move at" not in str(error)  # the lie was met, not the host's own speed check
        finally:
            liar.close()


@pytest.mark.parametrize("rate", [1e-9, 0.0, -1.0, float("nan"), float("inf"), 1e9, "50", True, None, [50]])
def test_rate_hz_is_checked_for_type_and_range(rate):
    with pytest.raises(cylplan.HardwareError, match="rate_hz") as info:
        cylplan.hardware.check_stream(trajectory(5), cylplan.Arm().limits, np.array([1.0, 100, 100, 1.0]), rate)
    assert info.value.field == "rate_hz" and isinstance(info.value, ValueError)


def test_stop_interrupts_the_slowest_stream_at_once(tmp_path):
    process, url = start_emulator(log=tmp_path / "log")
    try:
        with connect(url) as link:
            result = {}
            streamer = threading.Thread(target=lambda: result.setdefault(
                "run", link.stream(trajectory(5), rate_hz=0.1, progress=False)))  # a 10 s frame period
            streamer.start()
            while not (tmp_path / "log").read_text():
                time.sleep(0.01)
            link.stop()
            streamer.join(timeout=5)  # well within one period
            assert not streamer.is_alive() and result["run"].status == "stopped"
    finally:
        stop_emulator(process)
    assert executed(tmp_path / "log") == [0]


def test_exactly_once_at_20_percent_drops_and_1_percent_corrupted_bytes(tmp_path):
    log = tmp_path / "log"
    process, url = start_emulator({"drop": 0.2, "corrupt": 0.01, "seed": 11}, log=log)
    try:
        with connect(url, timeout=0.03) as link:
            run = link.stream(trajectory(150), rate_hz=200, progress=False)
    finally:
        stop_emulator(process)
    assert run.status == "completed" and run.retries > 30  # the faults really happened
    assert executed(log) == list(range(150))


def test_a_line_beyond_what_it_can_carry_ends_in_an_error_that_says_so(tmp_path):
    process, url = start_emulator({"drop": 0.2, "corrupt": 0.05, "seed": 3}, log=tmp_path / "log")
    try:
        with pytest.raises(cylplan.HardwareError, match="too noisy"):
            with connect(url, timeout=0.03) as link:
                link.stream(trajectory(300), rate_hz=200, progress=False)
    finally:
        stop_emulator(process)


@pytest.mark.parametrize("url", [
    "cylplan://emulator?log=/tmp/x", "cylplan://emulator?tcp=47398", "cylplan://emulator?pty=1",
    "cylplan://emulator?drop=2", "cylplan://emulator?drop=nan", "cylplan://emulator?seed=-1",
    "cylplan://emulator?seed=1.5", "cylplan://emulator?drop=0.1&drop=0.2", "cylplan://emulator/x",
    "cylplan://emulator?transport=file", "cylplan://elsewhere", "spy://127.0.0.1:5?file=/tmp/x",
    "socket://127.0.0.1:5?logging=debug", "socket://127.0.0.1:99999", "hwgrep://.*",
])
def test_url_options_are_a_fixed_typed_set(url):
    with pytest.raises(cylplan.HardwareError) as info:
        connect(url)
    assert info.value.field and "got" in str(info.value)


# ------------------------------------------------------------------------------ killed parents
STARTERS = {
    "emulator": "from cylplan.hardware import start_emulator\n"
                "proc, url = start_emulator()\nkeep.append(proc)\nprint(proc.pid, url, flush=True)\n",
    "meshcat": "from cylplan.viz.classic import Server\n"
               "s = Server()\nkeep.append(s)\nprint(s.process.pid, s.web_url, flush=True)\n",
}


@pytest.mark.parametrize("thread", [False, True], ids=["main-thread", "worker-thread"])
@pytest.mark.parametrize("child", list(STARTERS))
def test_the_child_dies_with_the_process_that_started_it(child, thread):
    body = "def start():\n" + "".join("    " + line + "\n" for line in STARTERS[child].splitlines())
    run = ("t = threading.Thread(target=start)\nt.start()\nt.join()\n" if thread else "start()\n")
    script = "import threading, time\nkeep = []\n" + body + run + "time.sleep(120)\n"
    parent = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        pid_text, address = parent.stdout.readline().split()
        pid = int(pid_text)
        time.sleep(0.5)  # the starting thread has ended: the child must still be there
        assert psutil.pid_exists(pid) and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
        if child == "emulator":
            with connect(address) as link:
                assert link.name == "cylplan-emulator"
        os.kill(parent.pid, signal.SIGKILL)  # what a killed kernel gets
        parent.wait(timeout=10)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            if not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                break
            time.sleep(0.05)
        gone = not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
        if not gone:
            os.kill(pid, signal.SIGKILL)
        assert gone, f"the {child} outlived the process that started it"
    finally:
        if parent.poll() is None:
            parent.kill()
