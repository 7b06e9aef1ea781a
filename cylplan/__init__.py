"""cylplan: path planning for a 4-DOF cylindrical manipulator among static cylinders.

After "Cylindrical Manipulator Path Planning Among Static Obstacles Using
Artificial Potential Fields"; the paper's errors are corrected and taught.
"""

import os

from .arm import ASSUMED_GEOMETRY_NOTE, Arm, WorkspaceBounds
from .errors import CylplanError, FieldError, HardwareError, OutOfWorkspace, ParameterError, SceneError
from .obstacles import Cylinder
from .planner import Plan, PlannerParams, Status, StepRecord, field_at, plan
from .scene import Scene, random_scene
from .verify import Report, verify

from . import hardware  # noqa: E402  (cylplan.hardware.connect, as in the public API; pyserial loads on first use)

#: True when the notebooks run under the test suite: live parts take their short path.
RUNNING_AS_TEST = os.environ.get("CYLPLAN_RUNNING_AS_TEST", "") not in ("", "0", "false", "False")

__version__ = "0.1.0"

__all__ = [
    "ASSUMED_GEOMETRY_NOTE", "Arm", "WorkspaceBounds", "CylplanError", "HardwareError",
    "OutOfWorkspace", "SceneError", "FieldError", "ParameterError", "Cylinder", "Scene", "random_scene",
    "Plan", "PlannerParams", "Status", "StepRecord", "plan", "field_at", "Report", "verify", "RUNNING_AS_TEST",
    "hardware",
]
