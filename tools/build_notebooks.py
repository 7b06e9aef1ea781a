"""Build the notebooks from their cell lists, run them, keep only the outputs nbval compares.

Usage: python tools/build_notebooks.py [NAME ...]

Each notebook is written from ``tools/notebook_sources/NAME.py``, in jupytext's
"percent" format, read by jupytext itself (so an instructor with jupytext in
the Lab can also open a source as a notebook): ``# %%`` starts a code cell and
``# %% [markdown]`` a prose cell; cell metadata follows on the same line as
``key=JSON`` pairs, e.g.

    # %% tags=["nbval-check-output"]
    # %% [markdown] tags=["intro"]

The notebook is executed top to bottom in a fresh kernel and saved with the
outputs of the code cells tagged ``nbval-check-output`` only (nbval
``--nbval-lax`` compares exactly those); every other output is stripped. Tags
live in ``cell.metadata.tags``, where nbval (``nbval-check-output``,
``nbval-ignore-output``, ``nbval-skip``, ``raises-exception``) and nbgrader
read them, so students see no test plumbing in the code. Each cell's metadata
is kept as written; only what execution adds afresh on every run (timings) is
dropped, so rebuilding an unchanged source changes nothing.
"""

from __future__ import annotations

import json
import os
import pathlib
import sys
from typing import NamedTuple

import jupytext
import nbformat
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parent.parent
SOURCES = ROOT / "tools" / "notebook_sources"
CHECK_TAG = "nbval-check-output"
RUN_NOISE = ("execution", "ExecuteTime")  # cell metadata that changes on every run
#: What jupytext adds to a cell's metadata to write the file back as it was; not the notebook's.
JUPYTEXT_LAYOUT = ("lines_to_next_cell",)


class Cell(NamedTuple):
    kind: str  # "code" or "markdown"
    source: str
    metadata: dict

    @property
    def tags(self) -> list:
        return self.metadata.get("tags", [])


def cells_from(source: str) -> list[Cell]:
    """The cells of a percent-format source, read by jupytext, with the metadata written on their header lines.

    jupytext's own layout notes (``lines_to_next_cell``, for writing the file
    back) are dropped: the notebook keeps only what the source says. A header
    jupytext cannot read as ``key=JSON`` pairs, or tags that are not a list of
    strings, is an error that names the header.
    """
    try:
        notebook = jupytext.reads(source, fmt="py:percent")
    except Exception as error:  # jupytext raises several kinds on a header it cannot read
        raise ValueError(f"cannot read a cell header: {error}") from None
    cells = []
    for cell in notebook.cells:
        metadata = {k: v for k, v in cell.metadata.items() if k not in JUPYTEXT_LAYOUT}
        if "incorrectly_encoded_metadata" in metadata:
            raise ValueError(f"cannot read cell header {metadata['incorrectly_encoded_metadata']!r}: "
                             "expected key=JSON pairs, e.g. tags=[\"nbval-check-output\"]")
        tags = metadata.get("tags")
        if tags is not None and not (isinstance(tags, list) and all(isinstance(t, str) for t in tags)):
            raise ValueError(f"tags must be a JSON list of strings, not {tags!r}")
        cells.append(Cell(cell.cell_type, cell.source, metadata))
    return cells


def coalesced(outputs: list) -> list:
    """Join consecutive chunks of one stream: how the kernel splits them varies from run to run."""
    joined = []
    for output in outputs:
        previous = joined[-1] if joined else None
        if (output.output_type == "stream" and previous is not None
                and previous.output_type == "stream" and previous.name == output.name):
            previous.text += output.text
        else:
            joined.append(output)
    return joined


def nbgrader_metadata(metadata: dict) -> dict:
    """Expand the lesson sources' shorthand into nbgrader's cell metadata.

    ``solution="fk"`` marks the cell where the student writes ``fk`` (its
    ``### BEGIN SOLUTION`` … ``### END SOLUTION`` region is cleared in the
    student version); ``check="fk" points=2`` marks the locked, autograded cell
    that checks it; ``locked=true`` a cell the student cannot change.
    """
    metadata = dict(metadata)
    base = {"schema_version": 3, "task": False}
    if "solution" in metadata:
        grade_id = metadata.pop("solution")
        metadata["nbgrader"] = {**base, "grade": False, "solution": True, "locked": False, "grade_id": grade_id}
    elif "check" in metadata:
        grade_id = metadata.pop("check") + "-check"
        points = metadata.pop("points", 1)
        metadata["nbgrader"] = {**base, "grade": True, "solution": False, "locked": True, "grade_id": grade_id,
                                "points": points}
    elif metadata.pop("locked", False):
        metadata["nbgrader"] = {**base, "grade": False, "solution": False, "locked": True,
                                "grade_id": metadata.pop("grade_id")}
    return metadata


def output_dir(name: str) -> pathlib.Path:
    """notebooks/NAME.ipynb, or, for a lesson, the nbgrader source lessons/source/NAME/NAME.ipynb."""
    if name.startswith("lesson-"):
        folder = ROOT / "lessons" / "source" / name
        folder.mkdir(parents=True, exist_ok=True)
        return folder
    return ROOT / "notebooks"


def build(name: str, out_dir: pathlib.Path) -> pathlib.Path:
    source = (SOURCES / f"{name}.py").read_text()
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    for cell in cells_from(source):
        new = nbformat.v4.new_markdown_cell if cell.kind == "markdown" else nbformat.v4.new_code_cell
        nb.cells.append(new(cell.source, metadata=nbgrader_metadata(json.loads(json.dumps(cell.metadata)))))
    os.environ["CYLPLAN_RUNNING_AS_TEST"] = "1"
    NotebookClient(nb, timeout=300, kernel_name="python3", record_timing=False,
                   resources={"metadata": {"path": str(out_dir)}}).execute()
    for index, cell in enumerate(nb.cells):
        cell["id"] = f"{name}-{index:02d}"  # stable ids: rebuilding changes nothing that did not change
        for key in RUN_NOISE:
            cell.metadata.pop(key, None)
        if cell.cell_type != "code":
            continue
        if CHECK_TAG not in cell.metadata.get("tags", []):
            cell.outputs = []
            cell.execution_count = None  # nbval treats a cell with outputs and no count as unrun
        else:
            cell.outputs = coalesced(cell.outputs)
    nb.metadata.pop("widgets", None)
    path = out_dir / f"{name}.ipynb"
    nbformat.write(nb, path)
    return path


def main(argv) -> None:
    names = argv or sorted(p.stem for p in SOURCES.glob("*.py"))
    for name in names:
        print("built", build(name, output_dir(name)).relative_to(ROOT))


if __name__ == "__main__":
    main(sys.argv[1:])
