"""verify against tampered plans, from our own seeded generators: it never calls a broken plan clean.

Two generators: one tampers with a good plan's arrays (truncations, other
scenes' plans, wrong statuses, moved points, absurd and non-finite joints),
the other with PLAN.json's text (wrong types in every field, huge integers,
deep nesting). verify must judge the first and Plan.load must refuse the
second with a FieldError naming the field.
"""

import json
import tracemalloc

import numpy as np
import pytest

import cylplan
from cylplan import FieldError, Plan, Status
from cylplan.verify import body_clearance, verify


@pytest.fixture(scope="module")
def good():
    scene = cylplan.Scene.example("paper-six-obstacles")
    result = cylplan.plan(scene, seed=0)
    assert result.reached and verify(result, scene).ok
    return scene, result


@pytest.fixture(scope="module")
def stalled():
    scene = cylplan.Scene.example("trap-near-core")
    result = cylplan.plan(scene, params=cylplan.PlannerParams(escape=False))
    assert result.status is Status.LOCAL_MINIMUM
    return scene, result


def copy(result, **changes):
    values = dict(status=result.status, points=result.points.copy(), joints=result.joints.copy())
    values.update(changes)
    return Plan(**values)


def tampered(result, scene, other, rng):
    """(name, plan, what must be found): one random tampering of a good plan."""
    n = len(result.points)
    kind = str(rng.choice(["empty", "at_goal", "at_start", "first_half", "second_half", "reversed", "other_scene",
                       "status", "moved_point", "absurd", "non_finite", "dropped_middle", "shifted_joint"]))
    if kind == "empty":
        return kind, copy(result, points=np.zeros((0, 3)), joints=np.zeros((0, 4))), "incomplete"
    if kind == "at_goal":
        return kind, copy(result, points=result.points[-1:], joints=result.joints[-1:]), "incomplete"
    if kind == "at_start":
        return kind, copy(result, points=result.points[:1], joints=result.joints[:1]), "incomplete"
    if kind == "first_half":
        k = int(rng.integers(1, n - 1))
        return kind, copy(result, points=result.points[:k], joints=result.joints[:k]), "incomplete"
    if kind == "second_half":
        k = int(rng.integers(1, n - 1))
        return kind, copy(result, points=result.points[k:], joints=result.joints[k:]), "incomplete"
    if kind == "reversed":
        return kind, copy(result, points=result.points[::-1], joints=result.joints[::-1]), "incomplete"
    if kind == "other_scene":
        return kind, copy(other), "incomplete"
    if kind == "status":
        others = [s for s in Status if s is not Status.REACHED]
        status = others[int(rng.integers(len(others)))]
        return kind, copy(result, status=status), "status"
    if kind == "moved_point":
        points = result.points.copy()
        k = int(rng.integers(n))
        points[k, int(rng.integers(3))] += float(rng.choice([-1, 1]) * rng.uniform(0.01, 50))
        return kind, copy(result, points=points), "unsafe"
    if kind in ("absurd", "non_finite"):
        joints = result.joints.copy()
        k, j = int(rng.integers(n)), int(rng.integers(4))
        if kind == "absurd":
            joints[k, j] = float(rng.choice([-1, 1]) * 10 ** rng.uniform(4, 308))
        else:
            joints[k, j] = rng.choice([np.nan, np.inf, -np.inf])
        return kind, copy(result, joints=joints), "absurd"
    if kind == "dropped_middle":
        # Skipping most of the path: a straight joint-space move through the obstacles, or at least a jump.
        keep = np.r_[0, n - 1]
        return kind, copy(result, points=result.points[keep], joints=result.joints[keep]), "unsafe"
    joints = result.joints.copy()
    k = int(rng.integers(1, n - 1))
    joints[k, 1] = scene.arm.q2_limits[1] + float(rng.uniform(1, 400))  # above q2's limit, within one range
    return kind, copy(result, joints=joints), "unsafe"


def test_no_tampered_plan_is_clean(good):
    scene, result = good
    other_scene = cylplan.Scene.example("paper-virtual-goal")
    other = cylplan.plan(other_scene, seed=0)
    rng = np.random.default_rng(12)
    seen = set()
    for trial in range(120):
        kind, plan, expected = tampered(result, scene, other, rng)
        seen.add(kind)
        report = verify(plan, scene)
        assert not report.ok, (trial, kind, report.verdict)
        assert report.ok == (report.safe and report.complete)
        assert not report.verdict.startswith("clean"), (kind, report.verdict)
        if expected == "incomplete":
            assert not report.complete, kind
        elif expected == "status":
            assert report.status_problem and "status says" in report.verdict, report.verdict
        elif expected == "absurd":
            assert not report.safe and report.limit_violations and report.unsampled, kind
            assert report.verdict.startswith("UNSAFE")
            assert report.samples < 200_000  # nothing sampled toward 1e308
        else:
            assert not report.safe and report.verdict.startswith("UNSAFE"), (kind, report.verdict)
        json.dumps(report.to_dict())  # JSON-ready whatever was found (no inf, no NaN)
        report.summary()
    assert len(seen) == 13


def test_the_good_plan_is_clean_and_says_so(good):
    scene, result = good
    report = verify(result, scene)
    assert report.ok and report.safe and report.complete and report.starts_at_start and report.ends_at_goal
    assert report.verdict.startswith("clean: safe, joins start to goal")
    assert report.summary().splitlines()[0] == report.verdict


def test_a_local_minimum_is_safe_and_says_how_far_short(stalled):
    scene, result = stalled
    report = verify(result, scene)
    assert report.safe and not report.complete and not report.ok and not report.collision
    gap = float(np.linalg.norm(result.points[-1] - scene.goal))
    assert report.verdict == f"safe, ends {gap:.1f} mm short of the goal (status local_minimum)"
    # The same path claiming to be reached disagrees with its status.
    liar = verify(copy(result, status=Status.REACHED), scene)
    assert liar.safe and not liar.complete and "status says reached" in liar.verdict


def test_q1_of_1e9_is_a_limit_violation_and_is_not_sampled(good):
    scene, result = good
    joints = result.joints.copy()
    joints[5, 0] = 1e9
    tracemalloc.start()
    report = verify(copy(result, joints=joints), scene)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert report.limit_violations == (5,) and report.unsampled == (5,) and not report.safe
    assert peak < 100 * 2**20


def test_chunked_sweep_agrees_with_measuring_everything_at_once(good, monkeypatch):
    import importlib

    module = importlib.import_module("cylplan.verify")

    scene, result = good
    rng = np.random.default_rng(3)
    joints = result.joints[::7].copy()
    joints[:, 1] += rng.uniform(-60, 60, len(joints))  # some motions now collide
    joints[:, 1] = np.clip(joints[:, 1], *scene.arm.q2_limits)
    plan = copy(result, points=scene.arm.fk(joints), joints=joints)
    samples, owner = module._interpolate(scene.arm, joints, 0.5)
    clearance = body_clearance(scene.arm, samples, scene.obstacle_array)
    first = int(owner[np.argmax(clearance <= 0)]) if (clearance <= 0).any() else None
    for chunk in (1, 7, 100, 2**18):
        monkeypatch.setattr(module, "CHUNK_ELEMENTS", chunk)
        report = verify(plan, scene)
        assert report.first_collision == first and report.samples == len(samples)
        assert report.min_clearance == pytest.approx(float(clearance.min()), abs=1e-9)
    assert first is not None


def test_memory_stays_bounded_with_a_hundred_thousand_obstacles(good):
    scene, result = good
    rng = np.random.default_rng(4)
    angle = rng.uniform(0, 2 * np.pi, 100_000)
    radius = rng.uniform(2000, 8000, 100_000)  # far beyond the arm's reach: no collision, all measured
    rows = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.full(100_000, 5.0),
                            np.full(100_000, 50.0)])
    crowd = scene.replace(obstacles=tuple(cylplan.Cylinder(*map(float, r)) for r in rows))
    short = copy(result, points=result.points[:4], joints=result.joints[:4])
    tracemalloc.start()
    report = verify(short, crowd)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert report.safe and not report.complete and report.min_clearance > 1000
    assert peak < 200 * 2**20  # unchunked: samples × 100 000 × 8 bytes × some twenty arrays


def test_a_plan_needing_too_many_samples_is_refused_not_checked_for_hours(good):
    scene, result = good
    with pytest.raises(FieldError, match="max_samples") as caught:
        verify(result, scene, max_samples=100)
    assert caught.value.field == "joints"
    for bad in (0, -1, float("nan"), 1e-9, "0.5", True):
        with pytest.raises(FieldError) as caught:
            verify(result, scene, max_motion=bad)
        assert caught.value.field == "max_motion"


HOSTILE_VALUES = [None, True, "many", "", -1, 1.5, float("inf"), float("nan"), 10**400, [], {}, [[]], [["a", 1, 2]],
                  [[1, 2, 3, 4, 5]], {"x": 1}, [[None, 0, 0]], [[True, 0, 0]], "\u202e\x1b[31m", [1, 2, 3]]
FIELDS = ["status", "points", "joints", "virtual_goals", "steps", "seconds", "mode", "message"]


def plan_text(data, rng, field, value):
    """PLAN.json text with ``field`` set to ``value`` (written as JSON text: NaN, Infinity, huge integers)."""
    data = dict(data)
    if field == "joints" and rng is not None and rng.random() < 0.3 and not isinstance(value, list):
        rows = [list(r) for r in data["joints"]]
        rows[int(rng.integers(len(rows)))][int(rng.integers(4))] = value  # one bad number inside a row
        data["joints"] = rows
        return json.dumps(data)
    marker = "@@VALUE@@"
    data[field] = marker
    if isinstance(value, int) and not isinstance(value, bool) and value > 10**300:
        text = str(value)
    else:
        text = json.dumps(value)
    return json.dumps(data).replace(f'"{marker}"', text)


def test_every_plan_json_field_is_checked_with_a_typed_error_naming_it(good, tmp_path):
    scene, result = good
    data = result.to_dict()
    rng = np.random.default_rng(7)
    refused = 0
    for trial in range(150):
        field = FIELDS[int(rng.integers(len(FIELDS)))]
        value = HOSTILE_VALUES[int(rng.integers(len(HOSTILE_VALUES)))]
        path = tmp_path / f"plan{trial}.json"
        path.write_text(plan_text(data, rng, field, value))
        try:
            loaded = Plan.load(path)
        except FieldError as error:
            refused += 1
            named = error.field.split("[")[0]
            assert named == field or (named == "joints" and "one set per point" in str(error)), (field, value, error)
            assert "\n" not in str(error) and len(str(error)) < 400
            continue
        report = verify(loaded, scene)  # whatever loads, verify judges without an exception
        if field in ("status", "points", "joints"):
            assert not report.ok, (field, value)
    assert refused > 100


def test_deep_nesting_huge_integers_and_unknown_keys_are_refused(good, tmp_path):
    scene, result = good
    data = result.to_dict()
    cases = {
        "steps": json.dumps(data)[:-1] + ', "steps": ' + "[" * 100_000 + "]" * 100_000 + "}",
        "(plan file)": "[" * 100_000 + "]" * 100_000,
        "virtual_goals": json.dumps({**data, "virtual_goals": [["1", "2", "3"]]}),
        "seconds": json.dumps({**data, "seconds": "@@"}).replace('"@@"', "9" * 5000),
        "joints": json.dumps(data).replace('"joints": [[', '"joints": [[' + "1" * 400 + ", "),
        "extra": json.dumps({**data, "extra": 1}),
    }
    for field, text in cases.items():
        path = tmp_path / "p.json"
        path.write_text(text)
        with pytest.raises(FieldError) as caught:
            Plan.load(path)
        assert caught.value.field.split("[")[0] in (field, "(plan file)"), (field, caught.value)
