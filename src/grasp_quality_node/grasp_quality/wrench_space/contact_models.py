"""Per-contact wrench sets of the two contact models: each point contact's edge wrenches, grouped.

* ``hard`` (the paper's): the ``m`` edges of the inscribed friction pyramid,
  ``[f_j, (d x f_j) / r]`` (``wrenches.contact_wrenches``).
* ``soft`` (linearised soft finger, after Kao & Cutkosky 1992 and Ciocarlie, Lackner & Allen
  2007): the same ``m`` edges plus two torsion edges ``[n, (d x n +- gamma n) / r]``: the contact
  can push along its normal while twisting about it by up to ``gamma`` newton-metres per newton
  of normal force. ``gamma = SOFT_TORSION_FACTOR * mu * a``: Coulomb friction integrated over a
  circular patch of radius ``a`` under uniform pressure gives a largest torsion of
  ``(2/3) mu a f_n`` (Howe & Cutkosky 1996); ``a`` is DEFAULT_SOFT_CONTACT_RADIUS. The friction
  limit couples force and torsion (an ellipsoid); the linearisation keeps the pyramid's tangential
  forces at zero torsion and the pure torsions at zero tangential force, and their convex hull: an
  inner approximation, as the pyramid is of the cone. A frictionless contact has no torsion.

Every group has the same size (``m`` or ``m + 2``), so groups are an (n, g, 6) array: the L1
wrench space hulls all rows, the L-infinity one sums the groups' cones.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality import validate
from grasp_quality.contact.friction import friction_cone_edges
from grasp_quality.defaults import (
    DEFAULT_CONE_EDGES,
    DEFAULT_SOFT_CONTACT_RADIUS,
    SOFT_TORSION_FACTOR,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.status import ContactModel
from grasp_quality.validate import as_finite_array
from grasp_quality.wrench_space.wrenches import contact_wrenches


def torsion_coefficients(mu: ArrayLike, radius: float = DEFAULT_SOFT_CONTACT_RADIUS) -> np.ndarray:
    """(n,) torsional friction limits gamma, metres (N m of torsion per N of normal force), of
    contacts with friction ``mu`` (n,) and patch radius ``radius`` (m): (2/3) mu a."""
    mu = as_finite_array("mu", mu, (None,))
    a = validate.number(radius, "soft contact radius", nonnegative=True)
    return SOFT_TORSION_FACTOR * mu * a


def contact_wrench_groups(
    points: ArrayLike,
    normals: ArrayLike,
    mu: ArrayLike,
    *,
    torque_origin: ArrayLike,
    max_radius: float,
    cone_edges: int = DEFAULT_CONE_EDGES,
    contact_model: str = "hard",
    soft_radius: float = DEFAULT_SOFT_CONTACT_RADIUS,
) -> np.ndarray:
    """Each point contact's edge wrenches.

    points, normals : (n, 3) contact points (m, object frame) and inward unit normals.
    mu : float or (n,) friction coefficients. torque_origin (3,) m; max_radius r (m) > 0.
    contact_model : 'hard' or 'soft' (see the module docstring).
    Returns (n, g, 6): g = cone_edges (hard) or cone_edges + 2 (soft, the last two rows the
    torsion edges +gamma, -gamma); rows [f (N per N of normal force), torque / r].
    """
    model = validate.contact_model(contact_model)
    p = as_finite_array("points", points, (None, 3))
    n = as_finite_array("normals", normals, (None, 3))
    if len(n) != len(p):
        raise GraspInputError(f"normals: {len(n)} rows but points has {len(p)}")
    m = validate.cone_edges(cone_edges)
    mu = validate.friction(mu, len(p))
    r = validate.radius(max_radius)
    origin = as_finite_array("torque_origin", torque_origin, (3,))
    edges = friction_cone_edges(n, mu, m)
    groups = contact_wrenches(p, edges, origin, r).reshape(len(p), m, 6)
    if model == ContactModel.HARD:
        return groups
    unit = n / np.linalg.norm(n, axis=1)[:, None]
    base = contact_wrenches(p, unit[:, None, :], origin, r).reshape(len(p), 6)
    twist = np.zeros((len(p), 6))
    twist[:, 3:] = (torsion_coefficients(mu, soft_radius)[:, None] * unit) / r
    torsion = np.stack([base + twist, base - twist], axis=1)
    return np.concatenate([groups, torsion], axis=1)


__all__ = ["contact_wrench_groups", "torsion_coefficients"]
