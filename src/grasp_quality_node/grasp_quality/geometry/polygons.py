"""Small convex-geometry helpers for contact location (`contacts.py`).

Arrays are float numpy arrays in metres. A halfspace is a pair (normal (3,), offset) holding the
points ``p`` with ``p . normal <= offset``; several are given as normals (h, 3) and offsets (h,).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

_EMPTY = np.zeros((0, 3))


def unit(v: np.ndarray) -> np.ndarray:
    """Rows of `v` (..., 3) scaled to unit length (zero rows stay zero)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v, dtype=float), where=n > 0)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of (..., 3) arrays (broadcasting; faster than np.cross for small arrays)."""
    a, b = np.broadcast_arrays(a, b)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def plane_basis(normal: np.ndarray) -> np.ndarray:
    """(2, 3) orthonormal in-plane axes (u, v) with u x v = normal (unit (3,))."""
    n = np.asarray(normal, dtype=float)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = cross(n, a)
    u /= np.sqrt(u @ u)
    return np.array([u, cross(n, u)])


def clip_polygon(points: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """A convex polygon (k, 3), vertices in order, clipped to halfspaces: (k', 3), maybe empty.
    (Plain Python floats: the polygons are small and numpy's call overhead would dominate.)"""
    poly = np.asarray(points, dtype=float).tolist()
    for (nx, ny, nz), b in zip(
        np.asarray(normals, float).tolist(), np.asarray(offsets, float).tolist()
    ):
        d = [x * nx + y * ny + z * nz - b for x, y, z in poly]
        if max(d) <= 0.0:
            continue
        if min(d) > 0.0:
            return _EMPTY
        out = []
        k = len(poly)
        for i in range(k):
            j = (i + 1) % k
            if d[i] <= 0.0:
                out.append(poly[i])
            if (d[i] <= 0.0) != (d[j] <= 0.0):
                t = d[i] / (d[i] - d[j])
                p, q = poly[i], poly[j]
                out.append(
                    [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]), p[2] + t * (q[2] - p[2])]
                )
        poly = out
    return np.array(poly, dtype=float).reshape(-1, 3)


def clip_segments(
    p0: np.ndarray, p1: np.ndarray, normals: np.ndarray, offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Parameters of each segment p0 + t (p1 - p0) inside its own halfspaces, many at once.

    p0, p1 (n, 3); normals (n, k, 3), offsets (n, k): segment i is kept where
    ``normals[i] @ p - offsets[i] <= 0`` (a zero row is no constraint: padding).
    Returns (t0 (n,), t1 (n,), ok (n,)): 0 <= t0 <= t1 <= 1 where ok, i.e. where some part of
    the segment is inside.
    """
    d = p1 - p0
    a = np.einsum("nkj,nj->nk", normals, p0) - offsets  # a + t b <= 0
    b = np.einsum("nkj,nj->nk", normals, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -a / b
    t1 = np.min(np.where(b > 0, t, 1.0), axis=1, initial=1.0)
    t0 = np.max(np.where(b < 0, t, 0.0), axis=1, initial=0.0)
    ok = ~np.any((np.abs(b) < 1e-300) & (a > 0.0), axis=1) & (t0 <= t1)
    return t0, t1, ok


#: above this many points, Qhull picks the hull's candidates first
QHULL_PREFILTER = 32


def convex_hull_2d(xy: np.ndarray, eps: float) -> np.ndarray:
    """Indices of the convex hull of points (k, 2), counter-clockwise; points closer than `eps`
    to a hull edge or to another hull vertex are left out. One or two indices for a point or a
    segment. Many points (a finely tessellated face) go through Qhull first, so the cost is
    O(k log k), not O(k^2)."""
    xy = np.asarray(xy, dtype=float)
    if len(xy) > QHULL_PREFILTER:
        try:
            cand = np.sort(ConvexHull(xy).vertices)
        except QhullError:  # flat or coincident: the extremes along the spread
            centred = xy - xy.mean(0)
            axis = np.linalg.svd(centred, full_matrices=False)[2][0]
            t = centred @ axis
            cand = np.unique([int(np.argmin(t)), int(np.argmax(t))])
        return cand[_hull_sorted(xy[cand], eps)]
    return _hull_sorted(xy, eps)


def _hull_sorted(xy: np.ndarray, eps: float) -> np.ndarray:
    """`convex_hull_2d` by Andrew's monotone chain; x coordinates within eps of each other sort
    as equal (by y), so values that tie up to rounding keep the chain's order."""
    pts = np.asarray(xy, dtype=float).tolist()
    by_x = sorted(range(len(pts)), key=lambda i: pts[i][0])
    snapped, ref = {}, None
    for i in by_x:
        if ref is None or pts[i][0] - ref > eps:
            ref = pts[i][0]
        snapped[i] = ref
    order = sorted(range(len(pts)), key=lambda i: (snapped[i], pts[i][1]))
    close: dict[int, list[int]] = {}  # near-duplicate pairs (a k-d tree: k may be large)
    for a, b in cKDTree(np.asarray(xy, dtype=float).reshape(-1, 2)).query_pairs(eps):
        close.setdefault(a, []).append(b)
        close.setdefault(b, []).append(a)
    keep, kept = [], set()
    for i in order:  # drop near-duplicates of points already kept
        if not any(j in kept for j in close.get(i, ())):
            keep.append(i)
            kept.add(i)
    if len(keep) <= 2:
        return np.array(keep)

    def chain(idx):
        out = []
        for i in idx:
            bx, by = pts[i]
            while len(out) >= 2:
                (ox, oy), (ax, ay) = pts[out[-2]], pts[out[-1]]
                cross_ = (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)
                if cross_ > eps * ((bx - ox) ** 2 + (by - oy) ** 2) ** 0.5:
                    break
                out.pop()
            out.append(i)
        return out

    lower, upper = chain(keep), chain(keep[::-1])
    hull = lower[:-1] + upper[:-1]
    return np.array(hull if len(hull) >= 2 else keep[:1] + keep[-1:])


def width_and_axis(xy: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Minimum width of a convex polygon (k, 2) (CCW, k >= 2), its long axis (2,) unit, and the
    extents (lo, hi) of the vertices along the axis and (lo, hi) across it."""
    best = None
    for i in range(len(xy)):
        e = xy[(i + 1) % len(xy)] - xy[i]
        if not e.any():
            continue
        e = e / np.hypot(e[0], e[1])
        along, across = xy @ e, xy @ np.array([-e[1], e[0]])
        w = across.max() - across.min()
        if best is None or w < best[0] - 1e-15:
            best = (w, e, (along.min(), along.max()), (across.min(), across.max()))
    return best


def closest_on_segments(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Closest points to points p (..., 3) on segments a-b (n, 3) each: (..., n, 3)."""
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    t = np.einsum("...ij,ij->...i", p[..., None, :] - a, d)
    t = np.clip(np.divide(t, dd, out=np.zeros_like(t), where=dd > 0), 0.0, 1.0)
    return a + t[..., None] * d


def closest_on_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Closest points to p (3,) on triangles (a, b, c) (n, 3) each: (n, 3)."""
    n = cross(b - a, c - a)
    nn = np.einsum("ij,ij->i", n, n)
    h = np.divide(np.einsum("ij,ij->i", p - a, n), nn, out=np.zeros(len(a)), where=nn > 0)
    q = p - h[:, None] * n
    inside = nn > 0
    for s, e in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", cross(e - s, q - s), n) >= 0.0
    edges = np.stack([closest_on_segments(p, s, e) for s, e in ((a, b), (b, c), (c, a))], 1)
    diff = edges - p
    k = np.argmin(np.einsum("ijk,ijk->ij", diff, diff), axis=1)
    return np.where(inside[:, None], q, edges[np.arange(len(a)), k])


def closest_on_triangles_many(
    p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
) -> np.ndarray:
    """Closest points to each of the points p (n, 3) on each triangle (a, b, c) (m, 3) each:
    (n, m, 3) (Ericson, Real-Time Collision Detection 5.1.5; triangles of non-zero area)."""
    ab, ac, bc = b - a, c - a, c - b
    ap = p[:, None, :] - a[None]
    bp = p[:, None, :] - b[None]
    cp = p[:, None, :] - c[None]

    def dot(x, y):
        return np.einsum("nmk,mk->nm", x, y)

    d1, d2, d3, d4, d5, d6 = (
        dot(ap, ab),
        dot(ap, ac),
        dot(bp, ab),
        dot(bp, ac),
        dot(cp, ab),
        dot(cp, ac),
    )
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        den = va + vb + vc
        v, w = vb / den, vc / den
        out = a[None] + v[..., None] * ab[None] + w[..., None] * ac[None]
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        t_ac = d2 / (d2 - d6)
        t_ab = d1 / (d1 - d3)
    # regions, lowest priority first (each later one overrides): edges, then vertices
    cases = [
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b[None] + t_bc[..., None] * bc[None]),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a[None] + t_ac[..., None] * ac[None]),
        ((d6 >= 0) & (d5 <= d6), np.broadcast_to(c[None], out.shape)),
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a[None] + t_ab[..., None] * ab[None]),
        ((d3 >= 0) & (d4 <= d3), np.broadcast_to(b[None], out.shape)),
        ((d1 <= 0) & (d2 <= 0), np.broadcast_to(a[None], out.shape)),
    ]
    for cond, q in cases:
        out = np.where(cond[..., None], q, out)
    return out


def distance_to_patch(p: np.ndarray, vertices: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Distances from points p (n, 3) to a patch: a point, a segment or a convex polygon (k, 3)
    in order in the plane with `normal` (3,): (n,)."""
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    v = np.asarray(vertices, dtype=float)
    if len(v) == 1:
        return np.linalg.norm(p - v[0], axis=1)
    w = v[np.r_[1 : len(v), 0]]
    diff = closest_on_segments(p, v, w) - p[:, None, :]
    d = np.sqrt(np.min(np.einsum("nkj,nkj->nk", diff, diff), axis=1))
    if len(v) >= 3:
        side = cross(w - v, p[:, None, :] - v) @ normal  # (n, k)
        inside = np.all(side >= 0, axis=1) | np.all(side <= 0, axis=1)
        d = np.where(inside, np.minimum(d, np.abs((p - v[0]) @ normal)), d)
    return d


def winding_numbers(points: np.ndarray, tri: np.ndarray, chunk: int = 16) -> np.ndarray:
    """(n,) generalised winding numbers of points (n, 3) about the closed triangle surface
    `tri` (T, 3, 3): the triangles' signed solid angles summed over 4 pi (Van Oosterom and
    Strackee 1983). 1 inside an outward-wound closed surface, 0 outside, -1 inside an inward-
    wound one, 1/2 on it. Cost O(n T), `chunk` points at a time."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    out = np.zeros(len(points))
    for s in range(0, len(points), chunk):
        r = tri[None, :, :, :] - points[s : s + chunk, None, None, :]  # (c, T, 3, 3)
        a, b, c = r[..., 0, :], r[..., 1, :], r[..., 2, :]
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        num = np.einsum("ctk,ctk->ct", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ctk,ctk->ct", a, b) * lc
            + np.einsum("ctk,ctk->ct", a, c) * lb
            + np.einsum("ctk,ctk->ct", b, c) * la
        )
        out[s : s + chunk] = 2.0 * np.arctan2(num, den).sum(axis=1) / (4.0 * np.pi)
    return out
