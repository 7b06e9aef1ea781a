"""The course's exercises and the checkers that grade them (``lessons/``, graded with nbgrader).

``exercises()`` lists the exercise names in the order of the paper;
``check(name, function)`` runs one and returns a ``Feedback`` (``passed``,
``attempted``, ``score`` from 0 to 1, ``message``: the sentence a student
reads). ``describe(name)`` says what the function must do. How a check stays
fair and hard to fool is in ``cylplan.lessons.harness``.
"""

from __future__ import annotations

from .exercises import REGISTRY
from .harness import ARMS, Feedback, run

__all__ = ["exercises", "check", "describe", "Feedback", "ARMS"]


def exercises() -> list[str]:
    """Every exercise name, in the order of the paper."""
    return list(REGISTRY)


def _exercise(name: str):
    if name not in REGISTRY:
        from ..errors import FieldError

        raise FieldError("name", name, f"must be one of the exercises {exercises()}")
    return REGISTRY[name]


def check(name: str, function) -> Feedback:
    """Run exercise ``name`` on the student's ``function``; never raises for anything the function does."""
    return run(_exercise(name), function)


def describe(name: str) -> str:
    """The exercise's title and the signature of the function to write."""
    e = _exercise(name)
    return f"{e.title}: {e.signature}"
