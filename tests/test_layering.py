"""Dependencies point one way (DESIGN.md): the maths never imports what sits on top of it."""

import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "cylplan"
ORDER = ["symbolic", "arm", "obstacles", "scene", "vectors", "collision", "virtual_goal", "joints", "bridge", "planner"]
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
    allowed = set(ORDER[: ORDER.index(module)]) | {"errors", "units", "_kinematics", "obstacles", "scene"}
    used = {m for m, _ in imports_of(PACKAGE / f"{module}.py")}
    assert used <= allowed | {module}, f"{module} imports {used - allowed}"


def test_verify_shares_no_code_with_collision():
    used = {m for m, _ in imports_of(PACKAGE / "verify.py")}
    assert used <= {"arm", "units", "errors"}, used  # errors: its typed refusals, no checking code


def test_no_module_imports_another_modules_private_names():
    for path in PACKAGE.rglob("*.py"):
        for module, name in imports_of(path):
            assert not (name.startswith("_") and name != "_kinematics"), f"{path.name} imports {module}.{name}"
