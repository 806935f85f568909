"""The L-infinity grasp wrench space: every contact's normal force at most 1 (not their sum).

The space is the Minkowski sum ``K = P_1 + ... + P_n`` of the contacts' cones, each
``P_i = conv(0, w_i1, ..., w_ig)`` (its edge wrenches and the origin). GraspIt builds it by brute
force (all ``(g + 1)^n`` edge sums) and refuses beyond about 10 contacts. Here:

* **Exact sum** while small: the sum is built contact by contact, pruned to its hull's vertices
  after each one (a vertex of a Minkowski sum is a sum of vertices), as long as the next step's
  candidate sums stay within LINF_EXACT_CANDIDATES; epsilon and volume come from the final hull.
  In 6-D the vertex count still grows fast (a paper grasp: 9, 63, 272, 882, 5352 vertices after 1
  to 5 of its 17 point contacts; hulling the 5778 candidates of a 4th contact takes about 6 s),
  so in practice the exact route covers 3 contacts x 8 edges and larger grasps take the next two.
* **epsilon_linf by support-function refinement** (the expanding-polytope idea of collision
  detection): the support function of the sum is cheap, ``h(u) = sum_i max(0, max_j w_ij . u)``.
  Start from the hull of the support points along the 12 axis directions +-e_k (inside K, and
  with far fewer points than the L1 hull: rounds re-hull fewer points; the L1 hull's vertices
  are added when those 12 do not hold the origin strictly inside); each round queries ``h``
  along the normals of up to ROUND_BATCH facets nearest the origin, no two nearly parallel,
  adds the support points (vertices of K) beyond them, and hulls again (not with Qhull's
  incremental mode: after a precision error in an addition it ends the whole process, exit
  code 7, seen on a paper grasp). The nearest facet distance is a lower bound of epsilon (the
  polytope lies inside K) and the smallest ``h(u)`` seen over unit ``u`` an upper bound; it
  stops when they agree to LINF_EPSILON_RTOL.
* **volume_linf estimated** by the radial function, ``vol = (1/6) integral of rho(u)^6`` over unit
  directions, as a ratio to an exactly hulled inner polytope P (inside K):
  ``vol(K) ~ vol(P) * sum rho_K^6 / sum rho_P^6`` over LINF_VOLUME_DIRECTIONS fixed (seeded,
  antithetic) directions, ``rho_K`` from a linear program, ``rho_P`` from P's facets. The
  ratio's variance is what matters, so (a) the space is first whitened by a linear map
  (LINF_WHITEN_ROUNDS times: the covariance of support points becomes the identity; volumes
  scale by the map's determinant), since the paper's grasps give very elongated spaces, and (b)
  P = conv(0, all edge wrenches, support points along LINF_INNER_DIRECTIONS directions), much
  closer to K than conv(0, edges) alone, and (c) both radial functions are taken about the mean
  of P's vertices, not the origin (a vertex of every cone, often near K's boundary). Since
  ``rho_K >= rho_P`` in every direction the estimate is never below vol(P) >=
  vol(conv(0, edges)) >= volume_l1: vol(P) is an exact lower bound. The result carries the
  estimate's relative standard error (delta method over the
  antithetic pairs) and that lower bound; the note gives both.

Input: (n, g, 6) wrench groups (``contact_models.contact_wrench_groups``). Units as the L1 space's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import sparse
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

from grasp_quality.defaults import (
    LINF_EPSILON_RTOL,
    LINF_EXACT_CANDIDATES,
    LINF_INNER_DIRECTIONS,
    LINF_MAX_ROUNDS,
    LINF_VOLUME_DIRECTIONS,
    LINF_VOLUME_SEED,
    LINF_WHITEN_DIRECTIONS,
    LINF_WHITEN_ROUNDS,
)
from grasp_quality.validate import as_finite_array
from grasp_quality.wrench_space.quality import FORCE_CLOSURE_TOL, RANK_RTOL

#: epsilon_linf refinement: bounds closer than this fraction of the space's scale (the largest
#: sum of |w| over the contacts) count as equal whatever epsilon is (Qhull's rounding, with room)
LINF_ROUNDING = 1e-14

#: Facets whose support is queried per refinement round: the nearest ones below the upper bound,
#: skipping a facet whose normal is within ROUND_MAX_COS (cosine) of one already picked (the
#: support points of near-parallel facets are mostly the same region's; measured on the
#: benchmark's and the paper's grasps, about 1.5 x fewer seconds than the 4 or 8 nearest).
ROUND_BATCH = 8
ROUND_MAX_COS = 0.99
#: Candidates (nearest facets) scanned for that pick per round.
ROUND_SCAN = 400
#: Directions per stacked radial linear program (radial_lps).
RADIAL_CHUNK = 64


@dataclass(frozen=True)
class LinfResult:
    """epsilon (wrench units, 0 unless force closure), volume (6-D), whether the volume is exact,
    a note on how they were computed, and for an estimated volume its relative standard error
    and an exact lower bound (for an exact one: 0.0 and the volume itself)."""

    epsilon: float
    volume: float
    exact: bool
    note: str
    volume_relative_error: float = 0.0
    volume_lower: float = 0.0


def _hull(points):
    return ConvexHull(points, qhull_options="Qx Q12" if points.shape[1] > 4 else "Q12")


def hull_vertices(points: np.ndarray) -> np.ndarray:
    """The rows of (k, d) `points` that are vertices of their convex hull, in the points' own
    affine span (any dimension, a point or a segment included)."""
    c = points.mean(axis=0)
    _, s, vt = np.linalg.svd(points - c, full_matrices=False)
    if len(s) == 0 or s[0] <= 0:
        return points[:1]
    r = int(np.count_nonzero(s > RANK_RTOL * s[0]))
    y = (points - c) @ vt[:r].T
    if r == 1:
        return points[[int(np.argmin(y[:, 0])), int(np.argmax(y[:, 0]))]]
    return points[_hull(y).vertices]


def minkowski_vertices(
    groups: np.ndarray, limit: int | None = LINF_EXACT_CANDIDATES
) -> np.ndarray | None:
    """Vertices (k, 6) of the sum of the cones conv(0, group rows), or None when a step would
    hull more than `limit` candidate sums (None: no limit)."""
    s = np.zeros((1, groups.shape[2]))
    for g in groups:
        cone = np.vstack([np.zeros((1, g.shape[1])), g])
        if limit is not None and len(s) * len(cone) > limit:
            return None
        s = hull_vertices((s[:, None, :] + cone[None]).reshape(-1, g.shape[1]))
    return s


def support(groups: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Support function of the cone sum along (b, 6) `directions`: values (b,) and support
    points (b, 6) (each contact adds its best edge, or nothing when every edge points away)."""
    s = np.einsum("nmk,bk->bnm", groups, directions)
    j = np.argmax(s, axis=2)
    best = np.take_along_axis(s, j[..., None], axis=2)[..., 0]
    use = best > 0
    h = np.where(use, best, 0.0).sum(axis=1)
    chosen = groups[np.arange(groups.shape[0])[None, :], j]  # (b, n, 6)
    return h, np.einsum("bn,bnk->bk", use, chosen)


def epsilon_start(groups: np.ndarray, l1_vertices: np.ndarray | None = None) -> np.ndarray:
    """Start points (k, 6) for linf_epsilon: the support points of the sum along +-e_k, plus
    `l1_vertices` (points of the sum holding the origin inside their hull, e.g. the L1 hull's
    vertices of a force-closure grasp) when those 12 do not hold the origin strictly inside."""
    _, pts = support(groups, np.vstack([np.eye(6), -np.eye(6)]))
    pts = np.unique(pts, axis=0)
    tol = FORCE_CLOSURE_TOL * max(1.0, float(np.abs(groups).sum(axis=(0, 1)).max()))
    try:
        inside = len(pts) > 6 and -float(_hull(pts).equations[:, 6].max()) > tol
    except QhullError:
        inside = False
    if inside or l1_vertices is None:
        return pts
    return np.vstack([pts, l1_vertices])


def _diverse(normals, candidates, batch, max_cos):
    """Up to `batch` of `candidates` (indices into (F, 6) unit `normals`, nearest first), each
    with a cosine below `max_cos` to every one picked before it."""
    chosen: list[int] = []
    for f in candidates:
        if not chosen or float((normals[chosen] @ normals[f]).max()) < max_cos:
            chosen.append(int(f))
            if len(chosen) >= batch:
                break
    return np.array(chosen, dtype=int)


def linf_epsilon(
    groups: np.ndarray,
    start: np.ndarray,
    batch: int = ROUND_BATCH,
    max_cos: float = ROUND_MAX_COS,
) -> tuple[float, float, int, bool]:
    """(lower, upper, rounds, converged): bounds on the distance from the origin to the
    boundary of the cone sum, refined from the hull of `start` (points of the sum with the
    origin strictly inside their hull, e.g. all edge wrenches of a force-closure grasp),
    querying up to `batch` facets per round, no two with a cosine of `max_cos` or more (above 1:
    the `batch` nearest, the former rule, kept for bench_measures)."""
    pts = start
    upper, rounds = np.inf, 0
    scale = max(1.0, float(np.abs(groups).sum(axis=(0, 1)).max()))
    while True:
        hull = _hull(pts)
        pts = pts[hull.vertices]
        d = -hull.equations[:, 6]
        order = np.argsort(d)
        lower = float(d[order[0]])
        pick = _diverse(hull.equations[:, :6], order[d[order] < upper][:ROUND_SCAN], batch, max_cos)
        h, points = support(groups, hull.equations[pick, :6])
        upper = min(upper, float(h.min()) if len(h) else upper)
        # relative to epsilon itself, above the hull's rounding (LINF_ROUNDING of the scale)
        tol = max(LINF_EPSILON_RTOL * max(lower, 0.0), LINF_ROUNDING * scale)
        converged = upper - lower <= tol
        beyond = h - d[pick] > tol
        if converged or rounds >= LINF_MAX_ROUNDS or not beyond.any():  # (nothing to add: stop)
            return lower, upper, rounds, converged
        pts = np.vstack([pts, np.unique(points[beyond], axis=0)])
        rounds += 1


def radial_lp(groups: np.ndarray, u: np.ndarray) -> float:
    """rho(u) = max t with t u in the cone sum (a linear program over the edge weights)."""
    return float(radial_lps(groups, np.asarray(u, dtype=float)[None, :])[0])


def radial_lps(
    groups: np.ndarray,
    directions: np.ndarray,
    chunk: int = RADIAL_CHUNK,
    center: np.ndarray | None = None,
) -> np.ndarray:
    """rho(u) = max t with center + t u in the sum (center: a (6,) point of it, the origin by
    default) for each row of (b, 6) `directions`, `chunk` directions per linear program: the
    programs of different directions share no variable, so one HiGHS call solves a block
    diagonal stack of them (its optimum is every block's optimum; it saves the per-call
    set-up, which dominates these small programs). Returns (b,), 0 where a program fails."""
    n, g, _ = groups.shape
    k = n * g + 1  # edge weights and t, per direction
    eq_block = sparse.csr_matrix(np.hstack([groups.reshape(-1, 6).T, np.zeros((6, 1))]))
    ub_block = sparse.csr_matrix(np.hstack([np.kron(np.eye(n), np.ones((1, g))), np.zeros((n, 1))]))
    c = np.zeros(6) if center is None else np.asarray(center, dtype=float)
    out = np.zeros(len(directions))
    for s in range(0, len(directions), chunk):
        u = directions[s : s + chunk]
        b = len(u)
        # -u t in each block's last column
        t_col = sparse.csr_matrix(
            (-u.reshape(-1), (np.arange(6 * b), np.repeat(np.arange(b) * k + k - 1, 6))),
            shape=(6 * b, b * k),
        )
        a_eq = sparse.block_diag([eq_block] * b, format="csr") + t_col
        a_ub = sparse.block_diag([ub_block] * b, format="csr")
        cost = np.zeros(b * k)
        cost[k - 1 :: k] = -1.0
        res = linprog(
            cost,
            A_ub=a_ub,
            b_ub=np.ones(b * n),
            A_eq=a_eq,
            b_eq=np.tile(c, b),
            bounds=(0, None),
            method="highs",
        )
        if res.status == 0:
            out[s : s + b] = res.x[k - 1 :: k]
        else:  # one failing block fails the stack: solve its directions one by one
            for i, x in enumerate(u):
                out[s + i] = radial_lps(groups, x[None, :], 1, c)[0] if b > 1 else 0.0
    return out


def volume_directions(
    count: int = LINF_VOLUME_DIRECTIONS, seed: int = LINF_VOLUME_SEED
) -> np.ndarray:
    """(count, 6) unit directions, seeded, in antithetic pairs (u, -u)."""
    half = np.random.default_rng(seed).normal(size=((count + 1) // 2, 6))
    half /= np.linalg.norm(half, axis=1)[:, None]
    return np.vstack([half, -half])[:count]


def whitening(
    groups: np.ndarray,
    rounds: int = LINF_WHITEN_ROUNDS,
    count: int = LINF_WHITEN_DIRECTIONS,
    seed: int = LINF_VOLUME_SEED,
) -> np.ndarray:
    """(6, 6) linear map M making the sum of the cones of (n, g, 6) `groups` roughly isotropic:
    each round, the covariance of the support points along `count` seeded directions (with the
    edge wrenches) becomes the identity. The sum of the mapped groups is M K, of volume
    |det M| vol(K). The identity when rounds is 0 (or the points are flat)."""
    m = np.eye(6)
    g = groups
    for k in range(rounds):
        _, sp = support(g, volume_directions(count, seed + 1 + k))
        val, vec = np.linalg.eigh(np.cov(np.vstack([sp, g.reshape(-1, 6)]).T))
        if val[0] <= RANK_RTOL * val[-1]:
            break
        step = (vec / np.sqrt(val)) @ vec.T
        g = g @ step.T
        m = step @ m
    return m


def linf_volume_estimate(
    groups: np.ndarray,
    directions: np.ndarray | None = None,
    chunk: int = RADIAL_CHUNK,
    whiten: int = LINF_WHITEN_ROUNDS,
    inner: int = LINF_INNER_DIRECTIONS,
    center: bool = True,
) -> tuple[float, float, float]:
    """(estimate, relative standard error, exact lower bound vol(P)) of the cone sum's volume
    (full rank assumed). `whiten` rounds of whitening; P = conv(0, all edge wrenches, the
    support points along `inner` seeded directions); radial functions about the mean of P's
    vertices (`center`) or the origin; `chunk` directions per stacked radial program.
    whiten=0, inner=0, center=False is the former estimator (P = conv(0, edges), no map, about
    the origin), kept for bench_measures and the tests."""
    u = volume_directions() if directions is None else directions
    m = whitening(groups, whiten)
    det = abs(float(np.linalg.det(m)))
    g = groups @ m.T
    pts = [np.zeros((1, 6)), g.reshape(-1, 6)]
    if inner:
        pts.append(
            np.unique(support(g, volume_directions(inner, LINF_VOLUME_SEED + 100))[1], axis=0)
        )
    p = _hull(np.vstack(pts))
    # radial functions about a point well inside (the mean of P's vertices), not the origin:
    # the origin is a vertex of every cone, so often near the sum's boundary (on it when the
    # grasp is not force closure), where rho^6 varies wildly between directions.
    c = p.points[p.vertices].mean(axis=0) if center else np.zeros(6)
    eq = p.equations
    dots = u @ eq[:, :6].T  # (N, F)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(dots > 0, -(eq[:, 6] + eq[:, :6] @ c)[None, :] / dots, np.inf)
    rho_p = np.clip(ratio.min(axis=1), 0.0, None)
    rho_k = radial_lps(g, u, chunk, c)
    rho_k = np.maximum(rho_k, rho_p)  # K contains P: only LP round-off could say otherwise
    x, y = rho_k**6, rho_p**6
    r = x.sum() / y.sum()
    # delta-method standard error of a ratio estimator, over antithetic pairs
    half = len(u) // 2
    xp, yp = x[:half] + x[half : 2 * half], y[:half] + y[half : 2 * half]
    resid = xp - r * yp
    se = float(np.sqrt(resid.var(ddof=1) / half) / yp.mean()) if half > 1 else float("nan")
    lower = float(p.volume) / det
    return lower * r, se / r if r > 0 else float("nan"), lower


def _closure(given: bool | None, w: np.ndarray, tol: float, hull: ConvexHull | None = None):
    """Force closure: `given` (the L1 verdict), else the origin more than `tol` inside the hull
    of the edge wrenches `w` (k, 6)."""
    if given is not None:
        return bool(given)
    try:
        hull = hull if hull is not None else _hull(w)
    except QhullError:
        return False
    return -float(hull.equations[:, 6].max()) > tol


def linf_quality(
    groups: ArrayLike, volume: bool = True, force_closure: bool | None = None
) -> LinfResult:
    """epsilon and volume of the L-infinity wrench space of (n, g, 6) wrench groups. With
    `volume` False a volume that would be estimated is not (0.0, and the note says so): the
    estimate's linear programs cost more than epsilon on small grasps.

    Force closure is one property of both spaces (the origin strictly inside the hull of the
    edge wrenches; the L1 space lies inside this one, so epsilon_linf >= epsilon_l1):
    `force_closure` is the L1 evaluation's verdict, and None decides it here by the same rule
    (FORCE_CLOSURE_TOL times the largest edge wrench norm)."""
    groups = as_finite_array("wrench groups", groups, (None, None, 6))
    n, g, _ = groups.shape
    w = groups.reshape(-1, 6)
    if n == 0 or g == 0:
        return LinfResult(0.0, 0.0, True, "no contacts")
    sv = np.linalg.svd(w, compute_uv=False)
    rank = int(np.count_nonzero(sv > RANK_RTOL * sv[0])) if sv[0] > 0 else 0
    if rank < 6:
        return LinfResult(0.0, 0.0, True, f"wrench matrix has rank {rank} < 6: flat space")
    tol = FORCE_CLOSURE_TOL * float(np.sqrt(np.einsum("ij,ij->i", w, w).max()))
    vertices = minkowski_vertices(groups)
    if vertices is not None:
        try:
            hull = _hull(vertices)
        except QhullError as exc:
            return LinfResult(0.0, 0.0, True, f"Qhull failed: {str(exc).splitlines()[0]}")
        margin = -float(hull.equations[:, 6].max())
        closure = _closure(force_closure, w, tol)
        eps = max(margin, 0.0) if closure else 0.0
        vol = float(hull.volume)
        note = f"exact Minkowski sum ({len(vertices)} vertices)"
        return LinfResult(eps, vol, True, note, 0.0, vol)
    try:
        start = _hull(w)
    except QhullError:
        start = None
    closure = start is not None and _closure(force_closure, w, tol, start)
    if volume:
        volume, rel, vol_lower = linf_volume_estimate(groups)
        vol_note = (
            f"volume estimated from {LINF_VOLUME_DIRECTIONS} directions: relative standard "
            f"error {rel:.1%}, exact lower bound {vol_lower:.6g}"
        )
    else:
        volume, rel, vol_lower, vol_note = 0.0, 0.0, 0.0, "volume not asked"
    if not closure:
        return LinfResult(0.0, volume, False, "not force closure; " + vol_note, rel, vol_lower)
    lower, upper, rounds, converged = linf_epsilon(groups, epsilon_start(groups, w[start.vertices]))
    how = (
        f"epsilon by support refinement ({rounds} rounds)"
        if converged
        else f"epsilon between {lower:.6g} and {upper:.6g} after {rounds} rounds (lower given)"
    )
    return LinfResult(max(lower, 0.0), volume, False, how + "; " + vol_note, rel, vol_lower)


__all__ = [
    "LinfResult",
    "linf_quality",
    "linf_epsilon",
    "epsilon_start",
    "linf_volume_estimate",
    "whitening",
    "minkowski_vertices",
    "support",
    "hull_vertices",
    "radial_lp",
    "radial_lps",
]
