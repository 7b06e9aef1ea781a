"""Every figure appears: run each notebook and lesson as a student would, and look at what it shows.

An output whose only form is the text ``<Figure size … with N Axes>`` is a
figure that no front end can draw; each of 01–10 must show at least one
picture, an image or a 3-D viewer (a widget tree holding a ``Viewer``).
"""

import os
import pathlib
import re

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb")) + sorted((ROOT / "lessons" / "release").glob("*/*.ipynb"))
TEXT_ONLY_FIGURE = re.compile(r"^<(Figure|Axes)[ :].*>$")


def viewer_models(state: dict) -> set[str]:
    """Model ids of widgets that are, or contain, a cylplan Viewer (its state has a camera_target)."""
    children = {mid: re.findall(r"IPY_MODEL_([0-9a-f]+)", str(m["state"].get("children", ""))) for mid, m in state.items()}
    found = {mid for mid, m in state.items() if "camera_target" in m["state"]}
    grew = True
    while grew:
        grew = False
        for mid, kids in children.items():
            if mid not in found and any(k in found for k in kids):
                found.add(mid)
                grew = True
    return found


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    os.environ["CYLPLAN_RUNNING_AS_TEST"] = "1"
    runs = {}
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        client = NotebookClient(nb, timeout=300, kernel_name="python3", store_widget_state=True,
                                resources={"metadata": {"path": str(path.parent)}})
        client.execute()
        runs[path.stem] = nb
    return runs


@pytest.mark.parametrize("name", [p.stem for p in NOTEBOOKS])
def test_no_figure_is_only_text(executed, name):
    for cell in executed[name].cells:
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            if set(data) == {"text/plain"}:
                assert not TEXT_ONLY_FIGURE.match(data["text/plain"].strip()), (name, cell.source)


@pytest.mark.parametrize("name", [p.stem for p in NOTEBOOKS if p.stem[:2] in {f"{k:02d}" for k in range(1, 11)}])
def test_each_notebook_shows_a_picture(executed, name):
    nb = executed[name]
    state = nb.metadata.get("widgets", {}).get("application/vnd.jupyter.widget-state+json", {}).get("state", {})
    viewers = viewer_models(state)
    images = views = 0
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            images += "image/png" in data or "image/svg+xml" in data
            view = data.get("application/vnd.jupyter.widget-view+json")
            views += bool(view) and view["model_id"] in viewers
    assert images + views >= 1, f"{name} shows no picture"
    # The walk through the method shows it in 3-D; 06 (joint solve) and 08 (real mode) plot joint values,
    # 10 (benchmarks) plots the results and the atlas.
    assert views >= 1 or name.startswith(("06", "08", "10")), f"{name} shows no 3-D view"
