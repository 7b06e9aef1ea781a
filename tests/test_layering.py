"""Dependencies point one way (DESIGN.md): the maths never imports what sits on top of it."""

import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "cylplan"
ORDER = ["symbolic", "arm", "obstacles", "scene", "vectors", "collision", "virtual_goal", "joints", "bridge", "reachability",
         "planner_params", "plans", "run_state", "corrected_step", "paper_step", "escapes", "postpass", "planner"]
ON_TOP = {"viz", "widgets", "hardware", "lessons", "bench", "__main__"}


def imports_of(path: pathlib.Path) -> set[tuple[str, str]]:
    """(module, name) for every relative import in a file, resolved to cylplan's top-level modules."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            depth = len(path.relative_to(PACKAGE).parts) - 1
            base = node.module.split(".")[0] if node.module and node.level - 1 == depth else None
            if node.module is None:
                for alias in node.names:
                    found.add((alias.name, ""))
            elif node.level - 1 == depth:
                for alias in node.names:
                    found.add((base, alias.name))
            else:
                found.add((path.relative_to(PACKAGE).parts[0], ""))
    return found


@pytest.mark.parametrize("module", ORDER + ["verify"])
def test_the_maths_never_imports_the_layers_on_top(module):
    used = {m for m, _ in imports_of(PACKAGE / f"{module}.py")}
    assert not used & ON_TOP, f"{module} imports {used & ON_TOP}"


@pytest.mark.parametrize("module", ORDER)
def test_each_step_of_the_chain_imports_only_what_comes_before(module):
    allowed = set(ORDER[: ORDER.index(module)]) | {"errors", "units", "_kinematics", "obstacles", "scene", "budget", "files"}
    used = {m for m, _ in imports_of(PACKAGE / f"{module}.py")}
    assert used <= allowed | {module}, f"{module} imports {used - allowed}"


def test_verify_shares_no_code_with_collision():
    used = {m for m, _ in imports_of(PACKAGE / "verify.py")}
    assert used <= {"arm", "units", "errors"}, used  # errors: its typed refusals, no checking code


def test_no_module_imports_another_modules_private_names():
    for path in PACKAGE.rglob("*.py"):
        for module, name in imports_of(path):
            assert not (name.startswith("_") and name != "_kinematics"), f"{path.name} imports {module}.{name}"


#: Modules and classes still above the sizes below, each with its issue; the list may only shrink.
STILL_TOO_LONG: dict[str, str] = {}  # #24 took the last ones off: Link (wire, streaming) and HardwareCell (its view, its states)
MAX_MODULE_LINES = 600  # "about 500": a reader's sitting
MAX_CLASS_LINES = 300


def test_every_module_and_class_is_short_enough_to_read():
    too_long = set()
    for path in PACKAGE.rglob("*.py"):
        name = str(path.relative_to(PACKAGE))
        text = path.read_text()
        if len(text.splitlines()) > MAX_MODULE_LINES:
            too_long.add(name)
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ClassDef) and node.end_lineno - node.lineno + 1 > MAX_CLASS_LINES:
                too_long.add(f"{name}:{node.name}")
    assert too_long <= set(STILL_TOO_LONG), f"too long to read: {sorted(too_long - set(STILL_TOO_LONG))}"
    assert set(STILL_TOO_LONG) <= too_long, f"now short enough, take off the list: {sorted(set(STILL_TOO_LONG) - too_long)}"


def test_the_planner_loop_reads_top_to_bottom_in_one_module():
    """§6's loop (Fig. 8) is planner.field_loop; the step, the escapes and the post-passes are modules of their own."""
    tree = ast.parse((PACKAGE / "planner.py").read_text())
    names = [node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))]
    assert "field_loop" in names and not any(isinstance(node, ast.ClassDef) for node in tree.body)
    used = {m for m, _ in imports_of(PACKAGE / "planner.py")}
    assert {"corrected_step", "paper_step", "escapes", "postpass", "run_state", "plans", "planner_params"} <= used


def test_the_architecture_page_names_every_module():
    """docs/architecture.md is where a newcomer finds what each module owns: every module is on it."""
    page = (PACKAGE.parent / "docs" / "architecture.md").read_text()
    missing = [str(path.relative_to(PACKAGE)) for path in PACKAGE.rglob("*.py")
               if path.name != "__init__.py" and f"`{path.name}`" not in page]
    assert not missing, f"not on docs/architecture.md: {missing}"
    assert " → ".join(ORDER) in " ".join(page.split())  # the chain as the layering test holds it


def test_each_lesson_module_holds_only_its_lessons_exercises():
    """One module per lesson: lesson04_collisions.py defines the exercises of lesson-04-collisions, and the
    registry holds every one of them in the course's order."""
    import importlib

    from cylplan.lessons.exercises import ALL
    from cylplan.lessons.harness import Exercise

    found = []
    for path in sorted((PACKAGE / "lessons").glob("lesson0*.py")):
        module = importlib.import_module(f"cylplan.lessons.{path.stem}")
        lesson = "lesson-" + path.stem[len("lesson"):].replace("_", "-", 1).replace("_", "-")
        mine = [v for v in vars(module).values() if isinstance(v, Exercise)]
        assert mine and all(e.lesson == lesson for e in mine), (path.name, lesson, [e.lesson for e in mine])
        found += mine
    assert sorted(e.name for e in found) == sorted(e.name for e in ALL)
    assert [e.lesson for e in ALL] == sorted(e.lesson for e in ALL)  # the registry in the course's order
