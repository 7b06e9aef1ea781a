"""§3 vectors (eq. 6–12), including why the printed repel vector cannot steer."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cylplan import vectors

pt = st.tuples(*(st.floats(-500, 500),) * 3).map(np.array)


@given(pt, pt)
def test_attract_points_from_hand_to_goal(p_h, p_g):
    np.testing.assert_allclose(vectors.attract(p_h, p_g), p_g - p_h)


@given(pt, pt, st.floats(0.05, 0.95))
def test_printed_repel_never_changes_the_step_direction(p_h, p_g, t):
    # Errata item 7: P_o lies on P_h→P_g, so X_h − X_o is antiparallel to the attract vector.
    if np.linalg.norm(p_g - p_h) < 1e-3:
        return
    p_o = p_h + t * (p_g - p_h)
    r = vectors.resultant(vectors.attract(p_h, p_g), [vectors.repel_paper(p_h, p_o, rho=1e9)])
    a = vectors.attract(p_h, p_g)
    np.testing.assert_allclose(r / np.linalg.norm(r), a / np.linalg.norm(a), atol=1e-9)


def test_corrected_repel_turns_the_step():
    p_h, p_g = np.zeros(3), np.array([100.0, 0, 0])
    normal = np.array([-0.6, 0.8, 0.0])  # a grazing contact: the surface faces back and sideways
    repel = vectors.repel_normal(normal[None], np.array([10.0]), rho=60.0, k_rep=1.0)
    r = vectors.resultant(vectors.attract(p_h, p_g) / 100.0, repel)
    assert r[1] > 1.0  # a real lateral component


def test_paper_gate_eq8():
    assert np.all(vectors.repel_paper([0, 0, 0], [10, 0, 0], rho=5.0) == 0)
    np.testing.assert_allclose(vectors.repel_paper([0, 0, 0], [10, 0, 0], rho=20.0), [-10, 0, 0])


def test_repel_weight_is_zero_at_rho_and_grows_toward_contact():
    w = vectors.repel_weight(np.array([60.0, 30.0, 1.0, 61.0]), rho=60.0, k_rep=2.0)
    np.testing.assert_allclose(w, [0.0, 2.0, 118.0, 0.0])


def test_contact_distance_eq9():
    assert vectors.contact_distance([0, 0, 0], [3, 4, 0]) == pytest.approx(5.0)


def test_step_adds_p_h_the_paper_drops_it():
    p_h, r = np.array([100.0, 200, 300]), np.array([0.0, 3, 4])
    np.testing.assert_allclose(vectors.step_paper(r, 5.0), [0, 3, 4])
    np.testing.assert_allclose(vectors.step(p_h, r, 5.0), [100, 203, 304])


def test_step_size_eq12():
    assert vectors.step_size(np.array([70.0, 50.0]), 60.0, 2.0, 12.0) == 2.0
    assert vectors.step_size(np.array([70.0]), 60.0, 2.0, 12.0) == 12.0
    assert vectors.step_size(np.array([]), 60.0, 2.0, 12.0) == 12.0
