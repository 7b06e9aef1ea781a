"""The typed errors cylplan raises; each message says what is wrong and how to fix it."""

from __future__ import annotations


class CylplanError(Exception):
    """Base class of every error cylplan raises on purpose."""


class FieldError(CylplanError, ValueError):
    """A value that breaks a rule: ``field`` names it, ``value`` is what was found, the message says the fix."""

    def __init__(self, field: str, value, rule: str):
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"{field} {rule} (got {value!r})")


class SceneError(FieldError):
    """A scene file or scene value is invalid; ``field`` is its JSON path, e.g. ``obstacles[2].radius``."""


class ParameterError(FieldError):
    """A planner parameter is invalid; ``field`` is its name in ``PlannerParams``."""


class OutOfWorkspace(CylplanError, ValueError):
    """A point the arm cannot reach: ``point`` and the ``bound`` it breaks."""

    def __init__(self, point, bound: str, detail: str, index=None):
        self.point = point
        self.bound = bound
        self.index = index
        where = "" if index is None else f" (point {index})"
        super().__init__(f"point {tuple(round(float(c), 3) for c in point)}{where} is outside the workspace: {detail}")


class HardwareError(CylplanError, RuntimeError):
    """The link to a controller failed; ``last_acknowledged`` says where to resume, and ``refused`` is the
    controller's NAK reason when it refused the request (``"unknown"``, ``"busy"``, …), else None."""

    def __init__(self, message: str, last_acknowledged: int | None = None, refused: str | None = None):
        self.last_acknowledged = last_acknowledged
        self.refused = refused
        super().__init__(message)


class PathError(FieldError):
    """A file path cylplan will not write (or read): ``field`` names the argument, e.g. ``--out``."""


def shown(value: object) -> object:
    """A value fit for an error message: huge integers and long texts shortened."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"<integer of {len(str(abs(value))) if value.bit_length() < 14000 else 'thousands of'} digits>"
    text = repr(value)
    return value if len(text) <= 80 else text[:80] + "…"
