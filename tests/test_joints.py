"""§5-1 joint solve: eq. (28)–(30) against the exact solve."""

import math

import numpy as np
import pytest

import cylplan
from cylplan import joints


def straight_path(arm, a, b, spacing=1.2):
    n = int(np.ceil(np.linalg.norm(np.subtract(b, a)) / spacing)) + 1
    return np.asarray(a) + np.linspace(0, 1, n)[:, None] * (np.subtract(b, a))


def test_exact_solve_reproduces_the_points(arm):
    path = straight_path(arm, [-350, 350, 380], [-380, -330, 420])[np.r_[0:10, -10:0]]
    q = joints.exact_joint_solve(arm, path)
    np.testing.assert_allclose(arm.fk(q), path, atol=1e-9)
    assert np.all(q[:, 3] == 0)


def test_eq28_is_exact_when_a2_is_zero():
    arm = cylplan.Arm(a2=0.0)
    path = straight_path(arm, [-150, 500, 300], [-500, -150, 400])
    error = joints.paper_solve_error(arm, path)
    assert error.max_q1_error_deg < 1e-6 and error.max_position_error_mm < 1e-6


def test_eq28_drifts_when_a2_is_not_zero_and_the_reach_changes(arm):
    path = straight_path(arm, [-150, 500, 300], [-500, -150, 400])
    error = joints.paper_solve_error(arm, path)
    assert error.max_q1_error_deg > 0.5 and error.max_position_error_mm > 2
    # bounded by atan2(704.2, 30) - atan2(120, 30), errata item 26
    assert error.max_q1_error_deg <= math.degrees(math.atan2(704.2, 30) - math.atan2(120, 30)) + 1e-9


def test_eq28_is_exact_on_a_constant_reach_arc(arm):
    q = np.column_stack([np.linspace(0.2, 2.5, 200), np.full(200, 100.0), np.full(200, 300.0)])
    error = joints.paper_solve_error(arm, arm.fk(q))
    assert error.max_q1_error_deg < 1e-6


def test_printed_eq28_is_unsigned():
    a, b = [0.0, 300, 0], [-30.0, 300, 0]
    assert joints.q1_increment_paper(a, b, signed=False) == pytest.approx(-joints.q1_increment_paper(b, a, signed=True))
    assert joints.q1_increment_paper(b, a, signed=False) > 0


def test_eq30_switches_form_near_its_singularities(arm):
    for q1 in (0.0, math.pi / 2, math.pi, 1.0):
        p = arm.fk([q1, 100, 250])
        assert joints.q3_paper(arm, p, q1) == pytest.approx(250)


def test_eq29(arm):
    assert joints.q2_paper(arm, [0, 0, 400]) == pytest.approx(400 + 60 - 250)
