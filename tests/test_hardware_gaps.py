"""The hardened link and emulator, where the other hardware tests do not reach.

A line that turns too noisy mid-stream, a stop while a set is being resent, a
client that does not read its replies, and a stream taken over after its holder
went idle. Real processes and real TCP on 127.0.0.1: the only test double is
``Relay``, a stand-in for the *wire* between the link and the emulator, whose
faults come from seeded generators. No test asserts a wall-clock time beyond a
generous timeout.
"""

import os
import random
import socket
import subprocess
import sys
import threading
import time

import pytest

import cylplan
from cylplan.hardware import connect, stop_emulator
from cylplan.hardware import stream_sets
from cylplan.hardware import protocol as p

from .hardware_helpers import executed, trajectory

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))




@pytest.fixture
def emulator(tmp_path):
    """Start ``python -m cylplan emulator --tcp 0`` with a log and captured stderr; returns (process, port, log, err)."""
    started = []

    def start(*extra):
        n = len(started)
        log, err_path = tmp_path / f"emulator-{n}.log", tmp_path / f"emulator-{n}.err"
        err = open(err_path, "w")
        process = subprocess.Popen([sys.executable, "-u", "-m", "cylplan", "emulator", "--tcp", "0", "--log", str(log),
                                    "--parent-pid", str(os.getpid()), *extra],
                                   stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err, text=True, cwd=ROOT)
        started.append((process, err))
        line = process.stdout.readline().strip()
        assert line.startswith("listening on 127.0.0.1:"), line
        return process, int(line.rsplit(":", 1)[1]), log, err_path

    yield start
    for process, err in started:
        stop_emulator(process)
        err.close()


class Relay:
    """A wire between a host and the emulator: whole lines, each passed through ``up`` (host to emulator) or
    ``down`` (emulator to host), which return the bytes to forward (b"" drops the line)."""

    def __init__(self, target_port, up, down):
        self.target_port, self.up, self.down = target_port, up, down
        self.server = socket.socket()
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(4)
        self.url = f"socket://127.0.0.1:{self.server.getsockname()[1]}"
        self.sockets = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                host, _ = self.server.accept()
            except OSError:
                return
            device = socket.create_connection(("127.0.0.1", self.target_port), timeout=10)
            device.settimeout(None)
            self.sockets += [host, device]
            threading.Thread(target=self._pump, args=(host, device, self.up), daemon=True).start()
            threading.Thread(target=self._pump, args=(device, host, self.down), daemon=True).start()

    def _pump(self, source, sink, policy):
        buffer = b""
        try:
            while True:
                data = source.recv(4096)
                if not data:
                    break
                buffer += data
                while b"\n" in buffer:
                    line, buffer = buffer.split(b"\n", 1)
                    out = policy(line + b"\n")
                    if out:
                        sink.sendall(out)
        except OSError:
            pass
        for s in (source, sink):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def close(self):
        self.server.close()
        for s in self.sockets:
            s.close()


def damage_one_byte(line: bytes, rng: random.Random) -> bytes:
    """One byte before the newline replaced by a different letter or digit: the CRC always catches it."""
    out = bytearray(line)
    i = rng.randrange(len(out) - 1)
    out[i] = rng.choice([c for c in b"ABCDEFGHJKLMNPQRSTUVWXYZ0123456789" if c != out[i]])
    return bytes(out)


def decoded(line: bytes):
    try:
        return p.decode(line)
    except p.ProtocolError:
        return None


# ------------------------------------------------------------------ 1. a line that turns too noisy mid-stream
def test_a_line_that_turns_too_noisy_mid_stream_ends_in_the_noise_error_and_no_set_runs_twice(emulator):
    process, port, log, err = emulator()
    good_frames = 4 + 40  # HEL, LIM, STA, BEG, then sets 0-39 pass untouched
    state = {"up": 0, "bad_up": 0}
    lock = threading.Lock()
    rng_up, rng_down = random.Random(101), random.Random(202)

    def bad():
        return state["up"] > good_frames

    def up(line):  # host -> emulator: in the bad phase 40 % lost, 40 % damaged, 20 % intact
        with lock:
            state["up"] += 1
            if not bad():
                return line
            state["bad_up"] += 1
            r = rng_up.random()
        return b"" if r < 0.4 else damage_one_byte(line, rng_up) if r < 0.8 else line

    def down(line):  # emulator -> host: in the bad phase 50 % lost, 47 % damaged, 3 % intact
        with lock:
            if not bad():
                return line
            r = rng_down.random()
        return b"" if r < 0.5 else damage_one_byte(line, rng_down) if r < 0.97 else line

    relay = Relay(port, up, down)
    q = trajectory(300)
    outcome = {}

    def run():
        # retries=1000: no single set can use up its attempts, so what ends the stream is the windowed rule
        with connect(relay.url, timeout=0.03, retries=1000) as link:
            try:
                outcome["run"] = link.stream(q, rate_hz=200, progress=False)
            except BaseException as error:  # noqa: BLE001 (checked below)
                outcome["error"] = error

    streamer = threading.Thread(target=run)
    streamer.start()
    streamer.join(timeout=60)  # generous: the window fills in about 200 attempts of at most 0.03 s each
    alive = streamer.is_alive()
    relay.close()
    streamer.join(timeout=10)
    assert not alive, "the stream did not end on a line that loses or damages nearly every frame"
    error = outcome.get("error")
    assert isinstance(error, cylplan.HardwareError), outcome
    text = str(error)
    assert "too noisy" in text, text
    assert (f"{stream_sets.NOISE_FAILURES} or more of the last {stream_sets.NOISE_WINDOW} frames were lost or damaged"
            in text), text
    # bounded: the error came within about one window of attempts of the line going bad, not after 1000 per set
    assert 0 < state["bad_up"] <= 2 * stream_sets.NOISE_WINDOW, state
    last = error.last_acknowledged
    assert isinstance(last, int) and good_frames - 4 - 1 <= last < len(q) - 1, last
    assert f"during set {last + 1}" in text, text
    time.sleep(0.2)  # a frame the relay still held has reached the emulator (it is closed now anyway)
    sets = executed(log)
    assert sets == list(range(len(sets))), sets  # each index at most once, and in order
    assert len(sets) in (last + 1, last + 2), (sets[-3:], last)  # the set in flight may have run, its ACK lost
    assert process.poll() is None and err.read_text() == ""


# ------------------------------------------------------------------ 2. stop (or e-stop) while a set is being resent
@pytest.mark.parametrize("action", ["stop", "estop"])
@pytest.mark.parametrize("k", [7, 19], ids=["middle-set", "last-set"])
def test_stop_while_a_set_is_being_resent_ends_promptly_and_the_set_ran_once(emulator, k, action):
    process, port, log, err = emulator()
    resent = threading.Event()
    seen = {"sets_k": 0}

    def up(line):
        frame = decoded(line)
        if frame is not None and frame.type == "SET" and frame.fields[0] == str(k):
            seen["sets_k"] += 1
            if seen["sets_k"] >= 3:  # the link is resending set k
                resent.set()
        return line

    def down(line):  # every acknowledgement of set k is lost on the way back
        frame = decoded(line)
        if frame is not None and frame.type == "ACK" and frame.fields[0] == str(k):
            return b""
        return line

    relay = Relay(port, up, down)
    n = 20
    outcome = {}
    # retries × timeout = 50 s: the stream can only end within the join below because of the stop
    with connect(relay.url, timeout=0.05, retries=1000) as link:
        def run():
            try:
                outcome["run"] = link.stream(trajectory(n), rate_hz=50, progress=False)
            except BaseException as error:  # noqa: BLE001 (checked below)
                outcome["error"] = error

        streamer = threading.Thread(target=run)
        streamer.start()
        assert resent.wait(timeout=30), "set k was never resent"
        getattr(link, action)()
        streamer.join(timeout=10)
        alive = streamer.is_alive()
        if alive:
            link.stop()
            streamer.join(timeout=60)
        assert not alive, f"{action} did not end a stream that was resending set {k}"
        assert "error" not in outcome, outcome
        run = outcome["run"]
        assert run.status == ("stopped" if action == "stop" else "estopped"), run.status
        assert run.last_acknowledged == k - 1 and run.acknowledged == k and run.retries >= 2
        if action == "estop":
            assert link.status()["state"] == "estopped"  # the controller heard it
    relay.close()
    time.sleep(0.2)
    assert executed(log) == list(range(k + 1))  # set k ran once, however often it was resent
    if action == "estop":
        assert any(line.startswith("estop ") for line in log.read_text().splitlines())
    assert process.poll() is None and err.read_text() == ""


# ------------------------------------------------------------------ 3. a client that does not read its replies
def ask_hel(sock, seq, timeout=10.0):
    """Send HEL and return the decoded reply (None if no line came within ``timeout``)."""
    sock.sendall(p.encode(seq, "HEL", p.VERSION))
    sock.settimeout(timeout)
    buffer = b""
    while b"\n" not in buffer:
        try:
            chunk = sock.recv(4096)
        except socket.timeout:
            return None
        if not chunk:
            return None
        buffer += chunk
    return p.decode(buffer.split(b"\n", 1)[0] + b"\n")


def test_a_client_that_does_not_read_its_replies_is_dropped_while_a_good_client_is_served(emulator):
    process, port, log, err = emulator()
    with connect(f"socket://127.0.0.1:{port}") as link:  # a good host, connected before the flood
        good = socket.create_connection(("127.0.0.1", port), timeout=10)
        flood = socket.socket()
        flood.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # little room in the kernel for unread replies
        flood.connect(("127.0.0.1", port))
        flood.settimeout(30)
        batch = b"".join(p.encode(i + 1, "LIM" if i % 2 else "STA") for i in range(500))  # valid frames, never read
        sent, dropped = 0, False
        for round_ in range(4000):  # up to ~25 MB of requests (far more replies than 64 KiB plus kernel buffers)
            try:
                flood.sendall(batch)
            except (BrokenPipeError, ConnectionResetError):  # the emulator hung up on us
                dropped = True
                break
            sent += len(batch)
            if round_ % 20 == 0:  # meanwhile the good clients are answered (and so never idle, however slow this is)
                reply = ask_hel(good, round_ % 60000 + 1)
                assert reply is not None and reply.type == "HEL" and reply.fields[1] == "cylplan-emulator", reply
                assert link.status()["state"] in ("idle", "moving")
        assert dropped, f"the emulator still takes requests after {sent} bytes whose replies were never read"
        flood.settimeout(10)
        closed = False
        try:
            while flood.recv(65536):  # what the kernel held, then the end
                pass
            closed = True
        except ConnectionResetError:
            closed = True
        assert closed
        flood.close()
        reply = ask_hel(good, 7)
        assert reply is not None and reply.type == "HEL"
        assert link.status()["state"] in ("idle", "moving")  # the good host's link still works
        good.close()
    with connect(f"socket://127.0.0.1:{port}") as again:  # and a new host is answered HEL
        assert again.name == "cylplan-emulator"
    assert process.poll() is None and err.read_text() == ""


# ------------------------------------------------------------------ 4. the stream's holder goes idle
def test_another_client_takes_the_stream_once_its_holder_is_idle_past_the_timeout(emulator):
    process, port, log, err = emulator("--idle-timeout", "2")
    url = f"socket://127.0.0.1:{port}"
    a = connect(url)
    b = None
    try:
        run_a = a.stream(trajectory(30), rate_hz=100, progress=False)  # a holds the stream, then says nothing
        assert run_a.status == "completed"
        b = connect(url)
        with pytest.raises(cylplan.HardwareError, match="busy"):
            b.stream(trajectory(30), rate_hz=100, progress=False)  # a is still in control
        refusals, run_b = 1, None
        deadline = time.monotonic() + 30  # generous; b keeps talking, so only a goes idle
        while run_b is None:
            assert time.monotonic() < deadline, "the idle holder never lost the stream"
            time.sleep(0.2)
            try:
                run_b = b.stream(trajectory(30), rate_hz=100, progress=False)
            except cylplan.HardwareError as error:
                assert "busy" in str(error), error
                refusals += 1
        assert run_b.status == "completed" and run_b.acknowledged == 30
        with pytest.raises(cylplan.HardwareError):
            a.status()  # the emulator disconnected the idle client
    finally:
        a.close()
        if b is not None:
            b.close()
    assert executed(log) == list(range(30)) * 2  # both streams exactly once, in order
    assert process.poll() is None and err.read_text() == ""


# ------------------------------------------------------------------ 5. hostile neighbours: trickles, silence, garbage
def trickle(sock, data: bytes, stop: threading.Event, period: float = 0.3) -> None:
    """Send ``data`` one byte every ``period`` seconds until ``stop`` (or the emulator hangs up)."""
    for k in range(10**6):
        if stop.is_set():
            return
        try:
            sock.send(data[k % len(data):k % len(data) + 1])
        except OSError:
            return
        time.sleep(period)


def test_a_holder_that_only_trickles_bytes_loses_the_stream(emulator):
    process, port, log, err = emulator("--idle-timeout", "2")
    holder = socket.create_connection(("127.0.0.1", port), timeout=10)
    holder.sendall(p.encode(1, "BEG"))
    assert b"BEG" in holder.recv(200)
    stop = threading.Event()
    threading.Thread(target=trickle, args=(holder, b"$12,STA*", stop), daemon=True).start()  # never a whole frame
    try:
        with connect(f"socket://127.0.0.1:{port}") as good:
            run, deadline = None, time.monotonic() + 30
            while run is None:
                assert time.monotonic() < deadline, "a trickling holder kept the stream"
                try:
                    run = good.stream(trajectory(40), rate_hz=100, progress=False)
                except cylplan.HardwareError as error:
                    assert "busy" in str(error), error
                    time.sleep(0.3)
            assert run.status == "completed" and run.acknowledged == 40
    finally:
        stop.set()
        holder.close()
    assert executed(log) == list(range(40))
    assert process.poll() is None and err.read_text() == ""


def test_eight_hostile_neighbours_cannot_keep_a_good_client_from_its_stream(emulator):
    """Two silent, two trickling, two sending garbage lines, two sending BEG first and then nothing: all eight
    places taken before the good client comes. It gets a place and streams every set exactly once."""
    process, port, log, err = emulator("--idle-timeout", "3", "--max-clients", "8")
    stop = threading.Event()
    hostile = [socket.create_connection(("127.0.0.1", port), timeout=10) for _ in range(8)]
    try:
        for sock in hostile[2:4]:
            threading.Thread(target=trickle, args=(sock, b"$7,HEL,1*", stop), daemon=True).start()
        for sock in hostile[4:6]:
            threading.Thread(target=trickle, args=(sock, b"garbage, not a frame\n", stop, 0.05), daemon=True).start()
        for k, sock in enumerate(hostile[6:8]):
            sock.sendall(p.encode(k + 1, "BEG"))
        time.sleep(0.5)
        deadline, run = time.monotonic() + 60, None
        while run is None:
            assert time.monotonic() < deadline, "the good client never got its stream"
            try:
                with connect(f"socket://127.0.0.1:{port}", timeout=0.2) as good:
                    run = good.stream(trajectory(60), rate_hz=100, progress=False)
            except cylplan.HardwareError:  # every place taken and none quiet long enough yet: come back
                time.sleep(0.5)
        assert run.status == "completed" and run.acknowledged == 60
    finally:
        stop.set()
        for sock in hostile:
            sock.close()
    assert executed(log) == list(range(60))  # exactly once, in order
    assert process.poll() is None and err.read_text() == ""


# ------------------------------------------------------------------ 6. a slow controller is slow, not silent
def test_a_controller_slower_than_the_timeout_is_waited_for_not_called_silent():
    """Every reply comes 150 ms after its request, three times the link's 50 ms timeout: each resend's reply
    lands in a later attempt's window. The link takes a late reply to any attempt of the same request and
    widens its window to the measured round trip, so the handshake and a stream complete exactly once."""
    with connect("cylplan://emulator?latency=150", timeout=0.05, retries=30) as link:
        assert link.name == "cylplan-emulator"
        assert link.window() >= 0.15  # the window follows the measured round trip
        run = link.stream(trajectory(8), rate_hz=20, progress=False)
        assert run.status == "completed" and [entry[0] for entry in run.log] == list(range(8))


def test_a_silent_controller_is_called_silent():
    """A TCP peer that accepts and never answers: the error says no answer came, and how long it waited."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    try:
        with pytest.raises(cylplan.HardwareError, match=r"no answer to HEL .* in [0-9.]+ s \(20 attempts, silent\)"):
            connect(f"socket://127.0.0.1:{server.getsockname()[1]}", timeout=0.01, retries=3)
    finally:
        server.close()
