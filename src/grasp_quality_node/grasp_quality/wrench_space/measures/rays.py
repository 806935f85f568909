"""How far a wrench space reaches along a ray from the origin (gravity and task measures).

The space here is the L1 grasp wrench space with the sum of normal forces *at most* 1 (section
3.3.2 of the paper): ``conv(0, w_1, ..., w_k)``. It contains the origin, so along any direction d
the wrenches ``t d`` it holds are ``0 <= t <= reach(d)``; reach is 0 when the ray leaves at once.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from grasp_quality.wrench_space.quality import QualityResult


def reach_from_equations(equations: np.ndarray, direction: np.ndarray) -> float:
    """Largest t with t * direction inside a hull that holds the origin strictly inside:
    min over facets ``n . x + b <= 0`` facing the ray of ``-b / (n . d)``. (F, 7), (6,)."""
    dots = equations[:, :6] @ direction
    facing = dots > 0
    if not facing.any():
        return float("inf")
    return float(np.min(-equations[facing, 6] / dots[facing]))


def reach_lp(wrenches: np.ndarray, direction: np.ndarray) -> float:
    """Largest t with t * direction = sum_j l_j w_j, l >= 0, sum l <= 1 (linear program over
    the (k, 6) `wrenches`); 0 when only t = 0 is feasible."""
    k = len(wrenches)
    if k == 0:
        return 0.0
    cost = np.zeros(k + 1)
    cost[-1] = -1.0
    a_eq = np.hstack([wrenches.T, -direction[:, None]])
    a_ub = np.hstack([np.ones((1, k)), np.zeros((1, 1))])
    res = linprog(
        cost,
        A_ub=a_ub,
        b_ub=[1.0],
        A_eq=a_eq,
        b_eq=np.zeros(6),
        bounds=(0, None),
        method="highs",
    )
    return max(0.0, float(-res.fun)) if res.status == 0 else 0.0


def reach(quality: QualityResult, direction: np.ndarray) -> float:
    """reach(direction) of the L1 space of a `QualityResult` (wrench_space.quality): from its
    exact hull when force closure (the origin is inside; `hull_equations`: the fast method's
    own planes are its moved copy's, up to 1e-8 off relative on small grasps), by the linear
    program otherwise."""
    d = np.asarray(direction, dtype=float)
    equations = quality.hull_equations() if quality.force_closure else None
    if equations is not None:
        return reach_from_equations(equations, d)
    return reach_lp(np.asarray(quality.wrenches, dtype=float), d)
