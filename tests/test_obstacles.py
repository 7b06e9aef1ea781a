"""Cylinders (eq. 31) and the segment tests built on them, against brute force."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import cylplan
from cylplan import obstacles as obs

coord = st.floats(-300, 300)
cyl = st.tuples(coord, coord, st.floats(5, 100), st.floats(10, 500))
point = st.tuples(coord, coord, st.floats(-50, 600))


def test_contains_eq31_with_floor():
    c = cylplan.Cylinder(100, 0, 20, 300)
    assert c.contains([110, 0, 150])
    assert c.contains([120, 0, 300])  # on the surface counts (eq. 31 uses <=)
    assert not c.contains([121, 0, 150])
    assert not c.contains([100, 0, 301])
    assert not c.contains([100, 0, -1])  # the floor, missing from the paper
    assert c.contains([121, 0, 305], margin=5)


@given(cyl, point, point, st.floats(0, 20))
def test_horizontal_segment_matches_dense_sampling(c, a, b, margin):
    rows = np.array([c])
    a = np.array(a)
    b = np.array([b[0], b[1], a[2]])
    exact = obs.horizontal_segment_touches(rows, a, b, margin)[0]
    samples = a + np.linspace(0, 1, 4001)[:, None] * (b - a)
    sampled = obs.contains(rows, samples, margin).any()
    # Sampling can only miss contacts, never invent them.
    assert exact or not sampled
    if exact and not sampled:
        inner = obs.horizontal_segment_touches(rows, a, b, margin - 0.5)[0]
        assert not inner  # a miss is a graze within the sampling step


@given(cyl, point, st.floats(0, 200), st.floats(0, 20))
def test_vertical_segment_matches_dense_sampling(c, p, length, margin):
    rows = np.array([c])
    p = np.array(p)
    exact = obs.vertical_segment_touches(rows, p, length, margin)[0]
    samples = p + np.linspace(0, 1, 2001)[:, None] * np.array([0, 0, length])
    assert exact == obs.contains(rows, samples, margin).any() or abs(p[2] + length) < 0.2 or abs(p[2] - c[3] - margin) < 0.2


def test_as_array_round_trip():
    cs = [cylplan.Cylinder(1, 2, 3, 4), cylplan.Cylinder(5, 6, 7, 8)]
    np.testing.assert_array_equal(obs.as_array(cs), [[1, 2, 3, 4], [5, 6, 7, 8]])
    assert obs.as_array([]).shape == (0, 4)
