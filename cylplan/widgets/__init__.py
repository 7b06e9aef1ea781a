"""ipywidgets explorers used by the notebooks: all logic here, the notebooks only display them.

Every explorer is an ``ipywidgets.VBox`` holding its controls, a text readout
and (where it draws in 3-D) a ``Viewer``. Tests drive them from Python by
setting a control's ``value`` or calling ``click()`` on a button, and read the
``readout``, the ``viewer.state`` and the explorer's own attributes.
Degrees appear only on the angle sliders; everything behind them is radians.

| explorer | notebook | what it shows |
|---|---|---|
| ``TeachPendant`` | 01 | the arm posed by its four joints |
| ``WorkspaceProbe`` | 02 | whether a point is in W, and which bound stops it |
| ``VectorExplorer`` | 03 | attract, repel, resultant and step, printed and corrected |
| ``CollisionExplorer`` | 04 | the end-effector and arm tests, printed against exact; the q2 escape |
| ``VirtualGoalExplorer`` | 05 | where the line leaves W, the search for V_g, eq. (27) |
| ``StepExplorer``, ``SceneEditor`` | 07 | a plan step by step; a scene replanned as you drag |
| ``HardwareCell`` | 08 | the real mode's hardware-connect cell |
"""

from .collisions import CollisionExplorer
from .explorers import SceneEditor, StepExplorer, TeachPendant, VectorExplorer, WorkspaceProbe
from .goals import VirtualGoalExplorer
from .hardware import HardwareCell

__all__ = ["TeachPendant", "WorkspaceProbe", "VectorExplorer", "CollisionExplorer", "VirtualGoalExplorer",
           "StepExplorer", "SceneEditor", "HardwareCell"]
