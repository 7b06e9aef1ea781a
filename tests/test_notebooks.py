"""Stored notebooks: built from their sources, outputs stripped except compared ones, nothing machine-specific."""

import json
import pathlib
import re
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import build_notebooks  # noqa: E402

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb")) + sorted((ROOT / "lessons").glob("*.ipynb"))
MACHINE_SPECIFIC = re.compile(r"(0x[0-9a-f]{6,}|127\.0\.0\.1:\d+|localhost:\d+|\d{4}-\d\d-\d\dT\d\d:\d\d)")


def test_there_is_a_welcome_notebook():
    assert (ROOT / "notebooks" / "00-welcome.ipynb") in NOTEBOOKS


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_only_compared_outputs_are_stored(path):
    nb = json.loads(path.read_text())
    for cell in nb["cells"]:
        if cell["cell_type"] == "code" and cell["outputs"]:
            assert cell["source"].startswith("# NBVAL_CHECK_OUTPUT") if isinstance(cell["source"], str) else \
                cell["source"][0].startswith("# NBVAL_CHECK_OUTPUT"), cell["source"]
            for output in cell["outputs"]:
                assert set(output.get("data", {"text/plain": 1})) <= {"text/plain"}, "rich outputs must not be stored"
                assert not MACHINE_SPECIFIC.search(json.dumps(output)), output
    assert "widgets" not in nb["metadata"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_matches_its_source(path):
    source = (ROOT / "tools" / "notebook_sources" / f"{path.stem}.py").read_text()
    expected = [text for _, text in build_notebooks.cells_from(source)]
    nb = json.loads(path.read_text())
    stored = [c["source"] if isinstance(c["source"], str) else "".join(c["source"]) for c in nb["cells"]]
    assert stored == expected, f"rebuild with: python tools/build_notebooks.py {path.stem}"
