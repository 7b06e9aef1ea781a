"""Forward kinematics: the generated code against a hand-written formula, lambdify and RTB, in one run."""

from __future__ import annotations

import numpy as np
import sympy as sp

import cylplan
from cylplan import symbolic

from common import best_time, row, sized


def hand_written_fk(q, d1, a2, a3, d4):
    """Eq. (5) typed by hand: the baseline."""
    c, s = np.cos(q[:, 0]), np.sin(q[:, 0])
    reach = d4 + q[:, 2]
    return np.stack([a2 * c - reach * s, a2 * s + reach * c, d1 + q[:, 1] - a3], axis=-1)


def main() -> dict:
    arm = cylplan.Arm()
    rng = np.random.default_rng(0)
    limits = arm.limits
    q = rng.uniform(limits[:, 0], limits[:, 1], size=(sized(1_000_000, 2_000), 4))
    geometry = (arm.d1, arm.a2, arm.a3, arm.d4)
    lambdified = sp.lambdify(symbolic.JOINTS[:3] + symbolic.GEOMETRY, list(symbolic.position()), "numpy", cse=True)

    def run_lambdify():
        return np.stack(lambdified(q[:, 0], q[:, 1], q[:, 2], *geometry), axis=-1)

    np.testing.assert_allclose(arm.fk(q[:1000]), hand_written_fk(q[:1000], *geometry), atol=1e-9)
    n = len(q)
    baseline = best_time(lambda: hand_written_fk(q, *geometry), repeats=5) / n
    generated = best_time(lambda: arm.fk(q), repeats=5) / n
    lam = best_time(run_lambdify, repeats=5) / n
    single_q = q[0]
    single = best_time(lambda: arm.fk(single_q), repeats=5, number=20_000)
    single_base = best_time(lambda: hand_written_fk(q[:1], *geometry), repeats=5, number=20_000)
    print(f"Forward kinematics, {n:,} configurations (per configuration):")
    print(row("hand-written numpy eq. (5) [baseline]", baseline))
    print(row("cylplan Arm.fk (sympy-generated)", generated, baseline))
    print(row("sympy.lambdify(cse=True)", lam, baseline))
    print("Single configuration (per call):")
    print(row("hand-written numpy eq. (5) [baseline]", single_base, unit="us", scale=1e6))
    print(row("cylplan Arm.fk", single, single_base, unit="us", scale=1e6))
    results = {"fk_batch_ns": generated * 1e9, "fk_batch_ratio": generated / baseline, "fk_single_us": single * 1e6}
    results.update(_rtb(arm, q[:10_000]))
    return results


def _rtb(arm, q):
    try:
        import roboticstoolbox as rtb
    except Exception as error:  # the bench extra is optional
        print(f"  roboticstoolbox-python not available ({type(error).__name__}); skipped")
        return {}
    robot = rtb.DHRobot([
        rtb.RevoluteDH(d=arm.d1),
        rtb.PrismaticDH(theta=0, a=arm.a2, alpha=-np.pi / 2, qlim=list(arm.q2_limits)),
        rtb.PrismaticDH(theta=np.pi / 2, a=arm.a3, qlim=list(arm.q3_limits)),
        rtb.RevoluteDH(d=arm.d4),
    ])
    poses = robot.fkine(q[:100])
    np.testing.assert_allclose(np.array([p.t for p in poses]), arm.fk(q[:100]), atol=1e-9)
    ours = best_time(lambda: arm.fk(q), repeats=5)
    theirs = best_time(lambda: robot.fkine(q), repeats=2)
    print(f"Trajectory of {len(q)} configurations:")
    print(row("roboticstoolbox DHRobot.fkine [baseline]", theirs, unit="ms", scale=1e3))
    print(row("cylplan Arm.fk", ours, theirs, unit="ms", scale=1e3))
    print(f"  -> cylplan is {theirs / ours:,.0f}x faster than DHRobot.fkine")
    return {"rtb_speedup": theirs / ours}


if __name__ == "__main__":
    main()
