"""Standalone HTML: meshcat's viewer bundle plus the scene's commands, opening from file:// with no server."""

from __future__ import annotations

import base64
import html as html_escape
import json
import pathlib

import numpy as np

from .state import SceneState

BUNDLE = pathlib.Path(__import__("meshcat").__file__).parent / "viewer" / "dist" / "main.min.js"

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
main > .dg {{ display: none !important; }}
#meshcat-pane:focus-visible {{ outline: 3px solid #0072b2; outline-offset: -3px; }}
#cylplan-caption {{ position: absolute; left: 8px; bottom: 8px; font: 13px sans-serif; color: #fff;
  background: rgba(0,0,0,0.75); padding: 4px 8px; border-radius: 4px; }}
#cylplan-described {{ position: absolute; width: 1px; height: 1px; overflow: hidden; clip: rect(0 0 0 0); }}</style>
</head>
<body>
<main>
<div id="meshcat-pane" role="group" aria-roledescription="3-D view" tabindex="0" aria-label="{title}"
  aria-describedby="cylplan-described"></div>
<div id="cylplan-caption">{caption} · Tab to the view: arrows turn, + and − zoom</div>
<div id="cylplan-described">{description}</div>
</main>
<script>{bundle}</script>
<script>{keys}</script>
<script>
(function () {{
  var pane = document.getElementById("meshcat-pane");
  var viewer = new MeshCat.Viewer(pane);
  cylplanKeyCamera(viewer, pane, MeshCat.THREE);
  var target = {target};
  viewer.controls.target.set(target[0], target[1], target[2]);
  viewer.controls.update();
  var commands = {commands};
  commands.forEach(function (text) {{
    var bytes = Uint8Array.from(atob(text), function (c) {{ return c.charCodeAt(0); }});
    viewer.handle_command_bytearray(bytes);
  }});
  window.cylplanViewer = viewer;
  window.cylplanCommandsApplied = commands.length;
}})();
</script>
</body>
</html>
"""


def bundle_source() -> str:
    """meshcat's viewer bundle, as shipped inside the meshcat package."""
    return BUNDLE.read_text(encoding="utf-8")


KEYS = pathlib.Path(__file__).with_name("keys.js")


def static_html(state: SceneState, title: str = "cylplan", caption: str = "", target=(0.0, 0.0, 0.3),
                description: str = "") -> str:
    """A self-contained page showing ``state`` (animation included); the camera orbits ``target`` (world m).

    ``description`` says what the view shows in words (``cylplan.viz.words``): the
    page's text alternative, read as the view's description.
    """
    encoded = [base64.b64encode(b).decode("ascii") for b in state.replay()]
    from .camera import camera_target_local

    return _PAGE.format(title=html_escape.escape(title), caption=html_escape.escape(caption),
                        description=html_escape.escape(description or caption),
                        target=json.dumps(camera_target_local(target)),
                        bundle=bundle_source().replace("</script", "<\\/script"),
                        keys=KEYS.read_text(encoding="utf-8").replace("</script", "<\\/script"),
                        commands=json.dumps(encoded))


def save_html(path, state: SceneState, title: str = "cylplan", caption: str = "", target=(0.0, 0.0, 0.3),
              description: str = "") -> pathlib.Path:
    path = pathlib.Path(path)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(static_html(state, title, caption, target, description), encoding="utf-8")
    partial.replace(path)
    return path


def plan_html(scene, plan=None, path=None, fps: int = 30, max_frames: int = 500) -> str:
    """The scene, its path and an animation of the plan as one page; written to ``path`` when given."""
    from .camera import camera_for
    from .meshcat_scene import animation_command, scene_commands

    state = SceneState()
    state.apply_all(scene_commands(scene, plan))
    q = plan.joints[0] if plan is not None and len(plan.joints) else np.append(scene.arm.ik(scene.start), 0.0)
    target = camera_for(scene, q)[1]
    caption = scene.name
    if plan is not None and len(plan.joints) > 1:
        state.apply(animation_command(scene.arm, plan.joints, fps=fps, max_frames=max_frames, repetitions=1000))
        caption = f"{scene.name}: {plan.status.value}, {len(plan.points)} points"
    from . import words

    description = " ".join(part for part in (
        words.scene_words(scene), words.pose_words(scene.arm, q),
        words.path_words(plan.points, f"The planned path ({plan.status.value}), which the arm plays in a loop")
        if plan is not None else "") if part)
    text = static_html(state, title=f"cylplan: {scene.name}", caption=caption, target=target, description=description)
    if path is not None:
        save_html(path, state, title=f"cylplan: {scene.name}", caption=caption, target=target, description=description)
    return text
