"""gravity_resistance: how much weight the grasp can hold against a gravity direction.

The largest k such that the grasp can apply the force ``-k g / |g|`` at zero torque about the
centre of gravity (the torque origin), in the L1 wrench space (sum of normal forces <= 1): the
support force per unit total normal force, 0 when the grasp cannot push against gravity at all.
A grip that is not force closure (the paper's figure 3) can still hold the object against
gravity; this is the number for that. Units: newtons per newton of total normal force.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality import validate
from grasp_quality.wrench_space.measures.rays import reach
from grasp_quality.wrench_space.quality import QualityResult


def gravity_resistance(quality: QualityResult, gravity_direction: ArrayLike) -> float:
    """k of the L1 `quality` (QualityResult) against (3,) `gravity_direction` (object frame,
    any length but zero)."""
    g = validate.direction(gravity_direction, "gravity_direction")
    return reach(quality, np.concatenate([-g, np.zeros(3)]))
