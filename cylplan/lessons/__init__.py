"""The course's exercises and the checkers that grade them (``lessons/``, graded with nbgrader).

``exercises()`` lists the exercise names in the order of the paper;
``check(name, function)`` grades one and returns a ``Feedback`` (``passed``,
``attempted``, ``score`` from 0 to 1, ``message``: the sentence a student
reads). ``describe(name)`` says what the function must do and its time limit.

``check`` sends the function, pickled by value, to a grader process that never
runs student code, which runs it in a locked-down process of its own
(``cylplan.lessons.sandbox``); nbgrader's autograde grades the notebook's cells
the same way (``cylplan.lessons.autograde``). How a check stays fair and hard
to fool is in ``cylplan.lessons.harness``.
"""

from __future__ import annotations

import json
import subprocess
import sys

from .exercises import REGISTRY
from .harness import ARMS, Feedback

__all__ = ["exercises", "check", "describe", "Feedback", "ARMS"]

GRADER_SECONDS = 600.0  #: the grader's own work (the capstone plans 16 scenes) on the busiest machine


def exercises() -> list[str]:
    """Every exercise name, in the order of the paper."""
    return list(REGISTRY)


def _exercise(name: str):
    if name not in REGISTRY:
        from ..errors import FieldError

        raise FieldError("name", name, f"must be one of the exercises {exercises()}")
    return REGISTRY[name]


def check(name: str, function) -> Feedback:
    """Grade ``function`` on exercise ``name`` in processes of its own; never raises for anything the function does."""
    from . import sandbox

    exercise = _exercise(name)
    if not callable(function):
        return Feedback(name, False, False, 0.0, f"expected a function {exercise.signature}, got "
                                                 f"{type(function).__name__}")
    try:
        answer = sandbox.from_function(function)
    except Exception as error:  # noqa: BLE001 - a global the function uses cannot travel: say which kind
        return Feedback(name, False, True, 0.0,
                        f"the function could not be sent to its own process ({type(error).__name__}: "
                        f"{str(error)[:120]}): it uses something that cannot be copied, such as an open file "
                        f"or a widget; make what it needs inside the function")
    try:
        done = subprocess.run([sys.executable, "-I", "-m", "cylplan.lessons.grader", name],
                              input=json.dumps(answer), capture_output=True, text=True, timeout=GRADER_SECONDS)
        return Feedback(**json.loads(done.stdout))
    except (subprocess.TimeoutExpired, ValueError, TypeError) as error:
        detail = getattr(error, "stderr", "") or ""
        return Feedback(name, False, True, 0.0, f"the grader failed ({type(error).__name__}); this is the "
                                                f"checker's fault, not yours: please report it. {detail[-300:]}")


def describe(name: str) -> str:
    """The exercise's title, the signature of the function to write, and its time limit."""
    e = _exercise(name)
    return f"{e.title}: {e.signature} (the check allows {e.time_limit:g} s of CPU time for all its cases)"
