"""Scenes: JSON load and save, shipped examples, validation with named fields, random scenes."""

import copy
import json
import math

import numpy as np
import pytest

import cylplan
from cylplan.scene import EXAMPLES, SCHEMA, body_touches, straight_motion_collides

GOOD = json.loads((EXAMPLES / "paper-six-obstacles.json").read_text())


def test_examples_listed_and_loadable():
    names = cylplan.Scene.examples()
    assert names == ["paper-six-obstacles", "paper-virtual-goal", "trap-near-core"]
    for name in names:
        scene = cylplan.Scene.example(name)
        assert scene.name == name and len(scene.obstacles) >= 5


def test_unknown_example_names_the_choices():
    with pytest.raises(cylplan.SceneError, match="paper-six-obstacles"):
        cylplan.Scene.example("nope")


def test_examples_match_the_shared_schema_keys():
    schema = json.loads(SCHEMA.read_text())
    for name in cylplan.Scene.examples():
        data = json.loads((EXAMPLES / f"{name}.json").read_text())
        assert set(data) <= set(schema["properties"])
        for o in data["obstacles"]:
            assert set(o) <= set(schema["properties"]["obstacles"]["items"]["properties"])


def test_save_load_round_trip(tmp_path):
    scene = cylplan.Scene.example("paper-virtual-goal")
    path = scene.save(tmp_path / "s.json")
    again = cylplan.Scene.load(path)
    assert again.to_dict() == scene.to_dict()
    assert not list(tmp_path.glob("*.partial"))


def test_constructed_scene_validates():
    with pytest.raises(cylplan.SceneError) as info:
        cylplan.Scene(obstacles=[cylplan.Cylinder(0, 300, -5, 100)], start=(0, 300, 300), goal=(0, 400, 300))
    assert info.value.field == "obstacles[0].radius"
    assert str(info.value) == "obstacles[0].radius must be > 0 (got -5)"


def mutate(data, path, value):
    data = copy.deepcopy(data)
    target = data
    for key in path[:-1]:
        target = target[key]
    if value is DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


DELETE = object()


@pytest.mark.parametrize("path, value, field, words", [
    (("obstacles", 2, "radius"), -5, "obstacles[2].radius", "must be > 0"),
    (("obstacles", 0, "height"), 0, "obstacles[0].height", "must be > 0"),
    (("obstacles", 1, "x"), "12", "obstacles[1].x", "must be a number"),
    (("obstacles", 1, "x"), True, "obstacles[1].x", "must be a number"),
    (("obstacles", 1, "colour"), "red", "obstacles[1].colour", "not a known key"),
    (("obstacles", 3, "y"), DELETE, "obstacles[3].y", "is required"),
    (("start",), [1, 2], "start", "three numbers"),
    (("start", 1), float("nan"), "start[1]", "finite"),
    (("goal", 0), float("inf"), "goal[0]", "finite"),
    (("goal",), DELETE, "goal", "is required"),
    (("units",), "inch", "units", "millimetres"),
    (("arm", "d4"), None, "arm.d4", "must be a number"),
    (("arm", "q2_limits"), [5, 1], "arm.q2_limits", "low < high"),
    (("extra",), 1, "extra", "not a known key"),
    (("start",), [10, 10, 300], "start", "inner radius"),
    (("goal",), [-380, -330, 700], "goal", "height"),
    (("obstacles", 0), {"x": 10, "y": 0, "radius": 30, "height": 100}, "obstacles[0]", "base axis"),
    (("start",), [-360, 100, 380], "start", "obstacles[0]"),
])
def test_bad_values_name_field_value_and_rule(path, value, field, words):
    with pytest.raises(cylplan.SceneError) as info:
        cylplan.Scene.from_dict(mutate(GOOD, path, value))
    assert info.value.field == field
    assert words in str(info.value)
    assert str(info.value).startswith(field)


def test_arm_body_collision_at_start_is_rejected():
    # End effector clear, but the horizontal arm passes over a tall obstacle nearer the column.
    data = mutate(GOOD, ("obstacles",), [{"x": -200, "y": 200, "radius": 30, "height": 600}])
    data["start"] = [-350, 350, 380]
    with pytest.raises(cylplan.SceneError, match="arm body"):
        cylplan.Scene.from_dict(data)


def test_invalid_json_text_and_nan_literals(tmp_path):
    with pytest.raises(cylplan.SceneError, match="valid JSON"):
        cylplan.Scene.loads("{not json")
    text = json.dumps(GOOD).replace("-350.0", "NaN", 1)
    with pytest.raises(cylplan.SceneError, match=r"start\[0\]"):
        cylplan.Scene.loads(text)
    with pytest.raises(cylplan.SceneError, match="readable"):
        cylplan.Scene.load(tmp_path / "missing.json")


def test_loads_is_not_eval():
    with pytest.raises(cylplan.SceneError):
        cylplan.Scene.loads("__import__('os').system('false')")


# ---------------------------------------------------------------- fuzzing
def _all_paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _all_paths(v, prefix + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _all_paths(v, prefix + (i,))


NASTY = [None, True, "x", "", -1, 0, 1e308, -1e308, float("nan"), float("inf"), [], {}, [1, 2, 3], [[1]],
         {"x": 1}, 1e-12, -0.0, 10**30, "NaN", [None, None, None], DELETE]


def test_fuzz_2000_mutated_files_only_raise_scene_error():
    rng = np.random.default_rng(7)
    bases = [json.loads((EXAMPLES / f"{n}.json").read_text()) for n in cylplan.Scene.examples()]
    outcomes = {"ok": 0, "error": 0}
    for trial in range(2000):
        data = copy.deepcopy(bases[trial % len(bases)])
        for _ in range(int(rng.integers(1, 4))):
            paths = [p for p in _all_paths(data) if p]
            path = paths[int(rng.integers(len(paths)))]
            choice = rng.random()
            if choice < 0.5:
                value = NASTY[int(rng.integers(len(NASTY)))]
            elif choice < 0.8:
                value = float(rng.normal(0, 400))
            else:
                value = str(rng.integers(1000))
            try:
                data = mutate(data, path, value)
            except (TypeError, KeyError, IndexError):
                pass
        text = json.dumps(data, allow_nan=True)
        if rng.random() < 0.05:
            cut = int(rng.integers(len(text)))
            text = text[:cut]
        try:
            cylplan.Scene.loads(text)
            outcomes["ok"] += 1
        except cylplan.SceneError as error:
            outcomes["error"] += 1
            assert error.field and str(error).startswith(error.field), str(error)
    assert outcomes["error"] > 1000 and outcomes["ok"] > 20, outcomes


# ----------------------------------------------------------- random scenes
@pytest.mark.parametrize("hard", [False, True])
def test_random_scene_contract(hard, arm):
    for seed in range(40):
        scene = cylplan.random_scene(seed, hard=hard)
        assert 3 <= len(scene.obstacles) <= 8
        rows = scene.obstacle_array
        assert np.all((rows[:, 2] >= 20) & (rows[:, 2] <= 80)) and np.all((rows[:, 3] >= 100) & (rows[:, 3] <= 600))
        for i in range(len(rows)):
            for j in range(i):
                assert math.dist(rows[i, :2], rows[j, :2]) >= rows[i, 2] + rows[j, 2]
            angles = np.linspace(0, 2 * np.pi, 90)
            rim = np.column_stack([rows[i, 0] + rows[i, 2] * np.cos(angles), rows[i, 1] + rows[i, 2] * np.sin(angles),
                                   np.full(90, 300.0)])
            assert arm.in_workspace(rim).all()
        assert np.linalg.norm(scene.goal - scene.start) >= 200
        assert not body_touches(arm, rows, np.stack([scene.start, scene.goal]), 25.0).any()
        assert straight_motion_collides(arm, rows, scene.start, scene.goal) == hard or not hard


def test_random_scene_is_deterministic():
    assert cylplan.random_scene(3, hard=True).to_dict() == cylplan.random_scene(3, hard=True).to_dict()
    assert cylplan.random_scene(3).to_dict() != cylplan.random_scene(4).to_dict()
