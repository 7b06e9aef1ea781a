"""The engine behind every exercise: run a student's function on decisive and random cases, fairly.

Fair to the student: each call gets its own deep copy of the inputs, and the
expected value is computed before, on another copy, so an answer that edits
its inputs in place is neither punished nor able to change what it is
compared with. Whatever the function returns or raises becomes a sentence,
never a traceback. Hard to fool: the cases include the decisive ones (grazing
contacts, core crossings, sector edges, singular angles) and run on several
arm geometries (``ARMS``, one with a2 = 0), and an answer that merely calls the
cylplan function it should replace is refused. When a wrong answer matches a
known mistake (degrees for radians, a missing 2π wrap, a flipped sign, the
paper's printed formula, a hard-coded default arm …) the message names it.
"""

from __future__ import annotations

import copy
import math
import types
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..arm import Arm


@dataclass(frozen=True)
class Feedback:
    """What a check says: ``passed``, ``attempted``, ``score`` (0 to 1, the share of cases right) and ``message``."""

    exercise: str
    passed: bool
    attempted: bool
    score: float
    message: str
    cases: int = 0

    def points(self, max_points: float) -> float:
        """Partial credit for nbgrader: the score times the cell's points."""
        return round(float(self.score) * float(max_points), 4)

    def __str__(self) -> str:
        mark = "passed" if self.passed else ("not attempted" if not self.attempted else "not yet")
        return f"[{self.exercise}] {mark}: {self.message}"

    def _repr_pretty_(self, printer, cycle):
        printer.text(str(self))


@dataclass(frozen=True)
class Case:
    """One call: its arguments and, for decisive cases, what makes it decisive."""

    args: tuple
    label: str = "random case"


@dataclass(frozen=True)
class Mistake:
    """A known wrong answer: ``predict(*args)`` is what it returns; ``sentence`` names it."""

    sentence: str
    predict: Callable[..., Any]


@dataclass(frozen=True)
class Exercise:
    """One exercise of the course: what the student writes, and how it is judged."""

    name: str
    title: str
    signature: str                     #: "fk(q, arm) -> [x, y, z]"
    cases: Callable[[], list]          #: builds the seeded list of ``Case``
    expected: Callable[..., Any]       #: the reference answer, from the library
    judge: Callable[[Any, Any], str | None]  #: None when got matches want, else what is wrong
    accept: Callable[[Any], Any]       #: turns the student's return value into the judged form, or raises WrongType
    forbidden: frozenset = frozenset()  #: names an answer may not use (the cylplan functions it replaces)
    mistakes: tuple = ()
    lesson: str = ""
    validate: Callable[..., str | None] | None = None  #: judges a result by its properties (for open answers)
    takes_case: bool = True            #: False: the student's function takes no arguments (the capstone)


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


def arm_name(arm: Arm) -> str:
    for known, name in zip(ARMS, ARM_NAMES):
        if arm == known:
            return name
    return "arm"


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


# ----------------------------------------------------------------------------- refusing the library's own answer
#: Names that are also methods of everyday objects (``"abc".encode()``): refused only when they name cylplan's own.
_COMMON_METHODS = set(dir(str)) | set(dir(bytes)) | set(dir(list)) | set(dir(dict)) | set(dir(np.ndarray))


def _is_cylplan(value) -> bool:
    """Is this one of cylplan's own functions, classes or modules (not a student's function of the same name)?"""
    module = getattr(value, "__module__", None) if not isinstance(value, types.ModuleType) else value.__name__
    return str(module or "").startswith("cylplan")


def library_calls(function, forbidden) -> set[str]:
    """The forbidden cylplan functions an answer uses.

    A plain name (``ik(p, arm)``) counts only when it resolves, in the
    function's globals or closure, to cylplan's own object, so a student's
    helper that happens to share the name is fine. An attribute
    (``arm.ik(p)``, ``vectors.repel_paper``) counts by its name, except a
    name that is also an everyday method (``"abc".encode()``), which counts
    only when the answer also uses a cylplan module.
    """
    found = set()
    scope = dict(getattr(function, "__globals__", {}))
    code = getattr(function, "__code__", None)
    for name, cell in zip(code.co_freevars if code else (), getattr(function, "__closure__", None) or ()):
        try:
            scope[name] = cell.cell_contents  # a name the function takes from an enclosing function
        except ValueError:
            pass
    plain, attributes = _loaded_names(function)
    uses_cylplan_module = any(isinstance(scope.get(n), types.ModuleType) and _is_cylplan(scope.get(n))
                              for n in plain)
    for name in set(forbidden):
        if name in plain and _is_cylplan(scope.get(name)):
            found.add(name)
        elif name in attributes and (name not in _COMMON_METHODS or uses_cylplan_module):
            found.add(name)
    return found


def _codes(function):
    stack = [getattr(function, "__code__", None)]
    while stack:
        code = stack.pop()
        if code is None:
            continue
        yield code
        stack.extend(c for c in code.co_consts if isinstance(c, types.CodeType))


def _loaded_names(function) -> tuple[set[str], set[str]]:
    """(names loaded as globals or from a closure, names loaded as attributes) anywhere in the function."""
    import dis

    plain, attributes = set(), set()
    for code in _codes(function):
        for instruction in dis.get_instructions(code):
            if instruction.opname in ("LOAD_GLOBAL", "LOAD_NAME", "LOAD_DEREF", "LOAD_CLASSDEREF"):
                plain.add(str(instruction.argval))
            elif instruction.opname in ("LOAD_ATTR", "LOAD_METHOD", "IMPORT_FROM"):
                attributes.add(str(instruction.argval))
    return plain, attributes


def names_used(function) -> set[str]:
    """Every global and attribute name a function's code (and the code nested in it) refers to."""
    found: set[str] = set()
    stack = [getattr(function, "__code__", None)]
    while stack:
        code = stack.pop()
        if code is None:
            continue
        found.update(code.co_names)
        found.update(code.co_freevars)
        stack.extend(c for c in code.co_consts if isinstance(c, types.CodeType))
    return found


# ----------------------------------------------------------------------------- the run
def run(exercise: Exercise, function) -> Feedback:
    """Run one exercise; see the module docstring for what makes it fair and hard to fool."""
    name = exercise.name
    if not callable(function):
        return Feedback(name, False, False, 0.0, f"expected a function {exercise.signature}, got {_kind(function)}")
    used = library_calls(function, exercise.forbidden)
    if used:
        calls = ", ".join(sorted(used))
        return Feedback(name, False, True, 0.0,
                        f"this answer calls {calls}, the cylplan code it should replace: write it yourself "
                        f"(the check refuses an answer that uses {calls})")
    cases = exercise.cases()
    wrong: list[tuple[Case, Any, str]] = []
    answers: list[tuple[Case, Any]] = []   # every accepted answer, for naming the mistake
    for case in cases:
        want = exercise.expected(*copy.deepcopy(case.args))
        try:
            raw = function(*copy.deepcopy(case.args)) if exercise.takes_case else function()
        except NotImplementedError:
            return Feedback(name, False, False, 0.0, "not attempted: the function still raises NotImplementedError; "
                                                     "write its body")
        except KeyboardInterrupt:
            raise
        except BaseException as error:  # noqa: BLE001 - a student's bug (even sys.exit()): a sentence, not a traceback
            wrong.append((case, None, f"it raised {type(error).__name__}: {_clip(str(error))}"))
            continue
        try:
            got = exercise.accept(raw)
        except WrongType as error:
            wrong.append((case, raw, f"it {error}"))
            continue
        if exercise.validate is not None:
            problem = exercise.validate(got, want, *copy.deepcopy(case.args))
        else:
            problem = exercise.judge(got, want)
        answers.append((case, got))
        if problem:
            wrong.append((case, got, problem))
    right = len(cases) - len(wrong)
    score = right / len(cases)
    if not wrong:
        decisive = sorted({c.label for c in cases if c.label != "random case"})
        extra = f", including {_and(decisive)}" if decisive else ""
        arms = {a for c in cases for a in c.args if isinstance(a, Arm)}
        where = f" on {len(arms)} arm geometries" if len(arms) > 1 else ""
        return Feedback(name, True, True, 1.0, f"right on all {len(cases)} cases{where}{extra}", len(cases))
    case, got, problem = wrong[0]
    want = exercise.expected(*copy.deepcopy(case.args))
    diagnosis = _diagnose(exercise, wrong, answers)
    message = (f"{len(wrong)} of {len(cases)} cases wrong. First: {case.label}, input {_short(case.args)}: "
               f"{problem}" + ("" if got is None or exercise.validate is not None
                               else f" (got {_short(got)}, expected {_short(want)})") + ".")
    if diagnosis:
        message += " " + diagnosis
    return Feedback(name, False, True, score, message, len(cases))


def _diagnose(exercise: Exercise, wrong, answers) -> str:
    """The sentence of the known mistake that best explains the answers.

    A candidate must reproduce the first five wrong answers; among those, the
    one that reproduces the most (and at least 90 %) of up to 60 answers spread
    over all the cases wins (so "tests only the ends" does not hide "samples 11
    points", and a nearly right answer is not told it made a bigger mistake).
    """
    first = [(case, got) for case, got, _ in wrong[:5] if got is not None]
    if not first:
        return ""
    spread = answers[:: max(1, len(answers) // 60)][:60]
    best, best_count = None, -1
    for mistake in exercise.mistakes:
        if not all(_predicts(mistake, case, got) for case, got in first):
            continue
        count = sum(_predicts(mistake, case, got) for case, got in spread)
        if count > best_count and count >= 0.9 * len(spread):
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

