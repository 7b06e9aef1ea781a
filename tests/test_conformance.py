"""One conformance suite, three controllers: the Python emulator, the C core on the host, the AVR build in simavr.

Every test talks to a real controller process over a real pty and observes only what the protocol shows:
the replies, ``STA``'s state, last index and measured joints. The same assertions run unchanged on all three
(``PROTOCOL.md`` is the reference; where they disagreed it says which is right, and all three follow it).
"""

import time

import numpy as np
import pytest
import serial

from cylplan.hardware import connect
from cylplan.hardware import protocol as p

from .firmware_helpers import start

KINDS = ["emulator", "host", "avr"]


@pytest.fixture(params=KINDS)
def controller(request):
    ctl = start(request.param)
    yield ctl
    ctl.close()


class Wire:
    """Raw frames on the controller's pty: write lines, read reply frames (None: no reply in time)."""

    def __init__(self, url):
        self.port = serial.serial_for_url(url, timeout=2.0)
        self.seq = 100
        self.damaged = 0

    def send(self, data: bytes) -> None:
        self.port.write(data)
        self.port.flush()

    def reply(self, timeout: float = 5.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.port.timeout = max(0.01, deadline - time.monotonic())
            line = self.port.read_until(b"\n", p.MAX_FRAME)
            if line.endswith(b"\n"):
                try:
                    return p.decode(line)
                except p.ProtocolError:  # bytes of an answer lost on a full line (a host that read late):
                    self.damaged += 1    # damage, as a host takes it, never a wrong answer
        return None

    def ask(self, kind, *fields, seq=None):
        self.seq = self.seq + 1 if seq is None else seq
        self.send(p.encode(self.seq, kind, *fields))
        frame = self.reply()
        assert frame is not None, f"no answer to {kind}"
        assert frame.seq == self.seq, frame
        return frame

    def answered(self, line: bytes):
        """The reply to ``line``, or None if there was none: a STA probe after it says when to stop looking."""
        self.send(line)
        self.seq += 1
        self.send(p.encode(self.seq, "STA"))
        first = self.reply()
        assert first is not None, "the controller stopped answering"
        if first.type == "STA" and first.seq == self.seq:
            return None
        probe = self.reply()
        assert probe is not None and probe.type == "STA" and probe.seq == self.seq, (first, probe)
        return first

    def status(self):
        v = self.ask("STA").ints()
        return v[0], v[1], v[2:6]

    def diagnostics(self):
        frame = self.ask("DIA")
        assert frame.type == "DIA" and len(frame.fields) == 4, frame
        return [int(x) for x in frame.fields[:3]] + [frame.fields[3]]

    def until_homed(self, timeout=120.0):
        """Wait while DIA says the controller homes (the AVR at power-on and after some RES)."""
        deadline = time.monotonic() + timeout
        while self.diagnostics()[3] == "homing":
            assert time.monotonic() < deadline, "the controller never finished homing"
            time.sleep(0.1)

    def settle(self, timeout=30.0):
        """Wait until STA says idle (or e-stopped); return its measured joints."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            state, _, measured = self.status()
            if state != 1:
                return measured
            time.sleep(0.05)
        raise AssertionError("the controller never settled")

    def close(self):
        self.port.close()


@pytest.fixture
def wire(controller):
    w = Wire(controller.url)
    # the AVR's port answers at once, but its joints home first: wait for its first answer, then for homing
    deadline = time.monotonic() + 20
    while True:
        w.seq += 1
        w.send(p.encode(w.seq, "HEL", 1))
        frame = w.reply(timeout=0.5)
        if frame is not None and frame.type == "HEL":
            break
        assert time.monotonic() < deadline, "no HEL answer"
    while w.port.in_waiting:  # late answers to the earlier attempts
        w.reply(timeout=0.2)
    w.until_homed()
    yield w
    w.close()


def limits(wire):
    v = wire.ask("LIM").ints()
    return np.array(v[0:8:2]), np.array(v[1:8:2]), np.array(v[8:12])


def middle(wire):
    lo, hi, _ = limits(wire)
    return [int(x) for x in (lo + hi) // 2]


# ------------------------------------------------------------------ handshake, limits, status
def test_handshake_names_version_1_and_a_text_name(wire):
    frame = wire.ask("HEL", 1)
    assert frame.type == "HEL" and frame.fields[0] == "1" and p.is_text(frame.fields[1])


def test_lim_reports_ordered_limits_and_positive_speeds(wire):
    lo, hi, speed = limits(wire)
    assert np.all(lo < hi) and np.all(speed > 0)


def test_status_reports_state_last_and_four_joints(wire):
    state, last, measured = wire.status()
    assert state in (0, 1) and last == -1 and len(measured) == 4
    assert wire.ask("BEG").ints() == [-1]


# ------------------------------------------------------------------ stream, exactly once
def test_stream_is_acknowledged_once_in_order_and_settles_on_the_last_set(controller):
    with connect(controller.url, timeout=0.5) as link:
        lo, hi = link.limits[:, 0], link.limits[:, 1]
        t = np.linspace(0.0, 1.0, 40)[:, None]
        q = lo + (hi - lo) * (0.4 + 0.1 * t)
        link.approach(q[0], speed_fraction=1.0, progress=False)
        run = link.stream(q, rate_hz=50, progress=False)
        assert run.status == "completed" and [entry[0] for entry in run.log] == list(range(40))
        deadline = time.monotonic() + 30
        while (status := link.status())["state"] == "moving" and time.monotonic() < deadline:
            time.sleep(0.05)
    assert status["state"] == "idle" and status["last"] == 39
    step = np.array([0.1 * np.pi / 180, 0.05, 0.05, 0.1 * np.pi / 180])  # one step of the AVR's coarsest drive
    assert np.all(np.abs(np.array(status["measured"]) - q[-1]) <= step)


def test_a_repeated_set_is_acknowledged_again_without_moving(wire):
    target = middle(wire)
    assert wire.ask("BEG").ints() == [-1]
    ack = wire.ask("SET", 0, *target)
    assert ack.type == "ACK" and ack.ints()[0] == 0
    settled = wire.settle()
    lo, _, _ = limits(wire)
    again = wire.ask("SET", 0, *[int(x) for x in lo])  # index 0 again, other joints: no new motion
    assert again.type == "ACK" and again.ints() == [0, *settled]
    time.sleep(0.3)
    state, last, measured = wire.status()
    assert (state, last, measured) == (0, 0, settled)


def test_a_gap_is_refused_and_the_next_index_still_accepted(wire):
    target = middle(wire)
    wire.ask("BEG")
    assert wire.ask("SET", 0, *target).type == "ACK"
    for index in (2, 5, -1, 2**31 - 1):
        frame = wire.ask("SET", index, *target)
        assert (frame.type, frame.fields) == ("NAK", (str(index), "gap"))
    assert wire.status()[1] == 0
    assert wire.ask("SET", 1, *target).ints()[0] == 1
    assert wire.status()[1] == 1


def test_limits_are_inclusive_and_one_unit_beyond_is_refused(wire):
    lo, hi, _ = limits(wire)
    base = middle(wire)
    wire.ask("BEG")
    index = 0
    for j in range(4):
        for value, ok in ((lo[j], True), (hi[j], True), (lo[j] - 1, False), (hi[j] + 1, False)):
            q = list(base)
            q[j] = int(value)
            frame = wire.ask("SET", index, *q)
            if ok:
                assert frame.type == "ACK" and frame.ints()[0] == index, (j, value, frame)
                index += 1
            else:
                assert (frame.type, frame.fields) == ("NAK", (str(index), "limits")), (j, value, frame)
    assert wire.status()[1] == index - 1


# ------------------------------------------------------------------ hostile lines
def crc_line(body: bytes, prefix: bytes = b"") -> bytes:
    return prefix + b"$" + body + b"*" + f"{p.checksum(body):04X}".encode() + b"\n"


HOSTILE = [  # (line, expected reply: None, or (type, fields))
    (b"$7,HEL,1*0000\n", ("NAK", ("7", "checksum"))),  # wrong checksum
    (b"$8,HEL,1*c9ac\n", ("NAK", ("8", "checksum"))),  # the right CRC (C9AC) in lower case
    (crc_line(b"9,hel,1"), ("NAK", ("9", "checksum"))),  # not three capital letters
    (crc_line(b"10,HEL,\xe9"), ("NAK", ("10", "checksum"))),  # not ASCII
    (crc_line(b"007,HEL,1"), None),  # leading zeros: no readable sequence number
    (crc_line(b"65536,HEL,1"), None),
    (b"no dollar here\n", None),
    (crc_line(b"11,XYZ"), ("NAK", ("11", "unknown"))),
    (crc_line(b"12,ACK,0,1,2,3,4"), ("NAK", ("12", "unknown"))),
    (crc_line(b"13,HEL,+1"), ("NAK", ("13", "format"))),
    (crc_line(b"14,HEL"), ("NAK", ("14", "format"))),
    (crc_line(b"15,LIM,1"), ("NAK", ("15", "format"))),
    (crc_line(b"16,SET,0,1,2,3"), ("NAK", ("16", "format"))),
    (crc_line(b"17,SET,0,1,2,3,4,5"), ("NAK", ("17", "format"))),
    (crc_line(b"18,SET,0,1,2,3,-0"), ("NAK", ("18", "format"))),
    (crc_line(b"19,SET,0,1,2,3,2147483648"), ("NAK", ("19", "format"))),
    (crc_line(b"20,STA,"), ("NAK", ("20", "format"))),
    (crc_line(b"21,HEL,1", prefix=b"boot banner \x01\xff "), ("HEL", None)),  # noise before '$' is ignored
    (crc_line(b"22,HEL,1")[:-1] + b"\r\n", ("HEL", None)),  # a '\r' before the '\n'
]
assert p.checksum(b"8,HEL,1") == 0xC9AC


def test_damaged_and_malformed_lines_get_the_documented_answer(wire):
    for line, expected in HOSTILE:
        frame = wire.answered(line)
        if expected is None:
            assert frame is None, (line, frame)
        else:
            assert frame is not None and frame.type == expected[0], (line, frame)
            if expected[1] is not None:
                assert frame.fields == expected[1], (line, frame)
    assert wire.status()[1] == -1  # none of it was a set


def test_a_120_byte_line_is_answered_and_a_longer_one_is_dropped_whole(wire):
    frame = crc_line(b"30,HEL,1")
    exact = b"x" * (120 - len(frame)) + frame
    assert len(exact) == 120 and wire.answered(exact).type == "HEL"
    assert wire.answered(b"x" + exact) is None  # 121 bytes: no answer
    assert wire.answered(b"$" * 500 + b"\n") is None  # a flood without newline
    assert wire.answered(b"A" * 300 + frame) is None  # the frame at the end of an overlong line is dropped with it
    assert wire.ask("HEL", 1).type == "HEL"  # and the next line is read afresh


# ------------------------------------------------------------------ e-stop and resume
def test_estop_stops_refuses_sets_until_res_and_resume_continues(wire):
    lo, hi, _ = limits(wire)
    wire.ask("BEG")
    assert wire.ask("SET", 0, *[int(x) for x in lo + (hi - lo) // 50]).type == "ACK"  # near home (see far_move)
    wire.settle()
    far = [int(x) for x in hi]
    assert wire.ask("SET", 1, *far).type == "ACK"  # a long move...
    time.sleep(0.1)
    frame = wire.ask("EST", 1, 2, 3)  # ...stopped, whatever EST's fields
    assert (frame.type, frame.ints()) == ("EST", [1])
    state, last, stopped = wire.status()
    assert (state, last) == (2, 1)
    time.sleep(0.3)
    assert wire.status() == (2, 1, stopped)  # the joints settled without moving again
    for index in (2, 1, 7):
        nak = wire.ask("SET", index, *far)
        assert (nak.type, nak.fields) == ("NAK", (str(index), "estop"))
    resumed = wire.ask("RES").ints()
    if resumed == [-1]:  # steppers stopped at speed may have lost steps: homed again, the stream forgotten
        wire.until_homed()
        state, last, measured = wire.status()
        assert state == 0 and last == -1 and measured == [int(x) for x in lo], measured  # at home (the low limits)
        wire.ask("BEG")
        assert wire.ask("SET", 0, *middle(wire)).ints()[0] == 0
        return
    assert resumed == [1]
    state, last, measured = wire.status()
    assert state == 0 and last == 1 and measured == stopped  # RES does not resume the dropped target
    assert wire.ask("SET", 2, *middle(wire)).ints()[0] == 2


def test_resume_on_a_new_link_continues_after_the_controllers_last_set(controller):
    q = None
    with connect(controller.url, timeout=0.5) as link:
        lo, hi = link.limits[:, 0], link.limits[:, 1]
        q = lo + (hi - lo) * (0.45 + 0.05 * np.linspace(0.0, 1.0, 30)[:, None])
        link.approach(q[0], speed_fraction=1.0, progress=False)
        thread_run = link.stream(q[:12], rate_hz=50, progress=False)
        assert thread_run.last_acknowledged == 11
    with connect(controller.url, timeout=0.5) as link:
        assert link.status()["last"] == 11
        run = link.stream(q, rate_hz=50, start=12, progress=False)
        assert [entry[0] for entry in run.log] == list(range(12, 30))
        assert link.status()["last"] == 29


# ------------------------------------------------------------------ bursts: what real hosts send
def ask_after_a_burst(wire, kind, *fields, attempts: int = 15):
    """Ask ``kind`` as a host does after a burst: a newline first, which ends any frame the burst left cut in
    the controller's line buffer (a line without its '$' gets no answer, one with it NAK checksum), then the
    request, sent again until answered, skipping late answers to the burst."""
    sent = set()
    for _ in range(attempts):
        wire.seq += 1
        sent.add(wire.seq)
        wire.send(b"\n" + p.encode(wire.seq, kind, *fields))
        while (frame := wire.reply(timeout=1.0)) is not None:
            if frame.seq in sent:
                if frame.type == "NAK" and frame.fields[1:] == ("checksum",):
                    break  # that attempt was damaged (glued to a cut frame): send it again at once
                return frame
    raise AssertionError(f"no answer to {kind} after the burst in {attempts} attempts")


@pytest.mark.parametrize("kind, count", [("LIM", 20), ("HEL", 64)])
def test_an_est_after_a_burst_of_requests_still_stops_the_controller(wire, kind, count):
    """A burst written at once, an EST last: the replies may outgrow a small controller's receive buffer while
    it answers (frames of the burst are then lost, unanswered or NAK checksum: PROTOCOL.md), but the EST
    takes effect."""
    fields = (1,) if kind == "HEL" else ()
    wire.ask("BEG")
    assert wire.ask("SET", 0, *middle(wire)).type == "ACK"
    burst = b"".join(p.encode(300 + k, kind, *fields) for k in range(count)) + p.encode(299, "EST")
    wire.send(burst)
    answers = []
    while (frame := wire.reply(timeout=3.0)) is not None:  # until the controller has been quiet for 3 s
        answers.append(frame)
    burst_answers = [f.seq for f in answers if 300 <= f.seq < 300 + count]
    assert burst_answers == sorted(burst_answers), burst_answers  # answered in the order sent
    assert all(f.type in (kind, "NAK") for f in answers if 300 <= f.seq < 300 + count)
    state, last = ask_after_a_burst(wire, "STA").ints()[:2]
    assert state == 2 and last == 0, (state, last, len(answers))  # e-stopped, with or without its answer
    nak = ask_after_a_burst(wire, "SET", 1, *middle(wire))
    assert (nak.type, nak.fields) == ("NAK", ("1", "estop"))
    assert ask_after_a_burst(wire, "EST").type == "EST"  # the host's resend is answered
    assert ask_after_a_burst(wire, "RES").type == "RES"


def far_move(wire):
    """A fresh stream and a move under way (set 1, from 2 % to 10 % of each joint's range): something for an EST
    to stop, near home (the AVR homes again after it: simavr runs the real motion, at the real speeds)."""
    lo, hi, _ = limits(wire)
    wire.ask("BEG")
    assert wire.ask("SET", 0, *[int(x) for x in lo + (hi - lo) // 50]).type == "ACK"
    wire.settle()
    assert wire.ask("SET", 1, *[int(x) for x in lo + (hi - lo) // 10]).type == "ACK"


def still(wire, seconds: float = 0.4):
    """The measured joints now and ``seconds`` later are the same (no step after the EST was answered)."""
    before = ask_after_a_burst(wire, "STA").ints()
    time.sleep(seconds)
    after = ask_after_a_burst(wire, "STA").ints()
    return before[2:6] == after[2:6], (before, after)


def resume_after_estop(wire):
    if ask_after_a_burst(wire, "RES").ints() == [-1]:
        wire.until_homed()


def burst_positions(n: int = 64, seed: int = 7) -> list[int]:
    """First, last and one seeded place between (every place is tried at rest, below)."""
    rng = np.random.default_rng(seed)
    return [0, int(rng.integers(1, n - 1)), n - 1]


def test_an_est_anywhere_in_a_burst_of_64_stops_the_moving_arm_and_no_step_follows_its_answer(controller):
    """64 frames written at once while the arm moves, the EST at the first, the last and a seeded place
    between; the other 63 are the requests a host sends (STA, LIM, HEL, DIA). The controller ends e-stopped,
    its joints never move after the EST's answer (STA, and on the AVR the simulator's counted pulses), and
    each frame of the burst is answered in order or counted as dropped (DIA)."""
    wire = Wire(controller.url)
    try:
        assert ask_after_a_burst(wire, "HEL", 1).type == "HEL"
        wire.until_homed()
        kinds = [("STA",), ("LIM",), ("HEL", 1), ("DIA",)]
        for round_, position in enumerate(burst_positions()):
            far_move(wire)
            dropped_before = wire.diagnostics()[1]
            first = 1000 + 100 * round_  # each round its own sequence numbers: a late answer is not this round's
            frames = [p.encode(first + k, *kinds[k % 4]) for k in range(64)]
            frames[position] = p.encode(first + position, "EST")
            wire.send(b"".join(frames))
            answers = []
            while (frame := wire.reply(timeout=0.3)) is not None:  # until the line is quiet
                answers.append(frame)
            seqs = [f.seq for f in answers if first <= f.seq < first + 64]
            assert seqs == sorted(seqs), (position, seqs)
            est = [f for f in answers if f.type == "EST"]
            if controller.kind == "avr":
                pulses_at_answer = controller.dump()["pulses"]
            state, last = ask_after_a_burst(wire, "STA").ints()[:2]
            assert (state, last) == (2, 1), (position, state, last)
            unmoved, seen = still(wire)
            assert unmoved, (position, seen)
            if controller.kind == "avr" and est:
                assert controller.dump()["pulses"] == pulses_at_answer, position
            rx_lost, dropped = [int(x) for x in ask_after_a_burst(wire, "DIA").fields[:2]]
            if rx_lost == 0:  # every frame arrived whole: each one was answered, or its answer counted
                assert len(seqs) + (dropped - dropped_before) == 64, (position, len(seqs), dropped - dropped_before)
            resume_after_estop(wire)
    finally:
        wire.close()


def test_pipelined_sets_take_effect_once_in_order_and_a_host_resending_the_rest_ends_on_the_last(wire):
    """20 SETs written at once (a host that pipelines). Each answer is the ACK of its own set, in order, or a
    refusal that moves nothing: NAK checksum for a frame damaged by a full receive buffer, then NAK gap for the
    sets after it; answers that did not fit the transmit buffer are counted as dropped (DIA). The sets accepted
    are 0, 1, … without a hole; the host resends the rest one by one, and the arm settles on the 20th."""
    lo, hi, _ = limits(wire)
    wire.ask("BEG")
    targets = [[int(x) for x in lo + (hi - lo) * (30 + k) // 100] for k in range(20)]
    dropped_before = wire.diagnostics()[1]
    wire.send(b"".join(p.encode(500 + k, "SET", k, *targets[k]) for k in range(20)))
    answers = []
    while (frame := wire.reply(timeout=3.0)) is not None:
        if 500 <= frame.seq < 520 or frame.fields[1:] != ("checksum",):  # a damaged line's NAK echoes any seq
            answers.append(frame)
    assert [f.seq for f in answers] == sorted(f.seq for f in answers)
    acked = [f.ints()[0] for f in answers if f.type == "ACK"]
    assert all(f.ints()[0] == f.seq - 500 for f in answers if f.type == "ACK"), answers
    assert all(f.type == "ACK" or f.fields[1] in ("checksum", "gap") for f in answers), answers
    last = ask_after_a_burst(wire, "STA").ints()[1]
    assert acked == list(range(len(acked))) and (not acked or last >= acked[-1]), (acked, last)
    rx_lost, dropped = [int(x) for x in ask_after_a_burst(wire, "DIA").fields[:2]]
    if rx_lost == 0:  # every frame arrived whole: each was answered, or its answer counted as dropped
        assert len(answers) + dropped - dropped_before == 20, (len(answers), dropped - dropped_before)
        assert last == 19
    for k in range(last + 1, 20):  # what a host does next: the rest, stop and wait
        assert wire.ask("SET", k, *targets[k]).ints()[0] == k
    assert wire.status()[1] == 19
    measured = wire.settle(timeout=120)
    assert all(abs(m - t) <= 100 for m, t in zip(measured, targets[-1])), (measured, targets[-1])


def test_a_host_that_never_reads_cannot_stop_the_controller_hearing_an_est(wire):
    """300 requests written without reading a single answer (the answers pile up on the line), then an EST:
    the controller still e-stops, and answers again once the host reads."""
    far_move(wire)
    wire.send(b"".join(p.encode(600 + k % 5000, "STA") for k in range(300)) + p.encode(599, "EST"))
    time.sleep(2.0)
    wire.port.reset_input_buffer()
    state, last = ask_after_a_burst(wire, "STA").ints()[:2]
    assert (state, last) == (2, 1)
    unmoved, seen = still(wire)
    assert unmoved, seen


# ------------------------------------------------------------------ the C core against the emulator
def fuzz_stream(rng: np.random.Generator, limits_wire) -> list[bytes]:
    """One seeded stream of lines a host (or line noise) may send: requests with good and bad fields, sets in
    and out of the limits and out of order, EST/RES, damaged checksums, overlong lines, junk, all in one burst."""
    lo, hi = limits_wire
    kinds = ["HEL", "LIM", "BEG", "STA", "RES", "SET", "SET", "SET", "EST", "DIA", "ACK", "XYZ"]
    lines = []
    for _ in range(int(rng.integers(1, 12))):
        roll = rng.random()
        seq = int(rng.integers(0, 65536))
        if roll < 0.08:  # junk without a frame, or an overlong line
            junk = bytes(int(b) for b in rng.integers(32, 127, size=int(rng.integers(0, 200))))
            lines.append(junk.replace(b"$", b"#") + b"\n")
            continue
        kind = str(rng.choice(kinds))
        if kind == "SET":
            index = int(rng.integers(-1, 4))
            q = [int(rng.integers(lo[j] - 2, hi[j] + 3)) if rng.random() < 0.3 else
                 int(rng.integers(lo[j], hi[j] + 1)) for j in range(4)]
            fields = [index, *q]
        elif kind == "HEL":
            fields = [int(rng.choice([1, 1, 2]))]
        else:
            fields = [] if rng.random() < 0.9 else [int(rng.integers(-5, 5))]
        line = p.encode(seq, kind, *fields) if kind in p.TYPES else \
            crc_line(f"{seq},{kind}".encode())
        if rng.random() < 0.1:  # one damaged byte before the checksum
            k = int(rng.integers(1, line.index(b"*")))
            line = line[:k] + bytes([line[k] ^ 0x20]) + line[k + 1:]
        lines.append(line)
    return lines


def comparable(frame):
    """What two controllers must agree on: everything but measured joints, STA's moving/idle, HEL's name and
    LIM's speeds (each its own drive)."""
    fields = list(frame.fields)
    if frame.type == "LIM":
        fields = fields[:8]
    elif frame.type == "ACK":
        fields = fields[:1]
    elif frame.type == "STA":
        fields = ["estopped" if fields[0] == "2" else "running", fields[1]]
    elif frame.type == "HEL":
        fields = fields[:1]
    return frame.seq, frame.type, tuple(fields)


def answers_up_to(wire, sentinel: int) -> list:
    got = []
    while True:
        frame = wire.reply(timeout=10.0)
        assert frame is not None, f"no answer to the sentinel STA {sentinel}"
        if frame.type == "STA" and frame.seq == sentinel:
            return got
        got.append(comparable(frame))


def test_the_c_core_answers_every_fuzzed_stream_as_the_emulator_does():
    """A differential fuzz, seeded and bounded: 400 streams, each written at once, to the host build of the C
    core and to the Python emulator; after each, a sentinel STA. Both must give the same answers in the same
    order (measured joints aside, which each controller's motion makes its own)."""
    controllers = [start("emulator"), start("host")]
    wires = [Wire(c.url) for c in controllers]
    try:
        for w in wires:
            assert ask_after_a_burst(w, "HEL", 1).type == "HEL"
        lo, hi, _ = limits(wires[0])
        assert [list(x) for x in limits(wires[1])[:2]] == [list(lo), list(hi)]
        rng = np.random.default_rng(20261218)
        for case in range(400):
            stream = fuzz_stream(rng, (lo, hi))
            sentinel = 60000 + case
            seen = []
            for w in wires:
                w.send(b"".join(stream) + p.encode(sentinel, "STA"))
                seen.append(answers_up_to(w, sentinel))
            assert seen[0] == seen[1], (case, stream, seen)
    finally:
        for w in wires:
            w.close()
        for c in controllers:
            c.close()


def test_an_est_at_each_of_the_64_places_of_a_burst_stops_the_controller(wire):
    """For every position k of a 64-frame burst (STA, LIM, HEL and DIA requests), an EST there: the controller
    ends e-stopped and resumes on RES. A STA sent once the line is quiet (again until answered) reads the state
    after each burst."""
    kinds = [("STA",), ("LIM",), ("HEL", 1), ("DIA",)]
    for position in range(64):
        first = 2000 + 70 * position
        frames = [p.encode(first + k, *kinds[k % 4]) for k in range(64)]
        frames[position] = p.encode(first + position, "EST")
        wire.send(b"".join(frames))
        while wire.reply(timeout=0.1) is not None:  # the burst's answers, until the line is quiet
            pass
        sentinel = ask_after_a_burst(wire, "STA")
        state, last = sentinel.ints()[:2]
        assert state == 2, (position, state)
        assert ask_after_a_burst(wire, "RES").type == "RES"
        assert ask_after_a_burst(wire, "STA").ints()[0] != 2, position
