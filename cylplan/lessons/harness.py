"""The engine behind every exercise: run a student's answer on decisive and random cases, fairly.

Fair to the student: the answer gets plain copies of the inputs, and whatever it
returns or raises becomes a sentence, never a traceback. Hard to fool: the
answer runs in its own locked-down process (``cylplan.lessons.sandbox``), with
a time and a memory limit, where neither this checker, nor the expected
values, nor the library code the exercise replaces can be reached; the
expected values are computed here, in a process that never runs student code.
The cases include the decisive ones (grazing contacts, core crossings, sector
edges, singular angles), which carry half the points: an answer that gets any
of them wrong scores at most half, so the mistake an exercise exists to catch
costs what it should. They run on several arm geometries (``ARMS``, one with
a2 = 0). When a wrong answer matches a known mistake (degrees for radians, a
missing 2π wrap, a flipped sign, the paper's printed formula, a hard-coded
default arm …) on every case, the message names it.
"""

from __future__ import annotations

import copy
import math
import textwrap
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..arm import Arm
from . import sandbox
from .sandbox_child import TooBig, plain


class Points(float):
    """A cell's partial credit: a number for nbgrader (its plain-text output, ``0.5``), and in words for the
    student who reads the cell's output in the Lab (``0.5 of 2 points``)."""

    def __new__(cls, value: float, max_points: float):
        points = super().__new__(cls, value)
        points.max_points = float(max_points)
        return points

    def __reduce__(self):
        return Points, (float(self), self.max_points)

    def _repr_html_(self) -> str:
        return f"<p>{float(self):g} of {self.max_points:g} points</p>"


@dataclass(frozen=True)
class Feedback:
    """What a check says: ``passed``, ``attempted``, ``score`` (0 to 1) and ``message``.

    ``score`` is the share of cases right, capped at one half when any decisive case is wrong.
    """

    exercise: str
    passed: bool
    attempted: bool
    score: float
    message: str
    cases: int = 0

    def points(self, max_points: float) -> Points:
        """Partial credit for nbgrader: the score times the cell's points (``Points``: a float)."""
        return Points(round(float(self.score) * float(max_points), 4), max_points)

    def __str__(self) -> str:
        """The sentence as a student reads it, wrapped to 100 columns (nbgrader's feedback does not wrap)."""
        mark = "passed" if self.passed else ("not attempted" if not self.attempted else "not yet")
        return textwrap.fill(f"[{self.exercise}] {mark}: {self.message}", width=100, subsequent_indent="    ",
                             break_long_words=False, break_on_hyphens=False)

    def _repr_pretty_(self, printer, cycle):
        printer.text(str(self))


@dataclass(frozen=True)
class Case:
    """One call: its arguments and, for decisive cases, what makes it decisive."""

    args: tuple
    label: str = "random case"
    hidden: dict = None  #: what the checker knows of the case and the answer is not told (a controller's faults)


@dataclass(frozen=True)
class Mistake:
    """A known wrong answer: ``predict(*args)`` is what it returns; ``sentence`` names it.

    ``targeted``: the mistake the exercise exists to catch; its decisive cases must
    cost it at least half the points (the tests check that they do).
    """

    sentence: str
    predict: Callable[..., Any]
    targeted: bool = True


@dataclass(frozen=True)
class Exercise:
    """One exercise of the course: what the student writes, and how it is judged."""

    name: str
    title: str
    signature: str                     #: "fk(q, arm) -> [x, y, z]"
    cases: Callable[..., list]         #: cases(seed) builds the list of ``Case`` (random ones drawn from seed)
    expected: Callable[..., Any]       #: the reference answer, from the library
    judge: Callable[[Any, Any], str | None]  #: None when got matches want, else what is wrong
    accept: Callable[[Any], Any]       #: turns the student's return value into the judged form, or raises WrongType
    tools: tuple = ()                  #: the library modules the answer may use (none: it writes everything)
    mistakes: tuple = ()
    lesson: str = ""
    validate: Callable[..., str | None] | None = None  #: judges a result by its properties (for open answers)
    takes_case: bool = True            #: False: the student's function takes no arguments (the capstone)
    time_limit: float = 10.0           #: CPU seconds the answer gets for all its cases together
    score: Callable | None = None      #: (cases, right flags) -> score, for an exercise with its own rubric
    service: Callable | None = None    #: case args -> sandbox.Service that answers the answer's send and judges


class WrongType(Exception):
    """The student's function returned something of the wrong type or shape; the message says what."""


# ----------------------------------------------------------------------------- the arms every check runs on
ARMS = (
    Arm(),                                                       # the assumed default: d1 250, a2 30, a3 60, d4 120
    Arm(a2=0.0),                                                 # no offset: atan2(y, x) is right only here
    Arm(d1=200.0, a2=80.0, a3=100.0, d4=150.0,                   # another arm, with a wider q1 range
        q1_limits=(math.radians(-20.0), math.radians(250.0))),
)
ARM_NAMES = ("the default arm", "an arm with a2 = 0", "Arm(d1=200, a2=80, a3=100, d4=150, q1 in [-20°, 250°])")
ARM_JITTER_MM = 8.0   #: how far ``arms(seed)`` moves each length of ``ARMS`` (a2 = 0 stays 0)
ARM_JITTER_DEG = 2.0  #: and each of q1's limits


def arms(seed: int) -> tuple[Arm, ...]:
    """The arms the cases of one grading run on: each of ``ARMS`` with its lengths and q1 limits moved a little.

    Every decisive case is built from the arm's numbers (the inner radius, the
    tangent sector edges, the arm's height), so it moves with them: the seed that
    draws the random cases also places the decisive ones, and no table of inputs
    copied from the public generators meets a case that grades. The moves keep
    each arm what it is there for: a2 = 0 stays 0 and the wide arm's q1 range
    stays over 180°.
    """
    rng = np.random.default_rng([7, int(seed)])

    def moved(arm: Arm) -> Arm:
        d1, a2, a3, d4 = (v + float(rng.uniform(-ARM_JITTER_MM, ARM_JITTER_MM)) if v else 0.0
                          for v in (arm.d1, arm.a2, arm.a3, arm.d4))
        q1 = tuple(v + math.radians(float(rng.uniform(-ARM_JITTER_DEG, ARM_JITTER_DEG))) for v in arm.q1_limits)
        return Arm(d1=d1, a2=a2, a3=a3, d4=d4, q1_limits=q1, q2_limits=arm.q2_limits, q3_limits=arm.q3_limits,
                   q4_limits=arm.q4_limits)

    return tuple(moved(arm) for arm in ARMS)


def arm_name(arm: Arm) -> str:
    for known, name in zip(ARMS, ARM_NAMES):
        if arm == known:
            return name
    low, high = (math.degrees(v) for v in arm.q1_limits)
    return (f"Arm(d1={arm.d1:.1f}, a2={arm.a2:.1f}, a3={arm.a3:.1f}, d4={arm.d4:.1f}, "
            f"q1 in [{low:.1f}°, {high:.1f}°])")


# ----------------------------------------------------------------------------- accepting return values
def vector(n: int, what: str):
    """Accept any sequence of ``n`` finite numbers."""
    def accept(value):
        if isinstance(value, (str, bytes)) or value is None:
            raise WrongType(f"returned {_kind(value)}; it should return {what}")
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise WrongType(f"returned {_kind(value)}; it should return {what}") from None
        if array.shape != (n,):
            raise WrongType(f"returned an array of shape {array.shape}; it should return {what}")
        if not np.isfinite(array).all():
            raise WrongType(f"returned {_short(array)}, which is not finite; it should return {what}")
        return array
    return accept


def boolean(value):
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)) and value in (0, 1):
        return bool(value)
    if isinstance(value, np.ndarray) and value.shape in ((), (1,)) and value.dtype == bool:
        return bool(value.reshape(-1)[0])
    raise WrongType(f"returned {_kind(value)}; it should return True or False")


def scalar_or_none(what: str):
    def accept(value):
        if value is None:
            return None
        if isinstance(value, (bool, np.bool_, str, bytes)):
            raise WrongType(f"returned {_kind(value)}; it should return {what}")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise WrongType(f"returned {_kind(value)}; it should return {what}") from None
        if not math.isfinite(number):
            raise WrongType(f"returned {number}; it should return {what}")
        return number
    return accept


def _kind(value) -> str:
    if isinstance(value, sandbox.Opaque):
        if value.error:
            return f"a {value.type_name} that cannot be read as numbers ({value.error})"
        return f"a {value.type_name} {_clip(value.text, 60)}"
    if isinstance(value, sandbox.TooLarge):
        return f"{value.what}, far too large"
    if value is None:
        return "None (did the function forget to return?)"
    if isinstance(value, str):
        return f"the text {value[:40]!r}"
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    return f"a {type(value).__name__} {_short(value)}"


# ----------------------------------------------------------------------------- judging
def close(tolerance: float, unit: str = ""):
    """Vectors equal within ``tolerance``."""
    def judge(got, want):
        error = float(np.abs(np.asarray(got, dtype=float) - np.asarray(want, dtype=float)).max())
        return None if error <= tolerance else f"off by {error:.3g}{unit}"
    return judge


def same(what: str):
    def judge(got, want):
        return None if got == want else f"the answer is {want}: {what}"
    return judge


def matches(got, predicted) -> bool:
    """Does a student's (accepted) value equal what a known mistake predicts?"""
    if predicted is None or got is None:
        return predicted is None and got is None
    if isinstance(predicted, (bool, np.bool_)):
        return bool(got) == bool(predicted)
    if isinstance(predicted, (bytes, str)):
        return got == predicted
    try:
        a, b = np.asarray(got, dtype=float), np.asarray(predicted, dtype=float)
    except (TypeError, ValueError):
        return False
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=1e-6, atol=1e-6))


# ----------------------------------------------------------------------------- the run
DECISIVE_WEIGHT = 0.5  #: a wrong decisive case caps the score at this


def run(exercise: Exercise, answer: dict, seed: int = 0) -> Feedback:
    """Grade an answer (``sandbox.from_function`` or ``sandbox.from_cells``) in its own process."""
    cases = exercise.cases(seed)
    services = [exercise.service(*c.args, **(c.hidden or {})) for c in cases] if exercise.service else None
    result = sandbox.run_answer(answer, [c.args for c in cases], tools=exercise.tools,
                                takes_case=exercise.takes_case, cpu_seconds=exercise.time_limit, services=services)
    return judge_run(exercise, cases, result, services)


def run_in_process(exercise: Exercise, function, seed: int = 0) -> Feedback:
    """Judge a trusted function in this process: how the tests try the judging on the known mistakes.

    Grades never come from here (the function runs beside the expected values);
    the return values go through the same plain encoding as a sandboxed answer's.
    """
    cases = exercise.cases(seed)
    services = [exercise.service(*c.args, **(c.hidden or {})) for c in cases] if exercise.service else None
    outcomes = []
    for k, case in enumerate(cases):
        args = copy.deepcopy(case.args)
        if services:
            args = tuple(services[k].call if isinstance(a, sandbox.LinkToController) else a for a in args)
        try:
            value = function(*args) if exercise.takes_case else function()
        except NotImplementedError:
            outcomes.append(sandbox.Outcome("not_implemented"))
            continue
        except Exception as error:  # noqa: BLE001 - a predictor that does not apply: the case is wrong
            outcomes.append(sandbox.Outcome("raised", error=type(error).__name__, message=str(error)))
            continue
        try:
            encoded = plain(value, [10_000_000])
        except TooBig as error:
            encoded = {"t": "toobig", "what": str(error)}
        outcomes.append(sandbox.Outcome("value", sandbox.decode_value(encoded)))
    return judge_run(exercise, cases, sandbox.Run(outcomes=outcomes), services)


def judge_run(exercise: Exercise, cases: list, result: "sandbox.Run", services=None) -> Feedback:
    """Compare each case's outcome with the expected value, computed here; score and explain."""
    name = exercise.name
    if result.problem and all(o is None for o in result.outcomes):
        return Feedback(name, False, True, 0.0, _capital(result.problem) + _printed(result) + ".", len(cases))
    if any(o is not None and o.kind == "not_implemented" for o in result.outcomes):
        return Feedback(name, False, False, 0.0, "the function still raises NotImplementedError: write its body",
                        len(cases))
    wrong: list[tuple[Case, Any, str]] = []
    answers: list[tuple[Case, Any]] = []   # every accepted answer, for naming the mistake
    for k, (case, outcome) in enumerate(zip(cases, result.outcomes)):
        if outcome is None:
            wrong.append((case, None, "not reached"))
            continue
        if outcome.kind == "raised":
            wrong.append((case, None, f"it raised {outcome.error}: {_clip(outcome.message)}"))
            continue
        problem, got = _judge_value(exercise, case, outcome.value, services[k] if services else None)
        if got is not _UNREAD:
            answers.append((case, got))
        if problem:
            wrong.append((case, None if got is _UNREAD else got, problem))
    right = [all(c is not w[0] for w in wrong) for c in cases]
    score = exercise.score(cases, right) if exercise.score else _score(cases, right)
    if not wrong and not result.problem:
        decisive = sorted({c.label for c in cases if c.label != "random case"})
        extra = f", including {_and(decisive)}" if decisive else ""
        arms = {a for c in cases for a in c.args if isinstance(a, Arm)}
        where = f" on {len(arms)} arm geometries" if len(arms) > 1 else ""
        return Feedback(name, True, True, 1.0, f"right on all {len(cases)} cases{where}{extra}", len(cases))
    head = _capital(result.problem) + ". " if result.problem else ""
    first = next((w for w in wrong if w[2] != "not reached"), None)
    if first is None:
        message = head + f"{len(wrong)} of {len(cases)} cases not reached" + _printed(result) + "."
        return Feedback(name, False, True, score, message, len(cases))
    case, got, problem = first
    shown = ""
    if got is not None and exercise.validate is None and exercise.service is None:
        shown = f" (got {_short(got)}, expected {_short(exercise.expected(*copy.deepcopy(case.args), **(case.hidden or {})))})"
    message = (head + f"{len(wrong)} of {len(cases)} cases wrong. First: {case.label}, input {_short(case.args)}: "
               f"{problem}{shown}.")
    if exercise.score is None and sum(right) / len(cases) > DECISIVE_WEIGHT >= score:
        message += " A decisive case is wrong, so the score is at most half."
    diagnosis = _diagnose(exercise, wrong, answers)
    if diagnosis:
        message += " " + diagnosis
    return Feedback(name, False, True, score, message + _printed(result), len(cases))


_UNREAD = object()


def _judge_value(exercise: Exercise, case: Case, raw, service=None):
    """(what is wrong or None, the accepted value or _UNREAD)."""
    try:
        got = exercise.accept(raw)
    except WrongType as error:
        return f"it {error}", _UNREAD
    except Exception as error:  # noqa: BLE001 - a value no accept rule foresaw: it is wrong, and says why
        return f"it returned {_kind(raw)}, which cannot be read ({type(error).__name__})", _UNREAD
    try:
        want = exercise.expected(*copy.deepcopy(case.args), **(case.hidden or {}))
        if service is not None:
            problem = service.verdict(got)
        elif exercise.validate is not None:
            problem = exercise.validate(got, want, *copy.deepcopy(case.args))
        else:
            problem = exercise.judge(got, want)
    except Exception as error:  # noqa: BLE001 - a value the judge cannot compare: wrong, with the reason
        return f"it returned {_kind(raw)}, which cannot be compared with the answer ({type(error).__name__})", got
    return problem, got


def _score(cases, right) -> float:
    share = sum(right) / len(cases)
    decisive_ok = all(r for c, r in zip(cases, right) if c.label != "random case")
    return share if decisive_ok else min(share, DECISIVE_WEIGHT)


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:] if text else text


def _printed(result) -> str:
    text = " ".join(result.printed.split())
    return f" (it printed: {_clip(text, 120)!r})" if text else ""


def _diagnose(exercise: Exercise, wrong, answers) -> str:
    """The sentence of the known mistake that explains the answers, or nothing.

    A mistake is named only when its prediction reproduces every answer on the
    decisive cases (where mistakes differ from one another), every wrong answer
    (up to 20, spread over them) and at least 95 % of up to 60 answers spread
    over the other cases: an answer that makes a different mistake, which
    agrees with this one here and there, is not told it made this one.
    """
    mistaken = [(case, got) for case, got, _ in wrong if got is not None]
    if not mistaken:
        return ""
    mistaken = mistaken[:: max(1, len(mistaken) // 20)][:20]
    decisive = [(case, got) for case, got in answers if case.label != "random case"]
    others = [(case, got) for case, got in answers if case.label == "random case"]
    spread = others[:: max(1, len(others) // 60)][:60]
    best, best_count = None, -1
    for mistake in exercise.mistakes:
        if not all(_predicts(mistake, case, got) for case, got in mistaken + decisive):
            continue
        count = sum(_predicts(mistake, case, got) for case, got in spread)
        if count > best_count and count >= 0.95 * len(spread):
            best, best_count = mistake, count
    return "Looks like " + best.sentence if best is not None else ""


def _predicts(mistake: Mistake, case: Case, got) -> bool:
    try:
        return matches(got, mistake.predict(*copy.deepcopy(case.args)))
    except Exception:  # noqa: BLE001 - a predictor that does not apply to this case
        return False


def _and(items) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _clip(text: str, n: int = 160) -> str:
    return text if len(text) <= n else text[: n - 1] + "…"


def _short(value) -> str:
    if isinstance(value, tuple):
        return "(" + ", ".join(_short(v) for v in value) + ")"
    if isinstance(value, Arm):
        return arm_name(value)
    if isinstance(value, (bytes, str)):
        return repr(value)
    if isinstance(value, list) and value and isinstance(value[0], (list, tuple, np.ndarray)):
        return "[" + ", ".join(_short(v) for v in value[:4]) + (", …" if len(value) > 4 else "") + "]"
    if isinstance(value, (np.ndarray, list)):
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return repr(value)[:80]
        if array.size > 12:
            return f"[{array.shape[0]} rows, first {np.array2string(array[0], precision=3, suppress_small=True)}]"
        return np.array2string(array, precision=3, suppress_small=True)
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value)[:80]

