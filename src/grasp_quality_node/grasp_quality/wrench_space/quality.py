"""Grasp wrench space and its quality measures (Miller & Allen 1999, section 3.3.2).

The grasp wrench space is the convex hull of all contacts' edge wrenches (sum of normal forces
<= 1), built by Qhull through ``scipy.spatial.ConvexHull`` with ``QHULL_OPTIONS``: scipy's
default for 6-D input (``Qx``, plus the always-on ``Qt``) and ``Q12``, which lets Qhull merge a
"dupridge" by a wide merge instead of failing (seen on real grasps with near-coplanar patch
vertices; identical hulls where the default succeeds). Joggle (``QJ``) is never used: degeneracy
is decided before Qhull by an SVD rank test, and a Qhull precision error on input that passed it
is reported as a degenerate result, not retried with joggle.

Tolerances (relative to the largest wrench norm ``s`` of the set):

* ``RANK_RTOL``: a singular value ``<= RANK_RTOL * sigma_max`` counts as zero (linear rank of the
  wrench matrix, and affine rank of the centred matrix: a 6-D hull needs affine rank 6).
* ``FORCE_CLOSURE_TOL``: force closure needs the origin at least ``FORCE_CLOSURE_TOL * s`` inside
  every facet. Without it, joggled Qhull reports epsilon ~1e-11 for rank-deficient sets.

Degenerate input (no wrenches, fewer than 7, rank < 6, flat hull, Qhull error) is normal input:
``force_closure=False, epsilon=0, volume=0`` with a ``reason``. A full-rank set whose hull misses
the origin is not force closure either, but keeps the hull's volume and equations.
"""

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import ConvexHull, QhullError

from grasp_quality import validate
from grasp_quality.contact.friction import cone_edges_unchecked
from grasp_quality.defaults import DEFAULT_CONE_EDGES
from grasp_quality.errors import GraspInputError
from grasp_quality.validate import as_finite_array
from grasp_quality.wrench_space.wrenches import wrenches_unchecked

#: Origin must lie this far (times the largest wrench norm) inside every facet for force closure.
FORCE_CLOSURE_TOL = 1e-9
#: Singular values at or below this fraction of the largest one count as zero.
RANK_RTOL = 1e-9
#: Qhull options of the 6-D hull (see the module docstring).
QHULL_OPTIONS = "Qx Q12"


@dataclass(frozen=True, eq=False)
class QualityResult:
    """Quality of one wrench set; arrays are read-only.

    force_closure : bool, origin strictly inside the hull (by ``FORCE_CLOSURE_TOL``).
    epsilon : float, distance origin -> nearest facet (wrench units); 0.0 unless force closure.
    volume : float, 6-D hull volume; 0.0 when the hull is flat (rank < 6) or not built.
    worst_wrench : (6,) float or None, epsilon times the nearest facet's outward unit normal;
      None unless force closure.
    reason : str, '' when force closure, else why not.
    wrenches : (k, 6) float, the matrix that was hulled.
    equations : (F, 7) float or None, hull halfspaces ``[n, b]`` with ``n . x + b <= 0`` inside,
      ``n`` unit (one row per Qhull simplex, so merged facets repeat); None when no hull was built.
    """

    force_closure: bool
    epsilon: float
    volume: float
    worst_wrench: np.ndarray | None
    reason: str
    wrenches: np.ndarray = field(repr=False)
    equations: np.ndarray | None = field(repr=False)

    @property
    def worst_force(self) -> np.ndarray | None:
        """(3,) force part of ``worst_wrench``, or None."""
        return None if self.worst_wrench is None else self.worst_wrench[:3]

    @property
    def worst_torque(self) -> np.ndarray | None:
        """(3,) torque part of ``worst_wrench`` (already divided by r), or None."""
        return None if self.worst_wrench is None else self.worst_wrench[3:]


def evaluate_wrenches(wrenches: ArrayLike) -> QualityResult:
    """Force closure, epsilon, volume and worst-case wrench of a wrench set.

    ``wrenches`` is (k, 6) float ``[f, tau]``; returns a :class:`QualityResult`.
    Raises :class:`GraspInputError` on a bad shape, NaN or infinite values.
    """
    w = as_finite_array("wrenches", wrenches, (None, 6))
    return _evaluate(w.copy(), "no wrenches")


def evaluate_contacts(
    points: ArrayLike,
    normals: ArrayLike,
    friction: ArrayLike,
    *,
    torque_origin: ArrayLike = (0.0, 0.0, 0.0),
    max_radius: float | None = None,
    cone_edges: int = DEFAULT_CONE_EDGES,
) -> QualityResult:
    """Quality of a grasp given by its point contacts.

    Parameters
    ----------
    points : (n, 3) float
      Contact points, metres, object frame.
    normals : (n, 3) float
      Unit contact normals pointing into the object.
    friction : float or (n,) float
      Coefficients of static friction, ``>= 0`` (0: frictionless, normal force only).
    torque_origin : (3,) float
      Torque origin, metres (normally the object's centre of gravity).
    max_radius : float or None
      Torque scale r, metres (normally the largest distance from the torque origin to an object
      vertex); None uses ``max |points - torque_origin|`` (1.0 if that is 0).
    cone_edges : int
      Sides of each friction pyramid, ``>= 3``.

    Returns
    -------
    result : QualityResult
      ``result.wrenches`` is (n * cone_edges, 6), grouped by contact in input order.
    """
    p = as_finite_array("points", points, (None, 3))
    n = as_finite_array("normals", normals, (None, 3))
    if len(n) != len(p):
        raise GraspInputError(f"normals: {len(n)} rows but points has {len(p)}")
    origin = as_finite_array("torque_origin", torque_origin, (3,))
    edges = cone_edges_unchecked(
        n, validate.friction(friction, len(n), "friction"), validate.cone_edges(cone_edges)
    )
    if max_radius is None:
        d2 = np.einsum("ij,ij->i", p - origin, p - origin)
        max_radius = float(np.sqrt(d2.max(initial=0.0))) or 1.0
    return _evaluate(
        wrenches_unchecked(p, edges, origin, validate.radius(max_radius)), "no contacts"
    )


def _evaluate(w, empty_reason):
    w.flags.writeable = False
    k = len(w)
    if k == 0:
        return _degenerate(w, empty_reason)
    if k < 7:
        return _degenerate(w, f"only {k} wrenches: a 6-D hull needs at least 7")
    centred = np.linalg.svd(w - w.mean(axis=0), compute_uv=False)
    if np.count_nonzero(centred > RANK_RTOL * centred[0]) < 6:
        rank = _rank(w)
        if rank < 6:
            return _degenerate(
                w, f"wrench matrix has rank {rank} < 6: some wrenches cannot be resisted"
            )
        return _degenerate(w, "wrenches lie in a hyperplane missing the origin: the hull is flat")
    try:
        hull = ConvexHull(w, qhull_options=QHULL_OPTIONS)
    except QhullError as exc:
        return _degenerate(w, f"Qhull failed: {str(exc).strip().splitlines()[0]}")
    eq = hull.equations
    eq.flags.writeable = False
    nearest = int(np.argmax(eq[:, 6]))
    margin = -float(eq[nearest, 6])
    tol = FORCE_CLOSURE_TOL * float(np.sqrt(np.max(np.einsum("ij,ij->i", w, w))))
    if margin > tol:
        worst = margin * eq[nearest, :6]
        worst.flags.writeable = False
        return QualityResult(True, margin, float(hull.volume), worst, "", w, eq)
    if margin > -tol:
        why = f"origin on the hull boundary (margin {margin:.3g}, tolerance {tol:.3g})"
    else:
        why = f"origin outside the hull (by {-margin:.6g})"
    return QualityResult(False, 0.0, float(hull.volume), None, "not force closure: " + why, w, eq)


def _degenerate(w, reason):
    return QualityResult(False, 0.0, 0.0, None, "not force closure: " + reason, w, None)


def _rank(w):
    s = np.linalg.svd(w, compute_uv=False)
    return int(np.count_nonzero(s > RANK_RTOL * s[0])) if s[0] > 0 else 0
