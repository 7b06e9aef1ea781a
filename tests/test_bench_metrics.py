"""cylplan.bench.metrics: vertical reversals with hysteresis, path length ratio."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cylplan import FieldError
from cylplan.bench.metrics import length_ratio, path_length, percentile, vertical_reversals


def along(z):
    z = np.asarray(z, dtype=float)
    return np.column_stack([np.arange(len(z)), np.zeros(len(z)), z])


def test_a_monotone_path_has_no_reversal():
    assert vertical_reversals(along(np.linspace(300, 500, 50))) == 0
    assert vertical_reversals(along(np.linspace(500, 300, 50))) == 0


def test_up_then_down_is_one_reversal_and_back_up_two():
    assert vertical_reversals(along([300, 320, 340, 320, 300])) == 1
    assert vertical_reversals(along([300, 340, 300, 340])) == 2


def test_jitter_below_the_threshold_never_counts():
    z = 400 + 0.9 * np.tile([0.0, 1.0], 50)
    assert vertical_reversals(along(z), threshold=1.0) == 0
    assert vertical_reversals(along(z), threshold=0.5) == 98  # 99 moves; the first sets the direction


def test_a_slow_drift_back_counts_once_it_exceeds_the_threshold():
    # rises 5 mm, then falls back in 0.2 mm steps: one reversal, whatever the step.
    z = np.concatenate([np.linspace(0, 5, 6), np.linspace(5, 0, 26)])
    assert vertical_reversals(along(z)) == 1


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1000, 1000), min_size=2, max_size=40))
def test_reversals_never_exceed_the_number_of_turns(z):
    z = np.array(z)
    turns = int(np.sum(np.diff(np.sign(np.diff(z[np.r_[True, np.diff(z) != 0]]))) != 0))
    assert 0 <= vertical_reversals(along(z)) <= turns


def test_bad_input_is_a_field_error():
    with pytest.raises(FieldError, match="threshold"):
        vertical_reversals(along([1, 2]), threshold=-1)
    with pytest.raises(FieldError, match="points"):
        vertical_reversals(np.zeros((3, 2)))


def test_length_ratio_is_one_on_the_straight_line_and_more_on_a_detour():
    start, goal = np.array([0.0, 0, 0]), np.array([300.0, 400, 0])
    line = start + np.linspace(0, 1, 11)[:, None] * (goal - start)
    assert length_ratio(line, start, goal) == pytest.approx(1.0)
    detour = np.array([start, [300.0, 0, 0], goal])
    assert path_length(detour) == pytest.approx(700.0)
    assert length_ratio(detour, start, goal) == pytest.approx(1.4)


def test_percentile_skips_missing_values():
    assert percentile([None, 1.0, 3.0, float("inf")], 50) == 2.0
    assert percentile([None], 50) is None
