"""§3 Method principles: the attract, repel and resultant vectors and the step (eq. 6–12).

Symbols: P_h the end-effector point, P_g the goal (or the current virtual goal),
P_o the predicted contact point on an obstacle, D_a = |P_h P_o| (eq. 9), rho
the obstacle's influence distance, alpha the step size.

Two versions live side by side. The ``*_paper`` functions compute what the
paper prints (with only the unavoidable fixes, each named); the others are the
corrected field the planner uses by default:

* eq. (7)'s repel vector X_h − X_o points straight back along the attract
  line, because P_o lies on that line, so the resultant of eq. (10) has the
  same direction as the attract vector: no avoidance at all (errata item 7).
  The corrected repel vector points along the obstacle's outward surface
  normal at P_o, weighted k_rep·(rho/D_a − 1): zero at rho, unbounded at contact.
* eq. (11) drops "+ P_h" (errata item 10): P_new = P_h + alpha·R/|R|.
"""

from __future__ import annotations

import numpy as np


def attract(p_h, p_g) -> np.ndarray:
    """Attraction vector P_h→P_g = X_g − X_h (eq. 6)."""
    return np.asarray(p_g, dtype=float) - np.asarray(p_h, dtype=float)


def contact_distance(p_h, p_o) -> np.ndarray:
    """D_a, the distance from P_h to the contact point P_o (eq. 9)."""
    return np.linalg.norm(np.asarray(p_h, dtype=float) - np.asarray(p_o, dtype=float), axis=-1)


def repel_paper(p_h, p_o, rho: float) -> np.ndarray:
    """Repel vector P_o→P_h = X_h − X_o when D_a ≤ rho, else 0 (eq. 7 gated by eq. 8).

    The paper labels eq. (7) "P_o·P_g"; its own ΔX = X_h − X_o and eqs. (8)
    and (10) say P_o·P_h, which is used (errata item 6).
    """
    v = np.asarray(p_h, dtype=float) - np.asarray(p_o, dtype=float)
    d_a = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(d_a <= rho, v, 0.0)


def repel_weight(d_a, rho: float, k_rep: float) -> np.ndarray:
    """Corrected repel magnitude k_rep·(rho/D_a − 1) for D_a ≤ rho, else 0 (replaces eq. 8's gate)."""
    d_a = np.maximum(np.asarray(d_a, dtype=float), 1e-9)
    return np.where(d_a <= rho, k_rep * (rho / d_a - 1.0), 0.0)


def repel_normal(normal, d_a, rho: float, k_rep: float) -> np.ndarray:
    """Corrected repel vector: the outward surface normal at P_o, weighted by ``repel_weight``."""
    return np.asarray(normal, dtype=float) * repel_weight(d_a, rho, k_rep)[..., None]


def resultant(attract_vector, repel_vectors) -> np.ndarray:
    """R = P_h→P_g + Σ P_o→P_h (eq. 10); the corrected field passes a unit attract vector."""
    repel_vectors = np.asarray(repel_vectors, dtype=float).reshape(-1, 3)
    return np.asarray(attract_vector, dtype=float) + repel_vectors.sum(axis=0)


def step_size(d_a, rho: float, alpha_near: float, alpha_far: float) -> float:
    """alpha = alpha_near when the nearest D_a ≤ rho, else alpha_far (eq. 12)."""
    d_a = np.asarray(d_a, dtype=float)
    return alpha_near if d_a.size and float(d_a.min()) <= rho else alpha_far


def step_paper(r, alpha: float) -> np.ndarray:
    """Eq. (11) exactly as printed: alpha·R/|R|, a displacement, not a point."""
    r = np.asarray(r, dtype=float)
    return alpha * r / np.linalg.norm(r)


def step(p_h, r, alpha: float) -> np.ndarray:
    """P_h_new = P_h + alpha·R/|R| (eq. 11 with the missing "+ P_h", errata item 10)."""
    return np.asarray(p_h, dtype=float) + step_paper(r, alpha)
