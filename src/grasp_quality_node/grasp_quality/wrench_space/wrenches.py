"""Contact wrenches w = (f, (d x f) / r) (Miller & Allen 1999, equation 1).

``d`` runs from the torque origin (normally the object's centre of gravity) to the contact and
``r`` is the torque scale, by default the largest distance from the torque origin to any object
vertex (GraspIt's ``computeDefaultMaxRadius``, the paper's lambda = 1 / r), which keeps |tau| <=
|f| for points on the object and makes epsilon independent of object scale.
"""

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.polygons import cross
from grasp_quality.validate import as_finite_array, radius


def contact_wrenches(
    points: ArrayLike, edges: ArrayLike, torque_origin: ArrayLike, max_radius: float
) -> np.ndarray:
    """Wrenches of every cone edge of every contact.

    Parameters
    ----------
    points : (n, 3) float
      Contact points, metres, object frame.
    edges : (n, m, 3) float
      Edge forces per contact (from :func:`friction_cone_edges`), newtons per unit normal force.
    torque_origin : (3,) float
      Torque origin, metres, object frame.
    max_radius : float
      Torque scale ``r > 0``, metres.

    Returns
    -------
    wrenches : (n * m, 6) float
      Rows ``[f, (d x f) / r]`` grouped by contact in input order (rows ``i*m .. i*m + m-1``
      belong to contact ``i``); torque part in newtons (newton-metres divided by ``r``).
    """
    p = as_finite_array("points", points, (None, 3))
    f = as_finite_array("edges", edges, (None, None, 3))
    if len(f) != len(p):
        raise GraspInputError(f"edges: {len(f)} contacts but points has {len(p)}")
    origin = as_finite_array("torque_origin", torque_origin, (3,))
    return wrenches_unchecked(p, f, origin, radius(max_radius))


def wrenches_unchecked(
    points: np.ndarray, edges: np.ndarray, torque_origin: np.ndarray, max_radius: float
) -> np.ndarray:
    """:func:`contact_wrenches` for validated arrays and a float ``max_radius > 0``."""
    d = (points - torque_origin)[:, None, :]
    torque = cross(d, edges) / max_radius
    return np.concatenate([edges, torque], axis=2).reshape(-1, 6)
