"""The lesson checkers pass right answers and catch the usual wrong ones."""

import numpy as np

import cylplan
from cylplan.lessons import check_fk, check_ik, check_segment_hits, check_step


def good_fk(q, arm):
    c, s = np.cos(q[0]), np.sin(q[0])
    return np.array([arm.a2 * c - (arm.d4 + q[2]) * s, arm.a2 * s + (arm.d4 + q[2]) * c, arm.d1 + q[1] - arm.a3])


def test_fk_checker():
    assert check_fk(good_fk).passed
    wrong = check_fk(lambda q, arm: good_fk(q, arm) + [0, 0, arm.a3])  # forgot the drop
    assert not wrong.passed and wrong.attempted and "case 0" in wrong.message


def test_ik_checker_catches_the_missing_offset():
    assert check_ik(lambda p, arm: arm.ik(p)).passed

    def naive(p, arm):
        reach = np.sqrt(p[0] ** 2 + p[1] ** 2 - arm.a2 ** 2)
        return np.array([np.arctan2(p[1], p[0]), p[2] + arm.a3 - arm.d1, reach - arm.d4])
    assert not check_ik(naive).passed


def test_step_checker_catches_the_printed_formula():
    assert check_step(lambda p, r, a: p + a * r / np.linalg.norm(r)).passed
    assert not check_step(lambda p, r, a: a * r / np.linalg.norm(r)).passed


def test_segment_checker_catches_top_view_only():
    from cylplan.collision import segment_entry

    assert check_segment_hits(lambda a, b, c: bool(np.isfinite(segment_entry(a, b, np.array([c]))[0][0]))).passed

    def top_view_only(a, b, c):
        tall = (c[0], c[1], c[2], 1e6)
        return bool(np.isfinite(segment_entry(a, b, np.array([tall]))[0][0]))
    assert not check_segment_hits(top_view_only).passed


def test_unattempted_and_crashing_functions_are_reported_not_raised():
    def todo(q, arm):
        raise NotImplementedError
    feedback = check_fk(todo)
    assert not feedback.attempted and "not attempted yet" in str(feedback)
    crash = check_fk(lambda q, arm: 1 / 0)
    assert crash.attempted and "ZeroDivisionError" in crash.message


def test_workspace_checker_catches_the_missing_sector():
    from cylplan.lessons import check_in_workspace

    assert check_in_workspace(lambda p, arm: bool(arm.in_workspace(p))).passed
    b = cylplan.Arm().workspace_bounds()

    def bands_only(p, arm):
        r = np.hypot(p[0], p[1])
        return b.r_inner <= r <= b.r_outer and b.z_min <= p[2] <= b.z_max
    assert not check_in_workspace(bands_only).passed


def test_arm_checker_catches_the_printed_height():
    from cylplan.collision import body_hits
    from cylplan.lessons import check_arm_hits

    assert check_arm_hits(lambda q, arm, c: bool(body_hits(arm, q, np.array([c]), 0, 0, 0)[0])).passed

    def wrong_height(q, arm, c):  # the paper's eq. (20): the arm taken at z_h
        shifted = (c[0], c[1], c[2], c[3] + arm.a3)
        return bool(body_hits(arm, q, np.array([shifted]), 0, 0, 0)[0])
    assert not check_arm_hits(wrong_height).passed


def test_line_checker_catches_end_points_only():
    from cylplan.lessons import check_line_in_workspace
    from cylplan.virtual_goal import segment_in_workspace

    assert check_line_in_workspace(lambda a, b, arm: segment_in_workspace(arm, a, b)).passed
    assert not check_line_in_workspace(lambda a, b, arm: bool(arm.in_workspace(a) and arm.in_workspace(b))).passed
