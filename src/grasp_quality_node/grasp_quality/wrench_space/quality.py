"""Grasp wrench space and its quality measures (Miller & Allen 1999, section 3.3.2).

The grasp wrench space is the convex hull of all contacts' edge wrenches (sum of normal forces
<= 1), built by Qhull through ``scipy.spatial.ConvexHull`` with ``QHULL_OPTIONS``: scipy's
default for 6-D input (``Qx``, plus the always-on ``Qt``) and ``Q12``, which lets Qhull merge a
"dupridge" by a wide merge instead of failing (seen on real grasps with near-coplanar patch
vertices; identical hulls where the default succeeds). Qhull's joggle (``QJ``) is never used:
degeneracy is decided before Qhull by an SVD rank test, and a Qhull precision error on input that
passed it is reported as a degenerate result, not retried with joggle.

Tolerances (relative to the largest wrench norm ``s`` of the set):

* ``RANK_RTOL``: a singular value ``<= RANK_RTOL * sigma_max`` counts as zero (linear rank of the
  wrench matrix, and affine rank of the centred matrix: a 6-D hull needs affine rank 6).
* ``FORCE_CLOSURE_TOL``: force closure needs the origin at least ``FORCE_CLOSURE_TOL * s`` inside
  every facet. Without it, joggled Qhull reports epsilon ~1e-11 for rank-deficient sets.

Two methods (``method=``), both exact to the tolerances below:

* ``"exact"``: Qhull with ``QHULL_OPTIONS`` on the wrenches themselves (the reference).
* ``"fast"`` (default): Qhull without merging (``Q0``; on a precision error, other moves, then
  ``QHULL_OPTIONS``) on a copy of the wrenches moved by a fixed pseudo-random amount of at most
  ``PERTURB_RTOL * s`` per coordinate (so ``delta = sqrt(6) * PERTURB_RTOL * s`` per wrench).
  Merging coplanar facets is most of the exact hull's time; the moved copy has none. Before
  that, wrenches that cannot be hull vertices are set aside (same force part as others and the
  torque part inside their hull: a patch's inner points, duplicates; `_vertex_candidates`), as
  the moved copy would make them vertices. What is reported is still the exact hull's:

  - *volume*: the moved hull's. Both hulls lie within ``delta`` of each other, so the volume
    differs by at most about ``delta * area``; used only when that is ``<= VOLUME_RTOL * volume``.
  - *epsilon*: every facet of the moved hull, carried back to the original wrenches, is a simplex
    inside the exact hull, and these simplices still surround the origin (it is more than
    ``delta`` inside every moved facet); so epsilon is at least the smallest distance from the
    origin to their affine hulls (``L``). Along the unit normal of each near simplex (through 6
    original wrenches) the support ``max_i w_i . u`` bounds epsilon from above (``U``). Only
    simplices within ``delta`` of the nearest need computing. When ``U - L <= CERTIFY_RTOL * s``
    the result is ``epsilon = U``, ``worst_wrench = U * u``.
  - *equations*: the moved hull's (within ``delta`` of the exact facets; one row per simplex).

  When any of these checks fails, or the origin is within ``FORCE_CLOSURE_TOL * s + 4 delta`` of
  the moved hull's boundary (where force closure could differ), the exact method is used; so
  force closure is decided as by the exact method.

``volume=False`` asks for epsilon alone (force closure, epsilon, worst wrench; ``volume`` is NaN
and ``equations`` None): on sets of at least ``SEARCH_MIN_WRENCHES`` an expanding-polytope search
hulls only a growing subset of the wrenches (starting from the extreme ones along the 12 axis
directions, adding the support points along the normals of the subset hull's nearest facets) and
certifies its nearest facet as above, the upper bound taken over all wrenches; a direction with
support below ``FORCE_CLOSURE_TOL * s / 2`` decides "not force closure". Smaller sets, and sets
where the search gives up (``SEARCH_ROUNDS``, ``SEARCH_MAX_FRACTION``), take the full hull of the
fast method (so ``volume`` and ``equations`` are then given).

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
from grasp_quality.defaults import DEFAULT_CONE_EDGES, DEFAULT_QUALITY_METHOD
from grasp_quality.errors import GraspInputError
from grasp_quality.validate import as_finite_array
from grasp_quality.wrench_space.wrenches import wrenches_unchecked

#: Origin must lie this far (times the largest wrench norm) inside every facet for force closure.
FORCE_CLOSURE_TOL = 1e-9
#: Singular values at or below this fraction of the largest one count as zero.
RANK_RTOL = 1e-9
#: Qhull options of the 6-D hull (see the module docstring).
QHULL_OPTIONS = "Qx Q12"
#: Fast method: largest move of a coordinate of the perturbed copy (times s).
PERTURB_RTOL = 1e-10
#: Fast method: seed of the perturbation (fixed: the same wrenches give the same result).
PERTURB_SEED = 20260214
#: Fast method: epsilon is certified when its two bounds differ by at most this (times s).
CERTIFY_RTOL = 1e-13
#: Fast method: largest accepted bound on the volume's relative error.
VOLUME_RTOL = 5e-7
#: Epsilon alone: smaller sets take the fast method's full hull (as fast as the search there).
SEARCH_MIN_WRENCHES = 200
#: Epsilon alone: the search gives up (and hulls everything) after this many rounds.
SEARCH_ROUNDS = 60
#: Epsilon alone: each round adds the support points along the normals of the facets within this
#: fraction of the nearest one's distance.
SEARCH_BAND = 0.05
#: Epsilon alone: the search gives up when its subset exceeds this fraction of the wrenches.
SEARCH_MAX_FRACTION = 0.5


@dataclass(frozen=True, eq=False)
class QualityResult:
    """Quality of one wrench set; arrays are read-only.

    force_closure : bool, origin strictly inside the hull (by ``FORCE_CLOSURE_TOL``).
    epsilon : float, distance origin -> nearest facet (wrench units); 0.0 unless force closure.
    volume : float, 6-D hull volume; 0.0 when the hull is flat (rank < 6) or not built; NaN when
      not asked for (``volume=False``).
    worst_wrench : (6,) float or None, epsilon times the nearest facet's outward unit normal;
      None unless force closure.
    reason : str, '' when force closure, else why not.
    wrenches : (k, 6) float, the matrix that was hulled.
    equations : (F, 7) float or None, hull halfspaces ``[n, b]`` with ``n . x + b <= 0`` inside,
      ``n`` unit (one row per Qhull simplex, so merged facets repeat); None when no hull was built
      or ``volume=False``. The fast method gives its perturbed hull's (within ``delta``); use
      :meth:`hull_equations` for the exact hull's.
    method : str, the method that built ``volume`` and ``equations``: "exact" or "fast".
    """

    force_closure: bool
    epsilon: float
    volume: float
    worst_wrench: np.ndarray | None
    reason: str
    wrenches: np.ndarray = field(repr=False)
    equations: np.ndarray | None = field(repr=False)
    method: str = field(default="exact", repr=False)

    def hull_equations(self) -> np.ndarray | None:
        """(F, 7) halfspaces of the exact hull (as ``equations``), or None without a hull.

        ``equations`` itself when the exact method built them; else Qhull with QHULL_OPTIONS on
        ``wrenches``, computed on the first call and kept. The same planes as the exact
        method's ``equations`` on these wrenches, not always row for row: how Qhull merges
        near-coplanar facets (so how many simplices a merged facet is listed as) can differ
        between two runs.
        """
        if self.method == "exact" or self.equations is None:
            return self.equations
        cached = self.__dict__.get("_hull_equations")
        if cached is None:
            cached = _exact(self.wrenches, -np.inf).equations
            object.__setattr__(self, "_hull_equations", cached)
        return cached

    @property
    def worst_force(self) -> np.ndarray | None:
        """(3,) force part of ``worst_wrench``, or None."""
        return None if self.worst_wrench is None else self.worst_wrench[:3]

    @property
    def worst_torque(self) -> np.ndarray | None:
        """(3,) torque part of ``worst_wrench`` (already divided by r), or None."""
        return None if self.worst_wrench is None else self.worst_wrench[3:]


def evaluate_wrenches(
    wrenches: ArrayLike, *, method: str = DEFAULT_QUALITY_METHOD, volume: bool = True
) -> QualityResult:
    """Force closure, epsilon, volume and worst-case wrench of a wrench set.

    ``wrenches`` is (k, 6) float ``[f, tau]``; returns a :class:`QualityResult`.
    ``method`` is "fast" or "exact" (see the module docstring; same results to its tolerances);
    ``volume=False`` computes epsilon alone (``volume`` NaN, ``equations`` None).
    Raises :class:`GraspInputError` on a bad shape, NaN or infinite values, or a bad method.
    """
    w = as_finite_array("wrenches", wrenches, (None, 6))
    return _evaluate(w.copy(), "no wrenches", validate.quality_method(method), bool(volume))


def evaluate_contacts(
    points: ArrayLike,
    normals: ArrayLike,
    friction: ArrayLike,
    *,
    torque_origin: ArrayLike = (0.0, 0.0, 0.0),
    max_radius: float | None = None,
    cone_edges: int = DEFAULT_CONE_EDGES,
    method: str = DEFAULT_QUALITY_METHOD,
    volume: bool = True,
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
    method, volume
      As for :func:`evaluate_wrenches`.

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
        wrenches_unchecked(p, edges, origin, validate.radius(max_radius)),
        "no contacts",
        validate.quality_method(method),
        bool(volume),
    )


def _evaluate(w, empty_reason, method=DEFAULT_QUALITY_METHOD, volume=True):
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
    s = float(np.sqrt(np.max(np.einsum("ij,ij->i", w, w))))
    tol = FORCE_CLOSURE_TOL * s
    result = None
    if method == "fast":
        v = w[_vertex_candidates(w)]
        if not volume and len(v) >= SEARCH_MIN_WRENCHES:
            result = _epsilon_alone(w, v, s, tol)
        if result is None:
            result = _fast(w, v, s, tol)
    return result if result is not None else _exact(w, tol)


def _vertex_candidates(w):
    """Indices of the wrenches that may be hull vertices (the others change no hull).

    Wrenches with the same force part (one contact's, or one patch's edge) differ only in the
    torque part; one that lies in the convex hull of the others' torque parts (a patch's inner
    point, a point on an edge between two others, a duplicate) is their convex combination.
    """
    _, group = np.unique(w[:, :3], axis=0, return_inverse=True)
    group = group.ravel()
    if group.max(initial=-1) + 1 == len(w):
        return np.arange(len(w))
    order = np.argsort(group, kind="stable")
    keep = []
    for idx in np.split(order, np.cumsum(np.bincount(group))[:-1]):
        if len(idx) > 1:
            t = w[idx, 3:] - w[idx, 3:].mean(axis=0)
            _, sv, vt = np.linalg.svd(t, full_matrices=False)
            rank = int(np.count_nonzero(sv > 1e-12 * max(float(sv[0]), 1e-300)))
            if rank == 0:
                idx = idx[:1]
            elif rank == 1:
                x = t @ vt[0]
                idx = idx[np.unique([np.argmin(x), np.argmax(x)])]
            elif len(idx) > rank + 1:
                try:
                    idx = idx[np.sort(ConvexHull(t @ vt[:rank].T).vertices)]
                except QhullError:
                    pass
        keep.append(idx)
    return np.sort(np.concatenate(keep))


def _exact(w, tol):
    """The reference: Qhull with QHULL_OPTIONS on the wrenches themselves."""
    try:
        hull = ConvexHull(w, qhull_options=QHULL_OPTIONS)
    except QhullError as exc:
        return _degenerate(w, f"Qhull failed: {str(exc).strip().splitlines()[0]}")
    eq = hull.equations
    eq.flags.writeable = False
    nearest = int(np.argmax(eq[:, 6]))
    margin = -float(eq[nearest, 6])
    if margin > tol:
        worst = margin * eq[nearest, :6]
        worst.flags.writeable = False
        return QualityResult(True, margin, float(hull.volume), worst, "", w, eq)
    if margin > -tol:
        why = f"origin on the hull boundary (margin {margin:.3g}, tolerance {tol:.3g})"
    else:
        why = f"origin outside the hull (by {-margin:.6g})"
    return QualityResult(False, 0.0, float(hull.volume), None, "not force closure: " + why, w, eq)


def _fast(w, v, s, tol):
    """The fast method with volume (module docstring) on the candidate vertices ``v`` of the
    wrenches ``w``; None when the exact one must decide."""
    hull = _perturbed_hull(v, s)
    if hull is None:
        return None
    delta = _delta(s)
    eq = hull.equations
    c = -eq[:, 6]
    margin = float(c.min())
    if abs(margin - tol) <= 4 * delta or abs(margin + tol) <= 4 * delta:
        return None  # too close to a force-closure threshold for the moved hull to decide
    volume = float(hull.volume)
    if not delta * float(hull.area) <= VOLUME_RTOL * volume:
        return None
    eq.flags.writeable = False
    if margin < -tol:
        why = f"origin outside the hull (by {-margin:.6g})"
        return QualityResult(False, 0.0, volume, None, "not force closure: " + why, w, eq, "fast")
    if margin < tol:
        why = f"origin on the hull boundary (margin {margin:.3g}, tolerance {tol:.3g})"
        return QualityResult(False, 0.0, volume, None, "not force closure: " + why, w, eq, "fast")
    found = _certify(v, hull.simplices, c, s, v)
    if found is None or not found[0] > tol + 4 * delta:
        return None
    epsilon, normal = found
    worst = epsilon * normal
    worst.flags.writeable = False
    return QualityResult(True, epsilon, volume, worst, "", w, eq, "fast")


def _epsilon_alone(wrenches, w, s, tol):
    """Expanding-polytope search for epsilon (module docstring) over the candidate vertices
    ``w`` of ``wrenches``; None when it cannot certify."""
    delta = _delta(s)
    directions = np.vstack([np.eye(6), -np.eye(6)])
    idx = np.unique(np.argmax(w @ directions.T, axis=0))
    ctol = CERTIFY_RTOL * s
    for _ in range(SEARCH_ROUNDS):
        if len(idx) > SEARCH_MAX_FRACTION * len(w) or len(idx) < 7:
            return None
        sub = w[idx]
        hull = _perturbed_hull(sub, s)
        if hull is None:
            return None
        eq = hull.equations
        c = -eq[:, 6]
        margin = float(c.min())
        if margin <= tol + 4 * delta:  # origin not clearly inside the subset's hull: look past it
            near = np.flatnonzero(c <= tol + 4 * delta)[:512]
        else:
            found = _certify(sub, hull.simplices, c, s, w)
            if found is not None:
                epsilon, normal = found
                if abs(epsilon - tol) <= 4 * delta:
                    return None
                if epsilon <= tol:
                    break
                worst = epsilon * normal
                worst.flags.writeable = False
                return QualityResult(True, epsilon, float("nan"), worst, "", wrenches, None, "fast")
            near = np.argsort(c)[: int(np.count_nonzero(c <= margin * (1 + SEARCH_BAND)))][:512]
        support = w @ eq[near, :6].T
        best = np.argmax(support, axis=0)
        height = support[best, np.arange(len(near))]
        if height.min() < 0.5 * tol:  # a direction with (almost) no wrench: not force closure
            why = (
                f"origin outside the hull or on its boundary (support {height.min():.3g} "
                f"along a facet normal, tolerance {tol:.3g})"
            )
            reason = "not force closure: " + why
            return QualityResult(False, 0.0, float("nan"), None, reason, wrenches, None, "fast")
        new = np.setdiff1d(best[height > c[near] + ctol], idx)
        if len(new) == 0:
            return None
        idx = np.union1d(idx, new)
    return None


def _delta(s):
    """Largest distance a wrench moves in the perturbed copy."""
    return float(np.sqrt(6.0)) * PERTURB_RTOL * s


def _perturbed_hull(w, s):
    """Qhull of w moved by at most PERTURB_RTOL * s per coordinate, or None.

    Tries ``Q0`` with the moves of PERTURB_SEED, then of PERTURB_SEED + 1 (a Qhull precision
    error without merging is rare and depends on the moves), then QHULL_OPTIONS.
    """
    for seed, options in ((0, "Q0"), (1, "Q0"), (0, QHULL_OPTIONS)):
        rng = np.random.default_rng(PERTURB_SEED + seed)
        moved = w + rng.uniform(-PERTURB_RTOL * s, PERTURB_RTOL * s, w.shape)
        try:
            return ConvexHull(moved, qhull_options=options)
        except QhullError:
            continue
    return None


def _certify(points, simplices, c, s, support):
    """Exact nearest-facet distance of hull(points) from its perturbed hull, or None.

    ``simplices`` (F, 6) index ``points`` and ``c`` (F,) are their moved hyperplanes' distances
    from the origin (all > delta). Returns ``(U, u)``: ``u`` a unit normal through 6 original
    points and ``U = max(support @ u)``, when ``U`` exceeds the certified lower bound on the
    distance from the origin to the boundary of hull(points) by at most CERTIFY_RTOL * s.
    """
    delta = _delta(s)
    ctol = CERTIFY_RTOL * s
    first = np.flatnonzero(c <= c.min() + 2 * delta)
    dist, normal, full = _affine_distance(points[simplices[first]], s)
    if not full.any():
        return None
    heights = (support @ normal[full].T).max(axis=0)
    j = int(np.argmin(heights))
    upper = float(heights[j])
    # Simplices whose moved distance cannot settle the bound alone: at most delta farther.
    need = np.flatnonzero(c - delta < upper - ctol)
    lower = float(dist[np.isin(first, need)].min(initial=np.inf))
    if len(need) > 4096 or lower < upper - ctol:
        return None  # too many to compute, or already the near ones leave a gap
    rest = np.setdiff1d(need, first)
    if len(rest):
        lower = min(lower, float(_affine_distance(points[simplices[rest]], s)[0].min()))
    if lower < upper - ctol:
        return None
    return upper, normal[full][j].copy()


def _affine_distance(v, s):
    """Distances origin -> affine hull of each (6, 6) vertex set of ``v`` (m, 6, 6).

    Returns ``(dist (m,), normal (m, 6), full (m,))``: ``normal`` the outward unit normal of the
    hyperplane through the 6 points, meaningful where ``full`` (affine rank 5).
    """
    d = v[:, 1:] - v[:, :1]
    _, sv, vt = np.linalg.svd(d)
    rank = np.count_nonzero(sv > RANK_RTOL * s * 1e-3, axis=1)
    basis = vt[:, :5] * (np.arange(5)[None, :] < rank[:, None])[:, :, None]
    v0 = v[:, 0]
    resid = v0 - np.einsum("mk,mkj->mj", np.einsum("mkj,mj->mk", basis, v0), basis)
    normal = vt[:, 5] * np.sign(np.einsum("mj,mj->m", vt[:, 5], v0))[:, None]
    return np.linalg.norm(resid, axis=1), normal, rank == 5


def _degenerate(w, reason):
    return QualityResult(False, 0.0, 0.0, None, "not force closure: " + reason, w, None)


def _rank(w):
    s = np.linalg.svd(w, compute_uv=False)
    return int(np.count_nonzero(s > RANK_RTOL * s[0])) if s[0] > 0 else 0
