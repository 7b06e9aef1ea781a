"""One palette (cylplan.viz.palette): every legend readable against its background and distinct to colour-blind eyes."""

import itertools

import numpy as np
import pytest
from matplotlib.colors import to_hex
from matplotlib.figure import Figure

import cylplan
from cylplan.viz import palette
from cylplan.viz.widget import Viewer
from cylplan.viz.figures import top_view, vectors_figure
from cylplan.widgets import CollisionExplorer, VirtualGoalExplorer

ROLES_ON_THE_FLOOR = ("start", "goal", "virtual_goal", "path", "field_path", "attract", "repel", "resultant", "step",
                      "printed", "corrected")  # the arrows, paths and markers the 3-D views draw over the floor


def assert_readable_and_distinct(rows, where):
    colours = [colour for _, colour in rows]
    for label, colour in rows:
        assert palette.contrast(colour, palette.BACKGROUNDS["white"]) >= palette.MIN_CONTRAST, (where, label, colour)
    for (a, x), (b, y) in itertools.combinations(rows, 2):
        for vision in palette.VISIONS:
            assert palette.delta_e(x, y, vision) >= palette.MIN_DELTA_E, (where, a, b, vision)
    assert len(set(colours)) == len(colours), where


def test_the_contrast_and_the_simulations_match_known_values():
    assert palette.contrast(0x000000, 0xFFFFFF) == pytest.approx(21.0)
    assert palette.contrast("#777777", "#ffffff") == pytest.approx(4.48, abs=0.01)  # WCAG's classic borderline grey
    assert palette.delta_e(0xFF0000, 0x00FF00) > 80  # red and green: far apart in normal vision,
    assert palette.delta_e(0xFF0000, 0x00FF00, "deuteranopia") < 0.5 * palette.delta_e(0xFF0000, 0x00FF00)  # not so
    assert np.allclose(palette.seen_as(0x808080, "protanopia"), 128, atol=3)  # greys stay grey


def test_every_arrow_path_and_marker_keeps_3_to_1_against_the_floor_and_white():
    for role in ROLES_ON_THE_FLOOR:
        for name, background in palette.BACKGROUNDS.items():
            assert palette.contrast(palette.COLOURS[role], background) >= palette.MIN_CONTRAST, (role, name)


def test_the_light_arm_is_outlined_at_3_to_1_against_every_ground_and_its_own_fill():
    edges = palette.COLOURS["arm_edges"]
    for ground in (*palette.BACKGROUNDS.values(), palette.COLOURS["arm"], palette.COLOURS["drop"]):
        assert palette.contrast(edges, ground) >= palette.MIN_CONTRAST, hex(ground)
    assert palette.contrast(palette.COLOURS["arm"], palette.BACKGROUNDS["white"]) < palette.MIN_CONTRAST  # why


def test_the_fullest_3d_legend_is_readable_and_distinct():
    scene = cylplan.Scene.example("paper-virtual-goal")
    result = cylplan.plan(scene)
    viewer = Viewer(scene, result)
    viewer.add_path(result.points, "field_path")
    viewer.show_step(result.trace[0])
    keys = [label for label, _ in viewer.legend]
    assert {"obstacle", "start", "goal", "path", "virtual goal V_g", "attract P_h→P_g", "repel"} <= set(keys)
    assert_readable_and_distinct(viewer.legend, "scene and step legend")


def test_the_pipelines_legend_is_readable_and_distinct():
    scene = cylplan.Scene.example("paper-six-obstacles")
    paper = cylplan.plan(scene, params=cylplan.PlannerParams(mode="paper"))
    viewer = Viewer()
    viewer.show_pipelines(scene, cylplan.plan(scene), paper, 16)
    assert_readable_and_distinct(viewer.legend, "pipelines")


@pytest.mark.parametrize("make", [lambda: CollisionExplorer(),
                                  lambda: VirtualGoalExplorer(cylplan.Scene.example("paper-virtual-goal"))])
def test_the_explorers_legends_are_readable_and_distinct(make):
    explorer = make()
    assert_readable_and_distinct(explorer.viewer.legend, type(explorer).__name__)


def figure_legend_rows(ax):
    legend = ax.get_legend()
    rows = []
    for handle, text in zip(legend.legend_handles, legend.get_texts()):
        colour = handle.get_color() if hasattr(handle, "get_color") else handle.get_facecolor()
        rows.append((text.get_text(), to_hex(colour)))
    return rows


def test_the_figures_use_the_palette_and_their_legends_are_distinct():
    scene = cylplan.Scene.example("paper-virtual-goal")
    result = cylplan.plan(scene)
    ax = Figure().subplots()
    top_view(scene, result, ax=ax)
    rows = [r for r in figure_legend_rows(ax) if r[0] != "column"]  # the column: a grey square, named in words
    assert dict(rows)["start"] == palette.mpl("start") and dict(rows)["goal"] == palette.mpl("goal")
    assert_readable_and_distinct(rows, "top view")
    ax = Figure().subplots()
    vectors_figure(scene, result.trace[5], ax=ax)
    rows = [r for r in figure_legend_rows(ax) if r[0] in ("attract", "resultant") or r[0].startswith("repel")]
    assert dict(rows)["attract"] == palette.mpl("attract") and dict(rows)["resultant"] == palette.mpl("resultant")


def test_the_palette_figure_shows_every_role_in_every_vision():
    fig = palette.figure()
    ax = fig.axes[0]
    assert len(ax.patches) == len(ax.get_yticks()) * len(palette.VISIONS)
    assert [t.get_text() for t in ax.get_xticklabels()] == list(palette.VISIONS)
