"""Rigid transforms: unit quaternions (x, y, z, w) and 4x4 homogeneous poses (metres)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from grasp_quality.defaults import QUATERNION_NORM_TOL
from grasp_quality.errors import GraspInputError
from grasp_quality.validate import vector


def quaternion_to_matrix(q: ArrayLike) -> np.ndarray:
    """(3, 3) rotation matrix of the unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(R: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix -> (4,) unit quaternion (x, y, z, w), with w >= 0."""
    q = Rotation.from_matrix(R).as_quat()  # (x, y, z, w)
    return -q if q[3] < 0 else q


def normalize_quaternion(quaternion: ArrayLike, field: str = "quaternion") -> np.ndarray:
    """(4,) the unit quaternion (x, y, z, w); GraspInputError when its norm differs from 1 by
    more than QUATERNION_NORM_TOL (a zero quaternion included) or it is not finite."""
    q = vector(quaternion, 4, f"{field} (x, y, z, w)")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > QUATERNION_NORM_TOL:
        raise GraspInputError(
            f"{field} (x, y, z, w) {q.tolist()} has norm {norm:.9g}: it must be unit length "
            f"within {QUATERNION_NORM_TOL:g}"
        )
    return q / norm


def pose_matrix(position: ArrayLike, quaternion: ArrayLike) -> np.ndarray:
    """(4, 4) homogeneous pose from position (3,) m and unit quaternion (x, y, z, w)."""
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix(normalize_quaternion(quaternion))
    T[:3, 3] = vector(position, 3, "position")
    return T
