"""Every public constructor and entry point answers bad input with a typed error that names the field.

Hypothesis draws each argument from everything a user might pass by mistake (NaN, infinities, huge and
negative numbers, text, None, booleans, lists of the wrong length, dicts, arrays) while the others keep
their defaults. The call either works or raises a ``cylplan.CylplanError`` whose message names the
argument it rejects and shows the value; never a bare TypeError, ValueError, AttributeError or
IndexError from deep inside.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import cylplan
from cylplan.errors import CylplanError, FieldError

BAD = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-10**12, max_value=10**12),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), max_size=5).map(tuple),
    st.lists(st.integers(-5, 5), max_size=5), st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.just(np.array([np.nan, 1.0])), st.just(float("nan")), st.just(-1.0), st.just(0), st.just(1e308),
    st.just(10**400), st.just((0, 10**400)), st.just((0, "x")), st.just((0, 1, 2)), st.just((-1e308, 1e308)),
)


def accepted_or_typed(call, field: str) -> None:
    try:
        call()
    except CylplanError as error:
        text = str(error)
        assert field.split(".")[-1] in text or (isinstance(error, FieldError) and field.split(".")[-1] in error.field), \
            f"{field}: the error does not name it: {text}"
        assert len(text) < 600
    except (RecursionError, MemoryError):
        raise


def parameters(constructor, skip=()):
    return [name for name in inspect.signature(constructor).parameters if name not in skip]


ARM_FIELDS = parameters(cylplan.Arm)
PARAM_FIELDS = parameters(cylplan.PlannerParams)
CYLINDER_FIELDS = parameters(cylplan.Cylinder)

quick = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@quick
@given(field=st.sampled_from(ARM_FIELDS), value=BAD)
def test_arm(field, value):
    accepted_or_typed(lambda: cylplan.Arm(**{field: value}), field)


@quick
@given(field=st.sampled_from(ARM_FIELDS), value=BAD)
def test_an_arm_that_is_accepted_has_a_finite_workspace(field, value):
    try:
        arm = cylplan.Arm(**{field: value})
    except CylplanError:
        return
    assert np.isfinite(arm.limits).all()
    for q in (arm.limits[:, 0], arm.limits.mean(axis=1), arm.limits[:, 1]):  # the reach is finite everywhere
        assert np.isfinite(arm.fk(q)).all(), (field, value)


@pytest.mark.parametrize("make, field", [
    (lambda: cylplan.Arm(q1_limits=5), "q1_limits"), (lambda: cylplan.Arm(q1_limits=(0, "x")), "q1_limits"),
    (lambda: cylplan.Arm(q1_limits=(0, 1, 2)), "q1_limits"), (lambda: cylplan.Arm(q2_limits=(0, 10**400)), "q2_limits"),
    (lambda: cylplan.Arm(a2=1e308), "a2"), (lambda: cylplan.Arm(q3_limits=(0, 1e300)), "q3_limits"),
    (lambda: cylplan.Scene.loads(None), "(file)"), (lambda: cylplan.Scene.loads(42), "(file)"),
])
def test_the_misuses_the_issue_found_are_typed_errors(make, field):
    with pytest.raises(CylplanError) as raised:
        make()
    assert field in str(raised.value)


@quick
@given(value=BAD)
def test_scene_loads(value):
    accepted_or_typed(lambda: cylplan.Scene.loads(value), "(file)")


@quick
@given(field=st.sampled_from(PARAM_FIELDS), value=BAD)
def test_planner_params(field, value):
    accepted_or_typed(lambda: cylplan.PlannerParams(**{field: value}), field)


@quick
@given(field=st.sampled_from(CYLINDER_FIELDS), value=BAD)
def test_cylinder(field, value):
    good = {"x": -300.0, "y": 0.0, "radius": 40.0, "height": 400.0}
    accepted_or_typed(lambda: cylplan.Cylinder(**{**good, field: value}), field)


@quick
@given(field=st.sampled_from(["start", "goal", "obstacles", "name", "arm"]), value=BAD)
def test_scene_from_dict(field, value):
    data = cylplan.Scene.example("paper-six-obstacles").to_dict()
    data[field] = value
    accepted_or_typed(lambda: cylplan.Scene.from_dict(data), field)


@quick
@given(value=BAD)
def test_scene_example_name(value):
    accepted_or_typed(lambda: cylplan.Scene.example(value), "name")


@quick
@given(field=st.sampled_from(["seed", "hard", "max_tries"]), value=BAD)
def test_random_scene(field, value):
    args = {"seed": 3, "max_tries": 50, field: value}
    if field == "max_tries" and isinstance(value, (int, float)) and not isinstance(value, bool) \
            and math.isfinite(value) and value > 1000:
        args["max_tries"] = 1000  # a large number of tries is allowed, only slow
    accepted_or_typed(lambda: cylplan.random_scene(**args), field)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(field=st.sampled_from(["seed", "params", "arm", "scene"]), value=BAD)
def test_plan(field, value):
    scene = cylplan.Scene.example("paper-six-obstacles")
    args = {"scene": scene, "seed": 0, "params": cylplan.PlannerParams(max_steps=50, escape=False)}
    args[field] = value
    accepted_or_typed(lambda: cylplan.plan(**args), field)


@quick
@given(field=st.sampled_from(["url", "timeout", "retries", "baudrate"]), value=BAD)
def test_hardware_connect_refuses_before_opening_anything(field, value):
    args = {"url": "/nonexistent/cylplan-port", "timeout": 0.05, "retries": 1, field: value}
    try:
        cylplan.hardware.connect(**args).close()
    except CylplanError as error:  # a bad setting names its field; a port that is not there says it cannot open it
        assert field in str(error) or "cannot open" in str(error), str(error)


def test_every_public_constructor_is_covered():
    covered = {"Arm", "PlannerParams", "Cylinder", "Scene", "random_scene", "plan"}
    public = {name for name in cylplan.__all__ if inspect.isclass(getattr(cylplan, name)) or
              inspect.isfunction(getattr(cylplan, name))}
    not_constructors = {"CylplanError", "HardwareError", "OutOfWorkspace", "SceneError", "FieldError",
                        "ParameterError", "Status", "StepRecord", "WorkspaceBounds", "Report", "Plan",
                        "field_at", "verify"}
    assert public - not_constructors <= covered, public - not_constructors - covered


@pytest.mark.parametrize("bad", [float("nan"), -1.0, "12", None])
def test_verify_names_its_arguments(bad):
    scene = cylplan.Scene.example("paper-six-obstacles")
    result = cylplan.plan(scene, seed=0, params=cylplan.PlannerParams(max_steps=30, escape=False))
    accepted_or_typed(lambda: cylplan.verify(result, scene, max_motion=bad), "max_motion")
