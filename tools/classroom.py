"""Lay out what students are served: copies of the notebooks and the released lessons, never links.

Usage: python tools/classroom.py NOTEBOOKS RELEASE CLASSROOM   (what `make classroom` runs)

CLASSROOM/notebooks gets the *.ipynb of NOTEBOOKS and CLASSROOM/lessons the
tree of RELEASE, as plain files, so a kernel started in the classroom has no
path up into the repository's sources and solutions. A copy the student has
changed (saved with their work) is never overwritten; a copy still as it was
copied is refreshed when the repository's version changes. What was copied is
recorded in CLASSROOM/.copied.json.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
from pathlib import Path


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def lay_out(notebooks: Path, release: Path, classroom: Path) -> list[str]:
    """Copy what is new or untouched; return what was kept because the student changed it."""
    record_path = classroom / ".copied.json"
    record = json.loads(record_path.read_text()) if record_path.exists() else {}
    sources = {f"notebooks/{p.name}": p for p in sorted(notebooks.glob("*.ipynb"))}
    sources.update({f"lessons/{p.relative_to(release)}": p for p in sorted(release.rglob("*"))
                    if p.is_file() and ".ipynb_checkpoints" not in p.parts})
    kept = []
    for relative, source in sources.items():
        target = classroom / relative
        if target.is_symlink():
            target.unlink()
        fresh = digest(source)
        if target.exists():
            now = digest(target)
            if now == fresh:
                record[relative] = fresh
                continue
            if now != record.get(relative):  # the student's own work: theirs to keep
                kept.append(relative)
                continue
        target.parent.mkdir(parents=True, exist_ok=True)
        temporary = target.with_name(target.name + ".partial")
        shutil.copyfile(source, temporary)
        os.replace(temporary, target)
        record[relative] = fresh
    record_path.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    return kept


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    kept = lay_out(Path(argv[0]), Path(argv[1]), Path(argv[2]))
    for relative in kept:
        print(f"classroom/{relative}: kept as you saved it (the repository's newer copy is in "
              f"{'notebooks/' if relative.startswith('notebooks/') else 'lessons/release/'}; "
              f"`make classroom-reset` replaces all your copies)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
