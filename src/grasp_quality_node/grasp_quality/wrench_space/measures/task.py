"""task_scale: the largest s such that s times every task wrench lies in the L1 wrench space.

Task wrenches are given in newtons and newton-metres about the centre of gravity (the torque
origin) and mapped into the wrench space as the grasp's own wrenches are: ``[f, tau / r]``. The
space is the L1 one with the sum of normal forces <= 1, so s is per unit total normal force;
s = 0 when some task wrench cannot be applied at all. With a single task wrench along the
worst-case direction (a unit wrench-space vector) s equals epsilon.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality import validate
from grasp_quality.wrench_space.measures.rays import reach
from grasp_quality.wrench_space.quality import QualityResult


def task_scale(quality: QualityResult, task_wrenches: ArrayLike, max_radius: float) -> float:
    """s of the L1 `quality` (QualityResult) for (k, 6) `task_wrenches` [N, N m]; torque scale
    `max_radius` r (m)."""
    w = validate.task_wrenches(task_wrenches)
    r = validate.radius(max_radius)
    mapped = np.hstack([w[:, :3], w[:, 3:] / r])
    return float(min(reach(quality, d) for d in mapped))
