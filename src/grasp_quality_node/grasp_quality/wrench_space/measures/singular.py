"""min_singular_value and isotropy: the classical grasp-matrix measures (e.g. Li & Sastry 1988;
Kim et al.), of the wrench matrix W (k, 6) whose rows are the edge wrenches [f, tau / r].

min_singular_value: the smallest singular value sigma_6 of W (0 when W has fewer than 6 rows or
rank < 6), in wrench units (newtons per unit normal force). isotropy: sigma_6 / sigma_1 in [0, 1]
(1: every wrench direction equally easy). Neither needs force closure.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality.validate import as_finite_array
from grasp_quality.wrench_space.quality import RANK_RTOL


def singular_values(wrenches: ArrayLike) -> np.ndarray:
    """(6,) singular values of the (k, 6) wrench matrix, largest first (zeros padded)."""
    w = as_finite_array("wrenches", wrenches, (None, 6))
    s = np.linalg.svd(w, compute_uv=False) if len(w) else np.zeros(0)
    s = np.concatenate([s, np.zeros(6 - len(s))])
    return np.where(s > RANK_RTOL * s[0], s, 0.0) if s[0] > 0 else s


def min_singular_value(wrenches: ArrayLike) -> float:
    return float(singular_values(wrenches)[5])


def isotropy(wrenches: ArrayLike) -> float:
    s = singular_values(wrenches)
    return float(s[5] / s[0]) if s[0] > 0 else 0.0
