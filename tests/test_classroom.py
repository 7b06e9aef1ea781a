"""`make classroom` lays out copies, never links, keeps a student's saved work, refreshes what they left alone."""

import importlib.util
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("classroom", ROOT / "tools" / "classroom.py")
classroom = importlib.util.module_from_spec(spec)
spec.loader.exec_module(classroom)


def test_copies_are_kept_when_changed_and_refreshed_when_untouched(tmp_path):
    notebooks, release, served = tmp_path / "notebooks", tmp_path / "release", tmp_path / "classroom"
    (release / "lesson-01").mkdir(parents=True)
    notebooks.mkdir()
    (notebooks / "00.ipynb").write_text("v1")
    (notebooks / "01.ipynb").write_text("v1")
    (release / "lesson-01" / "lesson-01.ipynb").write_text("v1")
    (served / "notebooks").mkdir(parents=True)
    (served / "notebooks" / "00.ipynb").symlink_to(notebooks / "00.ipynb")  # the old layout: a link
    assert classroom.lay_out(notebooks, release, served) == []
    files = sorted(p.relative_to(served).as_posix() for p in served.rglob("*.ipynb"))
    assert files == ["lessons/lesson-01/lesson-01.ipynb", "notebooks/00.ipynb", "notebooks/01.ipynb"]
    assert not [p for p in served.rglob("*") if p.is_symlink()]

    (served / "notebooks" / "00.ipynb").write_text("the student's work")
    for path in (notebooks / "00.ipynb", notebooks / "01.ipynb"):
        path.write_text("v2")
    assert classroom.lay_out(notebooks, release, served) == ["notebooks/00.ipynb"]
    assert (served / "notebooks" / "00.ipynb").read_text() == "the student's work"
    assert (served / "notebooks" / "01.ipynb").read_text() == "v2"


def test_make_classroom_and_classroom_reset_as_a_student_types_them(tmp_path):
    from . import doors

    repo = doors.clone(tmp_path / "clone")
    env = doors.user_env(home=tmp_path / "home")
    assert doors.shell("make classroom", repo, env).returncode == 0
    mine = repo / "classroom" / "notebooks" / "03-vectors.ipynb"
    assert mine.read_bytes() == (repo / "notebooks" / "03-vectors.ipynb").read_bytes() and not mine.is_symlink()
    mine.write_text("my work")
    again = doors.shell("make classroom", repo, env)
    assert again.returncode == 0 and "kept as you saved it" in again.stdout and mine.read_text() == "my work"
    assert doors.shell("make classroom-reset", repo, env).returncode == 0
    assert mine.read_bytes() == (repo / "notebooks" / "03-vectors.ipynb").read_bytes()
