"""cylplan.bench.scenes: each set is what it says, and the same seed gives the same scene."""

import math

import numpy as np
import pytest

import cylplan
from cylplan import ParameterError
from cylplan.bench import scenes


@pytest.mark.parametrize("build", [scenes.dense_scene, scenes.thin_posts_scene, scenes.long_way_scene,
                                   scenes.low_goal_scene])
def test_the_same_seed_gives_the_same_scene(build):
    assert build(4).to_dict() == build(4).to_dict()
    assert build(4).to_dict() != build(5).to_dict()


def test_dense_scenes_have_12_to_25_cylinders():
    assert all(12 <= len(scenes.dense_scene(s).obstacles) <= 25 for s in range(5))


def test_thin_posts_are_thin_tall_and_near_the_inner_radius():
    scene = scenes.thin_posts_scene(0)
    inner = scene.arm.workspace_bounds().r_inner
    for c in scene.obstacles:
        assert c.radius <= 12 and c.height >= 450 and math.hypot(c.x, c.y) - c.radius <= inner + 100


def test_long_way_scenes_must_turn_the_long_way_round():
    scene = scenes.long_way_scene(1)
    arm = scene.arm
    assert arm == scenes.LONG_WAY_ARM
    q_start, q_goal = arm.ik(scene.start)[0], arm.ik(scene.goal)[0]
    assert np.degrees(q_start - q_goal) >= 170  # the short way round (< 190°) crosses q1's gap


def test_low_goals_sit_just_above_a_short_obstacle():
    scene = scenes.low_goal_scene(2)
    x, y, z = scene.goal
    below = [c for c in scene.obstacles if math.hypot(x - c.x, y - c.y) <= c.radius]
    assert below and 8 <= z - below[0].height <= 25 and below[0].height <= 320


def test_named_sizes_and_bad_sizes():
    assert scenes.SetSizes.named("full").hard == 1000
    with pytest.raises(ParameterError, match="size"):
        scenes.SetSizes.named("huge")
    with pytest.raises(ParameterError) as raised:
        scenes.SetSizes(dense=-1)
    assert raised.value.field == "dense"


def test_tuning_seeds_are_disjoint_from_every_benchmark_set():
    assert scenes.SetSizes().hard < scenes.TUNING_SEED_BASE
    names = {s.name for s in scenes.tuning_scenes(4)}
    assert all(str(scenes.TUNING_SEED_BASE) in n or str(scenes.TUNING_SEED_BASE + k) in n
               for k, n in enumerate(sorted(names)))


@pytest.mark.parametrize("seed", range(8))
def test_every_adversarial_scene_ends_with_its_kinds_status_and_a_safe_path(seed):
    scene = scenes.adversarial_scene(seed)
    kind = scene.name[len("adversarial-"):].rsplit("-", 1)[0]
    assert kind == list(scenes.ADVERSARIAL_KINDS)[seed % 4]
    result = cylplan.plan(scene, seed=seed)
    assert result.status.value in scenes.ADVERSARIAL_KINDS[kind], (scene.name, result.message)
    assert cylplan.verify(result, scene).safe
