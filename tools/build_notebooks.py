"""Build the notebooks from their cell lists, run them, keep only the outputs nbval compares.

Usage: python tools/build_notebooks.py [NAME ...]

Each notebook is written from ``tools/notebook_sources/NAME.py`` (cells
separated by ``# %%`` for code and ``# %% [markdown]`` for prose), executed
top to bottom in a fresh kernel, and saved with the outputs of the cells that
start with ``# NBVAL_CHECK_OUTPUT`` only; every other output is stripped.
"""

from __future__ import annotations

import os
import pathlib
import sys

import nbformat
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parent.parent
SOURCES = ROOT / "tools" / "notebook_sources"
CHECK = "# NBVAL_CHECK_OUTPUT"


def cells_from(source: str):
    cells, kind, lines = [], None, []
    for line in source.splitlines():
        if line.startswith("# %%"):
            if kind is not None:
                cells.append((kind, "\n".join(lines).strip("\n")))
            kind = "markdown" if "[markdown]" in line else "code"
            lines = []
        else:
            lines.append(line[2:] if kind == "markdown" and line.startswith("# ") else
                         ("" if kind == "markdown" and line == "#" else line))
    if kind is not None:
        cells.append((kind, "\n".join(lines).strip("\n")))
    return cells


def build(name: str, out_dir: pathlib.Path) -> pathlib.Path:
    source = (SOURCES / f"{name}.py").read_text()
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    for kind, text in cells_from(source):
        nb.cells.append(nbformat.v4.new_markdown_cell(text) if kind == "markdown" else nbformat.v4.new_code_cell(text))
    os.environ["CYLPLAN_RUNNING_AS_TEST"] = "1"
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(out_dir)}}).execute()
    for index, cell in enumerate(nb.cells):
        cell["id"] = f"{name}-{index:02d}"  # stable ids: rebuilding changes nothing that did not change
        if cell.cell_type != "code":
            continue
        if not cell.source.startswith(CHECK):
            cell.outputs = []
            cell.execution_count = None  # nbval treats a cell with outputs and no count as unrun
        cell.metadata = {}
    nb.metadata.pop("widgets", None)
    path = out_dir / f"{name}.ipynb"
    nbformat.write(nb, path)
    return path


def main(argv) -> None:
    names = argv or sorted(p.stem for p in SOURCES.glob("*.py"))
    for name in names:
        out_dir = ROOT / ("lessons" if name.startswith("lesson-") else "notebooks")
        print("built", build(name, out_dir).relative_to(ROOT))


if __name__ == "__main__":
    main(sys.argv[1:])
