import numpy as np
import pytest
from hypothesis import settings

import cylplan

settings.register_profile("cylplan", deadline=None, derandomize=True, max_examples=200)
settings.load_profile("cylplan")


def _show_compiled_methods_in_failed_asserts() -> None:
    """pytest shows a bound method in a failed assert by its ``__name__``, which a method compiled by mypyc
    (``Arm.fk``) lacks: the AttributeError then replaced the assertion's own message, and hid why a CI run
    failed. Such a method is shown by its repr instead."""
    from _pytest.assertion import rewrite

    shown = rewrite._saferepr

    def saferepr(obj: object) -> str:
        try:
            return shown(obj)
        except AttributeError:
            return repr(obj).replace("\n", "\\n")

    rewrite._saferepr = saferepr


_show_compiled_methods_in_failed_asserts()


@pytest.fixture(scope="session")
def arm():
    return cylplan.Arm()


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def random_joints(arm, rng, n):
    limits = arm.limits
    return rng.uniform(limits[:, 0], limits[:, 1], size=(n, 4))


# Test files that start a browser, a Hub, a simulator, an emulator process, a server or a command: `make test`
# runs them, `make test-fast` (the library's unit tests) leaves them out. Marked here, by file, so a new test
# in one of them is marked too.
INTEGRATION = frozenset({
    "test_make_lab.py", "test_documents.py", "test_course.py",
    "test_pages_browser.py", "test_viz_browser.py",
    "test_hub_browser.py", "test_hub_cleanup.py", "test_hub_emulator.py",
    "test_firmware.py", "test_conformance.py",
    "test_hardware.py", "test_hardware_faults.py", "test_hardware_gaps.py", "test_hardware_cell.py",
    "test_cli.py", "test_cli_hostile.py", "test_compiled.py", "test_planner_hostile.py", "test_bench_runner.py",
    "test_benchmarks.py",
    "test_bench_rrt_connect.py",
    "test_deploy.py", "test_lab_server.py",
    "test_lessons.py", "test_classroom.py",  # every check runs the answer in a process of its own
})


# The longest files first: `make test` hands files out whole to its workers in this order, so the longest
# ones start at once and the short ones fill in around them (the longest-first rule of list scheduling).
# test_conformance.py comes second although it needs little CPU: simavr keeps to the wall clock, so it is
# long however idle the machine, and overlaps the browser files best when it starts with them.
LONGEST_FIRST = ("test_hub_browser.py", "test_conformance.py", "test_pages_browser.py", "test_course.py",
                 "test_make_lab.py", "test_lessons.py", "test_documents.py", "test_viz_browser.py", "test_deploy.py",
                 "test_firmware.py", "test_benchmarks.py", "test_hub_cleanup.py", "test_planner_hostile.py")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name in INTEGRATION or item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.integration)
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: each file keeps its order


# No test writes into the checkout: files that appear in it during the run (not ignored by git) fail the run.
# (A bench run once wrote its report into the repository root through an --out of "" read as ".".)
_ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent


def _untracked() -> set[str]:
    import subprocess

    done = subprocess.run(["git", "ls-files", "--others", "--exclude-standard"], cwd=_ROOT, capture_output=True,
                          text=True, timeout=60)
    return set(done.stdout.split("\n")) - {""} if done.returncode == 0 else set()


def pytest_sessionstart(session):
    if not hasattr(session.config, "workerinput"):  # the controller, not each xdist worker
        session.config._cylplan_untracked = _untracked()


def pytest_sessionfinish(session, exitstatus):
    before = getattr(session.config, "_cylplan_untracked", None)
    if before is None:
        return
    new = sorted(_untracked() - before)
    if new:
        session.config.get_terminal_writer().line(f"\ntests wrote into the checkout: {new}", red=True)
        session.exitstatus = 1
