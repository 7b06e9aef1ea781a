"""The sympy derivation reproduces the paper's eq. (1), (2), (5), and the generated code is current."""

import numpy as np
import sympy as sp

from cylplan import _kinematics, symbolic


def test_t4_0_equals_paper_eq1_entry_by_entry():
    difference = sp.simplify(symbolic.t4_0() - symbolic.paper_eq1())
    assert difference == sp.zeros(4, 4)


def test_t2_0_equals_paper_eq2_entry_by_entry():
    difference = sp.simplify(symbolic.t2_0() - symbolic.paper_eq2())
    assert difference == sp.zeros(4, 4)


def test_position_equals_paper_eq5():
    assert sp.simplify(symbolic.position() - symbolic.paper_eq5()) == sp.zeros(3, 1)


def test_a_wrong_dh_row_breaks_the_match():
    # The comparison can fail: flip alpha_2's sign and eq. (2) no longer comes out.
    table = list(symbolic.DH_TABLE)
    table[1] = (0, symbolic.q2, symbolic.a2, sp.pi / 2)
    a1, a2_ = symbolic.link_matrices(table)[:2]
    assert sp.simplify(a1 * a2_ - symbolic.paper_eq2()) != sp.zeros(4, 4)


def test_dh_table_has_no_float_pi():
    for row in symbolic.DH_TABLE:
        for entry in row:
            assert not isinstance(sp.sympify(entry), sp.Float)


def test_generated_file_is_current():
    committed = symbolic.GENERATED_FILE.read_text()
    assert committed == symbolic.generate_source(), "run `python -m cylplan.symbolic` and commit _kinematics.py"


def test_generated_code_matches_lambdified_sympy(rng):
    q = rng.uniform(-3, 3, size=(50, 4))
    geometry = (250.0, 30.0, 60.0, 120.0)
    reference = sp.lambdify(symbolic.JOINTS + symbolic.GEOMETRY, symbolic.t4_0(), "numpy")
    generated = _kinematics.t4_0(*q.T, *geometry)
    for k in range(len(q)):
        np.testing.assert_allclose(generated[k], np.array(reference(*q[k], *geometry), dtype=float), atol=1e-12)


def test_generated_functions_broadcast_constants():
    out = _kinematics.t2_0(np.zeros((2, 3)), np.zeros((2, 3)), 250.0, 30.0)
    assert out.shape == (2, 3, 4, 4)
    assert np.all(out[..., 3, 3] == 1) and np.all(out[..., 2, 1] == -1)
