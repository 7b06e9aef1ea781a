"""cylplan: path planning for a 4-DOF cylindrical manipulator among static cylinders.

After "Cylindrical Manipulator Path Planning Among Static Obstacles Using
Artificial Potential Fields"; the paper's errors are corrected and taught.
"""

import os


def _load_source_if_asked_or_stale() -> str:
    """Run the .py sources instead of the mypyc-compiled modules when asked to, or when a source was edited.

    setup.py may compile the planner's modules, recording each source's
    SHA-256; Python would import a compiled file even after its source was
    edited. Here an edit (a source that no longer matches its record) or
    CYLPLAN_PURE_PYTHON=1 makes the whole package load from source, so what
    runs is always what the .py files say.
    """
    import hashlib
    import importlib.machinery as machinery
    import json
    import pathlib
    import sys

    here = pathlib.Path(__path__[0])
    compiled = {so.name.split(".")[0] for suffix in machinery.EXTENSION_SUFFIXES for so in here.glob(f"*{suffix}")}
    record = here / "_compiled_sources.json"
    if not compiled or not record.exists():
        return "plain Python: not compiled at install (no mypyc or no C compiler)"
    digests = json.loads(record.read_text())
    stale = sorted(name for name, digest in digests.items()
                   if name not in compiled or hashlib.sha256((here / f"{name}.py").read_bytes()).hexdigest() != digest)
    if os.environ.get("CYLPLAN_PURE_PYTHON", "") in ("", "0") and not stale:
        return "compiled with mypyc"
    sys.path_importer_cache[str(here)] = machinery.FileFinder(
        str(here), (machinery.SourceFileLoader, machinery.SOURCE_SUFFIXES),
        (machinery.SourcelessFileLoader, machinery.BYTECODE_SUFFIXES))
    if stale:
        return f"plain Python: {', '.join(stale)} edited since the install compiled them (reinstall to compile)"
    return "plain Python: CYLPLAN_PURE_PYTHON=1"


#: How the planner runs: "compiled with mypyc", or "plain Python: …" and why.
KERNEL = _load_source_if_asked_or_stale()

from .arm import ASSUMED_GEOMETRY_NOTE, Arm, WorkspaceBounds
from .errors import CylplanError, FieldError, HardwareError, OutOfWorkspace, ParameterError, SceneError
from .obstacles import Cylinder
from . import planner as _planner_module
from .planner import Plan, PlannerParams, Status, StepRecord, field_at, plan
from .scene import Scene, random_scene
from .verify import Report, verify

from . import hardware  # noqa: E402  (cylplan.hardware.connect, as in the public API; pyserial loads on first use)

#: True when the planner's modules run compiled (see ``KERNEL`` and setup.py).
COMPILED = not str(_planner_module.__file__).endswith(".py")

#: True when the notebooks run under the test suite: live parts take their short path.
RUNNING_AS_TEST = os.environ.get("CYLPLAN_RUNNING_AS_TEST", "") not in ("", "0", "false", "False")

__version__ = "0.1.0"

__all__ = [
    "ASSUMED_GEOMETRY_NOTE", "Arm", "WorkspaceBounds", "CylplanError", "HardwareError",
    "OutOfWorkspace", "SceneError", "FieldError", "ParameterError", "Cylinder", "Scene", "random_scene",
    "Plan", "PlannerParams", "Status", "StepRecord", "plan", "field_at", "Report", "verify", "RUNNING_AS_TEST",
    "hardware", "COMPILED", "KERNEL",
]
