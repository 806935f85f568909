"""Coulomb friction cones approximated by inscribed pyramids (Miller & Allen 1999, section 3.3.1).

A contact with inward unit normal ``n`` and friction coefficient ``mu`` gets ``m`` edge forces

    f_j = n + mu * (cos(2 pi j / m) t1 + sin(2 pi j / m) t2),   j = 0 .. m-1,

each with unit normal component. The pyramid is inscribed in the cone of half angle atan(mu), so a
quality computed from it is a lower bound of the true cone's.

Conventions other modules rely on:

* Frictionless contact (``mu == 0``): the output keeps its fixed shape ``(n, m, 3)`` and the
  contact's ``m`` edges are all equal to its normal. The convex hull of the edges (and of the
  wrenches built from them) is the same as with the normal alone, so the contact "contributes its
  normal force alone"; only the row count (always ``n * m`` wrenches) ignores it.
* Tangent basis: ``t1 = normalize(n x a)`` with ``a`` the coordinate axis least aligned with
  ``n`` (lowest index on ties), ``t2 = n x t1``; ``(t1, t2, n)`` is right-handed. Deterministic,
  a function of ``n`` alone.
* Normals are normalised here; a normal of length below ``MIN_NORMAL_LENGTH`` is an input error.
"""

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality.defaults import DEFAULT_CONE_EDGES
from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.polygons import cross
from grasp_quality.validate import as_finite_array, cone_edges, friction

#: Normals shorter than this (before normalisation) are rejected.
MIN_NORMAL_LENGTH = 1e-9


def friction_cone_edges(
    normals: ArrayLike, mu: ArrayLike, edges: int = DEFAULT_CONE_EDGES
) -> np.ndarray:
    """Edge forces of each contact's inscribed friction pyramid.

    Parameters
    ----------
    normals : (n, 3) float
      Contact normals pointing into the object (normalised here).
    mu : float or (n,) float
      Coulomb coefficients of static friction, ``>= 0`` (0 is a frictionless contact).
    edges : int
      Pyramid sides ``m >= 3``.

    Returns
    -------
    forces : (n, m, 3) float
      Edge forces, unit normal component (newtons per newton of normal force); frictionless
      contacts repeat their normal ``m`` times.
    """
    n = as_finite_array("normals", normals, (None, 3))
    return cone_edges_unchecked(n, friction(mu, len(n)), cone_edges(edges))


def cone_edges_unchecked(normals: np.ndarray, mu: np.ndarray, edges: int) -> np.ndarray:
    """:func:`friction_cone_edges` for validated (n, 3) normals, (n,) mu and int edges."""
    length = np.sqrt(np.einsum("ij,ij->i", normals, normals))
    if (length < MIN_NORMAL_LENGTH).any():
        bad = int(np.argmax(length < MIN_NORMAL_LENGTH))
        raise GraspInputError(
            f"normals: normal {bad} has length {length[bad]:.3g}, not a direction"
        )
    n = normals / length[:, None]
    t1, t2 = tangent_basis(n)
    angle = 2.0 * np.pi * np.arange(edges) / edges
    ring = (
        np.cos(angle)[None, :, None] * t1[:, None, :]
        + np.sin(angle)[None, :, None] * t2[:, None, :]
    )
    return n[:, None, :] + mu[:, None, None] * ring


def tangent_basis(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic tangents ``t1, t2``, each (n, 3) unit, with ``(t1, t2, n)`` right-handed.

    ``normals`` is (n, 3) unit.
    """
    axis = np.eye(3)[np.argmin(np.abs(normals), axis=1)]
    t1 = cross(normals, axis)
    t1 /= np.sqrt(np.einsum("ij,ij->i", t1, t1))[:, None]
    return t1, cross(normals, t1)
