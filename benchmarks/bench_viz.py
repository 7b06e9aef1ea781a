"""Viewer: Python-side cost of a pose update and of a full redraw, against bare packing of the same commands."""

from __future__ import annotations

import cylplan
from cylplan.viz import meshcat_scene as ms
from cylplan.viz.state import pack
from cylplan.viz.widget import Viewer
from cylplan.widgets import SceneEditor

from common import best_time, row


def main() -> dict:
    scene = cylplan.Scene.example("paper-six-obstacles")
    result = cylplan.plan(scene)
    viewer = Viewer(scene, result)
    joints = result.joints
    k = iter(range(10**9))

    def pose():
        viewer.pose(joints[next(k) % len(joints)])

    def bare_pose():
        return [pack(c) for c in ms.arm_pose_commands(scene.arm, joints[next(k) % len(joints)])]

    pose_time = best_time(pose, number=200)
    bare = best_time(bare_pose, number=200)
    redraw = best_time(lambda: viewer.show_scene(scene, result), number=10)
    bare_redraw = best_time(lambda: [pack(c) for c in ms.scene_commands(scene, result)], number=10)
    print("Viewer (Python side, no browser attached):")
    print(row("arm pose: bare packing [baseline]", bare, unit="ms", scale=1e3))
    print(row("arm pose: Viewer.pose", pose_time, bare, unit="ms", scale=1e3))
    print(row("full redraw with path: bare packing [baseline]", bare_redraw, unit="ms", scale=1e3))
    print(row("full redraw with path: Viewer.show_scene", redraw, bare_redraw, unit="ms", scale=1e3))
    out = {"pose_ms": pose_time * 1e3, "redraw_ms": redraw * 1e3}
    print("SceneEditor: one slider change, replanned and redrawn (baseline: cylplan.plan alone on the same scene):")
    for name in ("paper-six-obstacles", "paper-virtual-goal"):
        editor = SceneEditor(cylplan.Scene.example(name))
        moves = iter(range(10**9))

        def change():
            editor.x.value = editor.x.value + (5.0 if next(moves) % 2 else -5.0)

        changed = best_time(change, number=6)
        alone = best_time(lambda: cylplan.plan(editor.scene), number=6)
        print(row(f"{name}: plan alone [baseline]", alone, unit="ms", scale=1e3))
        print(row(f"{name}: slider change", changed, alone, unit="ms", scale=1e3))
        out[f"editor_{name}_ms"] = changed * 1e3
    return out


if __name__ == "__main__":
    main()
