"""Contact regions on smooth (tessellated) surfaces, independent of the tessellation.

The feature pairs of `patches.py` are exact on a polyhedron: every object facet the link touches
gives its own patch. On a finely tessellated curved surface (a sphere of 20,000 triangles, a
scanned object) that is dozens of points and lines for what is physically one contact. This
module turns the findings of one link that lie on one smooth part of the object into one region:

1. Smooth regions (`geometry.features.smooth_surface`): facets joined across edges whose
   dihedral angle is at most `smooth_angle` (default `DEFAULT_SMOOTH_ANGLE`). A finding whose
   points all touch facets of one smooth region is smooth-eligible; one on a sharp edge or corner
   (facets of two regions: a box's edge, every edge of the paper's handset) stays as it is.
2. Eligible findings (patches, and dropped "no tangent plane" contacts: on a smooth surface the
   tangent plane exists) of the same smooth region whose facets are the same or adjacent are one
   group (connectivity through the object surface), and so are findings joined through the
   link's tolerance band (`patches._Context._band_parts`: a very fine mesh's rounding leaves
   sparse sharp edges, each a finding apart from the others).
3. Each point of a group gets the surface normal of the smooth surface there (barycentric
   interpolation of crease-aware corner normals). A group of patches on triangles whose corner
   normals all lie within `FLAT_TURNING` of their mean (the smooth surface is one plane there)
   is flat: its patches are kept exactly as found (so a flat face, at any
   tessellation, gives the polygon of the feature pairs, and the polyhedral handset is
   unchanged). A flat face between tangent fillets (`SmoothSurface.facet_flat`: its corners
   keep its own normal) keeps its patches as found, with the fillets' findings next to it
   (`patches.py`).
4. A curved group is one region. Its points are projected on the tangent plane of its mean normal;
   their convex hull gives the outline, with a long axis and a width. Along each of the two axes
   the surfaces conform when the normal turns over the region's extent by at most
   `FLAT_TURNING`, or when the object surface's sagitta over the extent exceeds
   `CONFORM_SAGITTA` tolerances (the link follows the curvature, as a finger inside a mug may).
   Otherwise the extent is an artefact of the contact tolerance (a flat pad on a radius R
   touches a band of width 2 sqrt(2 R tol), sagitta tol; a convex link on a convex object less)
   and the region collapses along that axis (where to: see below): a sphere gives a POINT, a
   cylinder a LINE along its axis. The turning along an axis is the smaller of two estimates.
   (a) The least-squares slope of the interpolated normal's component along the axis, times
   the extent (a scanned surface's noise averages out; exact between vertices that lie on the
   smooth surface, as on a coarse sphere). (b) The normal curvature along the axis, from the mesh's
   bent edges in a ball about the region (`SmoothSurface.bending`, the normal-cycle estimate),
   times the extent; the ball reaches one mesh edge past the region on every side, so the mesh's
   bends at the region's border count (a pad on a UV sphere touches one flat strip of quads,
   bent at its border) and bends farther away do not. (a) alone is wrong inside long triangles
   whose corners are shared with a differently bent part: on a capsule's side the corner normals
   lean towards the caps, so the straight side would seem to turn and a pad's LINE would
   collapse to a POINT; the side's edges all run along its axis, and (b) sees that it does not
   bend along it. (b) needs the smooth region (`region` >= 0). A PLANE outline is simplified to
   at most `max_vertices` vertices (dropping the vertex whose removal loses least area: the
   polygon stays inside the hull, so the wrenches are a subset and epsilon a lower bound).
   On a convex surface (the sign of the interpolated normal's slope along the axis) only
   flatness conforms: a convex link cannot stay within tol of a convex smooth surface over a
   sagitta of more than tol (a coarse polyhedron's facet only seems to let it). Where the
   link is known (`nearest`), a region that collapses to a POINT is not placed at the band's
   middle (clipped by the link's own edge, that moves with where in (0, tol] the finger
   stopped) but where the link touches the surface osculating the object about the region
   (exactly on a sphere; on an anisotropic surface along the ray from its centre of mean
   curvature, a fraction of a millimetre from the true touching point):
   the sphere least-squares from the corners and corner normals in a ball about it
   (v = c + R n) where the corners miss it by at most SPHERE_RESIDUAL of R, else the quadric
   height over the tangent plane where it is doubly convex (an irregular mesh of a sphere, an
   ellipsoid), with its normal (`_osculating_point`: the point within the mesh's sagitta plus
   2 tol of the mesh, its normal within FIT_NORMAL_ANGLE of the smooth normal). Elsewhere (a
   cylinder's or capsule's side, a concave or saddle surface) and for a LINE's ends, the
   middle of the band stays.
5. Every vertex of a region lies on the object surface (a collapsed POINT on the fitted
   osculating surface, within the mesh's sagitta plus 2 tol of it) and carries its own surface
   normal (`ContactPatch.normals`): a curved region keeps its spread of normals.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from grasp_quality.geometry.features import MeshFeatures, SmoothSurface, curvature_along
from grasp_quality.geometry.polygons import (
    closest_on_triangles_many,
    plane_basis,
    unit,
    width_and_axis,
)

#: along an axis over which the normal turns by at most this (rad), the surface is flat (and a
#: group on triangles whose corner normals are all within it of their mean is flat)
FLAT_TURNING = math.radians(0.1)
#: along an axis where the object surface's sagitta over the region exceeds this many contact
#: tolerances, the link follows the curvature (the region is not the tolerance band alone)
CONFORM_SAGITTA = 2.0
#: a LINE at most this many tolerances long is a POINT (its ends are within the contact band;
#: patches.py takes it from here)
MIN_LINE_TOLERANCES = 2.0
#: the osculating sphere of a collapsed region is trusted when its corners' rms miss is at
#: most SPHERE_RESIDUAL of its radius; else the osculating quadric when its corners' rms miss
#: is at most FIT_RESIDUAL of the fit's ball radius and its smaller principal curvature at
#: least FIT_MIN_CURVATURE_RATIO of the larger (doubly convex: else the band's middle is kept,
#: as on a cylinder's or capsule's side); either only when its normal at the contact is within
#: FIT_NORMAL_ANGLE (rad) of the smooth surface's
SPHERE_RESIDUAL = 0.01
FIT_RESIDUAL = 0.01
FIT_MIN_CURVATURE_RATIO = 0.1
FIT_NORMAL_ANGLE = math.radians(5.0)


class SurfaceQuery:
    """Closest points and smooth normals on the object triangles near a set of points (the
    candidates: triangles whose bounding boxes come within `reach` of the points' box). Queries
    are memoised; `batch` answers many points in one vectorised pass."""

    #: points per vectorised pass (bounds the (points, triangles, 3) temporaries)
    CHUNK = 64

    def __init__(self, obj: MeshFeatures, surf: SmoothSurface, points: np.ndarray, reach: float):
        lo, hi = points.min(0) - reach, points.max(0) + reach
        self.obj, self.surf, self.reach = obj, surf, reach
        self.cand = obj.tri_index.overlapping(lo, hi)
        self._memo: dict[tuple, tuple] = {}

    def _pool(self, region: int) -> np.ndarray:
        if region >= 0:
            own = self.cand[self.surf.tri_region[self.cand] == region]
            if len(own):
                return own
        return self.cand

    def batch(self, points: np.ndarray, region: int = -1) -> None:
        """Answer `closest` for every point of (n, 3) at once."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        todo = [p for p in pts if (p.tobytes(), region) not in self._memo]
        if region >= 0:  # a point whose closest triangle is in the region: the same answer
            rest = []
            for p in todo:
                hit = self._memo.get((p.tobytes(), -1))
                if hit is not None and self.surf.tri_region[hit[1]] == region:
                    self._memo[(p.tobytes(), region)] = hit
                else:
                    rest.append(p)
            todo = rest
        if not todo:
            return
        pool = self._pool(region)
        lo, hi = self.obj.tri_lo[pool], self.obj.tri_hi[pool]
        P = np.unique(np.array(todo), axis=0)  # sorted: chunks are compact in space
        for s in range(0, len(P), self.CHUNK):
            chunk = P[s : s + self.CHUNK]
            a, b = chunk.min(0) - self.reach, chunk.max(0) + self.reach
            local = pool[np.all(lo <= b, 1) & np.all(hi >= a, 1)]
            q, k, d = self._nearest(chunk, local if len(local) else pool)
            far = d[np.arange(len(chunk)), k] > self.reach
            for i, p in enumerate(chunk):
                if far[i]:  # the box was not enough: every candidate
                    q1, k1, d1 = self._nearest(p[None], pool)
                    self._memo[(p.tobytes(), region)] = (
                        q1[0, k1[0]],
                        int(pool[k1[0]]),
                        pool,
                        d1[0],
                    )
                else:
                    tris = local if len(local) else pool
                    self._memo[(p.tobytes(), region)] = (q[i, k[i]], int(tris[k[i]]), tris, d[i])

    def _nearest(self, points: np.ndarray, tris: np.ndarray):
        t = self.obj.tri[tris]
        q = closest_on_triangles_many(points, t[:, 0], t[:, 1], t[:, 2])
        d = np.linalg.norm(q - points[:, None, :], axis=2)
        return q, np.argmin(d, axis=1), d

    def closest(
        self, p: np.ndarray, region: int = -1
    ) -> tuple[np.ndarray, int, np.ndarray, np.ndarray]:
        """(closest point (3,), its triangle, the triangles looked at (c,), their distances
        (c,)), on the triangles of smooth region `region` only when it is >= 0."""
        p = np.asarray(p, dtype=float).reshape(3)
        key = (p.tobytes(), region)
        if key not in self._memo:
            self.batch(p[None], region)
        return self._memo[key]

    def touched(self, p: np.ndarray, eps: float) -> np.ndarray:
        """Object triangles within eps of p (at least the closest one)."""
        _, k, tris, d = self.closest(p)
        near = tris[d <= max(eps, d.min() + 1e-12)]
        return near if len(near) else np.array([k])

    def project_many(self, points: np.ndarray, region: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """(points on the surface (n, 3), inward unit normals (n, 3)) nearest to points (n, 3)
        (on smooth region `region` when >= 0: a region's normals never come from across a sharp
        edge)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        self.batch(pts, region)
        rec = [self._memo[(p.tobytes(), region)] for p in pts]
        q = np.array([r[0] for r in rec]).reshape(-1, 3)
        k = np.array([r[1] for r in rec], dtype=np.int64)
        return q, -self.surf.normals_at(k, q, self.obj.tri[k])


def simplify_polygon(xy: np.ndarray, max_vertices: int) -> np.ndarray:
    """Indices (<= max_vertices) of a convex polygon's (k, 2) vertices, in order: repeatedly
    drop the vertex whose triangle with its neighbours has the least area."""
    keep = list(range(len(xy)))
    while len(keep) > max(max_vertices, 3):
        areas = []
        for i in range(len(keep)):
            a, b, c = xy[keep[i - 1]], xy[keep[i]], xy[keep[(i + 1) % len(keep)]]
            areas.append(abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])))
        keep.pop(int(np.argmin(areas)))
    return np.array(keep)


def region_of(
    points: np.ndarray,
    query: SurfaceQuery,
    tol: float,
    eps: float,
    narrow: float,
    narrow_aspect: float,
    max_vertices: int,
    region: int = -1,
    nearest: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[str, np.ndarray, np.ndarray]:
    """The region (kind, vertices (k, 3), inward normals (k, 3)) of a curved group's points
    (n, 3) on the object surface; kind is 'point', 'line' or 'plane' (see the module doc).
    nearest : p (3,) -> the link's closest point (3,) to p, object frame (None: collapses go to
    the middle of the band)."""
    _, normals = query.project_many(points, region)
    nbar = unit(normals.mean(0))
    if not nbar.any():
        nbar = normals[0]
    basis = plane_basis(nbar)
    c = points.mean(0)
    xy = (points - c) @ basis.T
    hull = _hull(xy, eps)
    if len(hull) == 1:
        if nearest is not None and region >= 0:
            fit = _osculating_point(query, c + xy[hull[0]] @ basis, 0.0, region, nearest, tol)
            if fit is not None:
                return "point", fit[0][None], fit[1][None]
        return "point", *query.project_many(c + xy[hull] @ basis, region)
    width, axis, along, across = width_and_axis(xy[hull])
    axis, along, across = _principal(xy, xy[hull], axis)
    perp = np.array([-axis[1], axis[0]])
    a3, b3 = axis @ basis, perp @ basis
    len_a, len_b = along[1] - along[0], across[1] - across[0]
    middle = c + (0.5 * (along[0] + along[1]) * axis + 0.5 * (across[0] + across[1]) * perp) @ basis
    # the interpolated normal's least-squares slope along each axis: its turning over the
    # extent, and its sign (< 0: the surface is convex along that axis)
    slope_a, slope_b = _slope(xy @ axis, normals @ a3), _slope(xy @ perp, normals @ b3)
    turn_a, turn_b = abs(slope_a) * len_a, abs(slope_b) * len_b
    if region >= 0:  # the mesh's own curvature, over the region's smooth part only
        bend = _bending(query, middle, max(len_a, len_b), region)
        turn_a = min(turn_a, curvature_along(bend, nbar, a3) * len_a)
        turn_b = min(turn_b, curvature_along(bend, nbar, b3) * len_b)
    # a convex link follows the object's curvature only where the object is concave
    conform_a = _conforms(turn_a, len_a, tol, slope_a < 0)
    conform_b = len_b <= eps or _conforms(turn_b, len_b, tol, slope_b < 0)
    mid_a, mid_b = 0.5 * (along[0] + along[1]), 0.5 * (across[0] + across[1])
    short = MIN_LINE_TOLERANCES * tol
    if len_a <= short and len_b <= short:  # within the band both ways: a point
        conform_a = conform_b = False
    if (
        conform_a
        and conform_b
        and not (width <= eps or (width <= narrow and len_a >= narrow_aspect * width))
    ):
        poly = xy[hull][simplify_polygon(xy[hull], max_vertices)]
        return "plane", *query.project_many(c + poly @ basis, region)
    fit_ok = nearest is not None and region >= 0
    if conform_a and not (fit_ok and len_a <= short):
        ends = np.array([t * axis + mid_b * perp for t in along])
        return "line", *query.project_many(c + ends @ basis, region)
    if conform_b and len_b > eps and not (fit_ok and len_b <= short):
        ends = np.array([mid_a * axis + t * perp for t in across])
        return "line", *query.project_many(c + ends @ basis, region)
    if fit_ok:  # `middle`: the band's middle (its closest point is known from _bending)
        fit = _osculating_point(query, middle, max(len_a, len_b), region, nearest, tol)
        if fit is not None:
            return "point", fit[0][None], fit[1][None]
    return "point", *query.project_many(middle[None], region)


def _osculating_point(query, middle, extent, region, nearest, tol):
    """(point (3,), inward normal (3,)) where the link touches the surface osculating the smooth
    surface about `middle`, or None (the caller keeps the band's middle).

    The surface is fitted to the corners (positions and corner normals) of the region's
    triangles in a ball about the mesh point q nearest to `middle`, reaching one mesh edge past
    the region. First a sphere (least squares, v = c + R n), kept when the corners miss it by at
    most SPHERE_RESIDUAL of R (rms): the point is the sphere's towards the link's closest point
    to its centre, with the radial normal. Else (an irregular or anisotropic mesh, an
    ellipsoid) the quadric z = h(x, y) over the tangent plane at q (positions, and normals as
    slopes times the ball's radius), kept when its positions miss by at most FIT_RESIDUAL of
    the ball's radius (rms) and its principal curvatures are both convex, the smaller at least
    FIT_MIN_CURVATURE_RATIO of the larger (not a cylinder's or capsule's side, whose straight
    direction leaves the point along it to the band, nor a saddle or a concave surface): the
    point is on the ray from the centre of mean curvature through the link's closest point to
    it, where it meets the quadric (on a sphere the same point), with the quadric's normal.
    None also when the point leaves the ball, lies farther from the mesh than the mesh's
    sagitta plus 2 tol (the quadric's: over the shortest side of the triangle at q), or its
    normal is more than FIT_NORMAL_ANGLE from the smooth surface's normal there."""
    q, k, _, _ = query.closest(middle, region)
    obj, surf = query.obj, query.surf
    t = obj.tri[k]
    sides = np.linalg.norm(t - np.roll(t, 1, axis=0), axis=1)
    edge = float(np.max(sides))
    radius = 0.5 * extent + edge
    near = obj.tri_index.overlapping(q - radius, q + radius)
    near = near[surf.tri_region[near] == region]
    if len(near) == 0:
        return None
    V = obj.tri[near].reshape(-1, 3)
    N = surf.corner_normal[near].reshape(-1, 3)
    found = _sphere_fit(V, N, nearest)
    chord = edge
    if found is None:
        found = _quadric_fit(V, N, q, -query.project_many(q[None], region)[1][0], radius, nearest)
        # a long thin triangle (a cylinder's or capsule's side) bulges across its short side
        chord = float(np.min(sides))
    if found is None:
        return None
    point, out, curvature = found
    if np.linalg.norm(point - q) > radius:
        return None
    on_mesh, normal = query.project_many(point[None], region)
    if np.linalg.norm(on_mesh[0] - point) > 2.0 * tol + chord**2 * curvature / 8.0:
        return None
    if float(-out @ normal[0]) < math.cos(FIT_NORMAL_ANGLE):
        return None
    return point, -out


def _sphere_fit(V, N, nearest):
    """(point, outward normal, curvature 1/R) of `_osculating_point`'s sphere through corners
    V (k, 3) with outward normals N (k, 3), or None (not a sphere there)."""
    A = np.zeros((3 * len(V), 4))
    for j in range(3):
        A[j::3, j] = 1.0
    A[:, 3] = N.reshape(-1)
    sol, *_ = np.linalg.lstsq(A, V.reshape(-1), rcond=None)
    centre, R = sol[:3], float(sol[3])
    if not (math.isfinite(R) and R > 0):  # convex only (v = c + R n, outward n)
        return None
    residual = V - centre - R * N
    if math.sqrt(float(np.mean(np.sum(residual**2, axis=1)))) > SPHERE_RESIDUAL * R:
        return None
    d = nearest(centre) - centre
    if not np.linalg.norm(d) > 0:
        return None
    out = unit(d)
    return centre + R * out, out, 1.0 / R


def _quadric_fit(V, N, q, n0, radius, nearest):
    """(point, outward normal, larger principal curvature) of `_osculating_point`'s quadric over
    the tangent plane at q (3,) with outward normal n0 (3,), from corners V (k, 3) and outward
    normals N (k, 3) in a ball of `radius` (m), or None."""
    frame = np.vstack([plane_basis(n0), n0])  # rows u, v, n
    X = (V - q) @ frame.T
    M = N @ frame.T
    up = M[:, 2] > 0.5  # corners whose normal is within 60 deg of the tangent plane's
    X, M = X[up], M[up]
    if len(X) < 6:
        return None
    x, y, z = X.T
    one, zero = np.ones_like(x), np.zeros_like(x)
    rows = np.column_stack([x * x, x * y, y * y, x, y, one])
    A = np.vstack(
        [
            rows,
            radius * np.column_stack([2 * x, y, zero, one, zero, zero]),
            radius * np.column_stack([zero, x, 2 * y, zero, one, zero]),
        ]
    )
    b = np.concatenate([z, -radius * M[:, 0] / M[:, 2], -radius * M[:, 1] / M[:, 2]])
    theta, _, rank, _ = np.linalg.lstsq(A, b, rcond=None)
    if rank < 6:
        return None
    if math.sqrt(float(np.mean((rows @ theta - z) ** 2))) > FIT_RESIDUAL * radius:
        return None
    ca, cb, cc, cd, ce, cf = theta
    # principal curvatures (outward normal +z: a convex surface has h concave)
    k2, k1 = np.linalg.eigvalsh(-np.array([[2 * ca, cb], [cb, 2 * cc]]))
    if not (k1 > 0 and k2 >= FIT_MIN_CURVATURE_RATIO * k1):
        return None
    mean_radius = 2.0 / (k1 + k2)
    pivot = np.array([0.0, 0.0, cf]) - unit(np.array([-cd, -ce, 1.0])) * mean_radius
    d = unit((nearest(q + pivot @ frame) - q) @ frame.T - pivot)
    if not d.any():
        return None
    # pivot + t d on z = h(x, y): a quadratic in t
    px, py, pz = pivot
    dx, dy, dz = d
    qa = -(ca * dx * dx + cb * dx * dy + cc * dy * dy)
    qb = dz - (2 * ca * px * dx + cb * (px * dy + py * dx) + 2 * cc * py * dy + cd * dx + ce * dy)
    qc = pz - (ca * px * px + cb * px * py + cc * py * py + cd * px + ce * py + cf)
    roots = np.roots([qa, qb, qc])  # leading zeros dropped: a line's root, or none
    roots = np.real(roots[np.isreal(roots)])
    if not len(roots):
        return None
    local = pivot + float(roots[np.argmin(np.abs(roots - mean_radius))]) * d
    hx = 2 * ca * local[0] + cb * local[1] + cd
    hy = cb * local[0] + 2 * cc * local[1] + ce
    return q + local @ frame, unit(np.array([-hx, -hy, 1.0])) @ frame, float(k1)


def _bending(query: SurfaceQuery, c: np.ndarray, extent: float, region: int) -> np.ndarray:
    """The object surface's curvature tensor (3, 3) about the region's middle `c` (see
    `SmoothSurface.bending`), over a ball reaching one mesh edge (`_mesh_size` of the
    triangle at `c`: its shortest side, or a sliver's width) past the region's `extent` (m) on
    every side: the mesh's bends at the region's
    border count (a pad on a UV sphere touches one flat strip of quads, bent at its border),
    bends farther away do not (a capsule's caps, 30 mm from a pad on its side)."""
    q, k, _, _ = query.closest(c, region)
    radius = 0.5 * extent + _mesh_size(query.obj.tri[k])
    obj = query.obj
    near = obj.tri_index.overlapping(q - radius, q + radius)
    near = near[query.surf.tri_region[near] == region]
    return query.surf.bending(obj.tri[near], q, radius, region)


def _principal(xy: np.ndarray, hull: np.ndarray, axis: np.ndarray):
    """(axis (2,) unit, (lo, hi) of `hull` (h, 2) along it, (lo, hi) across it): the points'
    (k, 2) principal direction when they spread along one (a band along a cone's generator: the
    minimum-width axis of that thin wedge runs along one of its long sides, 12 deg off, and the
    cross curvature leaked into the turning along it), else the given minimum-width `axis`."""
    centred = xy - xy.mean(0)
    if len(xy) >= 3:
        values, vectors = np.linalg.eigh(centred.T @ centred)
        if values[1] > 4.0 * max(values[0], 0.0):  # elongated: the principal axis is defined
            axis = vectors[:, 1] * (1.0 if vectors[:, 1] @ axis >= 0 else -1.0)
    perp = np.array([-axis[1], axis[0]])
    along, across = hull @ axis, hull @ perp
    return axis, (along.min(), along.max()), (across.min(), across.max())


def _mesh_size(t: np.ndarray) -> float:
    """The mesh's size across triangle `t` (3, 3), m: its shortest side, or, when smaller, 2
    sqrt(3) times its width 2 area / perimeter (equal to the side when equilateral): a
    sliver's width however long all its sides are (an edge split in place leaves slivers
    whose shortest side is 15 to 30 mm on a capsule's 1 mm wide side)."""
    sides = np.linalg.norm(t - np.roll(t, 1, axis=0), axis=1)
    area = 0.5 * float(np.linalg.norm(np.cross(t[1] - t[0], t[2] - t[0])))
    perimeter = float(sides.sum())
    width = 4.0 * math.sqrt(3.0) * area / perimeter if perimeter > 0 else 0.0
    return min(float(sides.min()), width)


def _hull(xy: np.ndarray, eps: float) -> np.ndarray:
    """Indices of the convex hull of points (k, 2), counter-clockwise, vertices closer than eps
    to a neighbour or to the line through their neighbours left out; one or two indices for a
    point or a segment. Qhull (a fine mesh gives hundreds of points, with coordinates that tie
    up to rounding, which a sort-based hull mis-orders)."""
    xy = np.asarray(xy, dtype=float)
    span = np.ptp(xy, axis=0) if len(xy) else np.zeros(2)
    if len(xy) >= 3 and min(span) > eps:
        try:
            hull = list(ConvexHull(xy).vertices)
        except QhullError:
            hull = None
        if hull is not None:
            # drop, one at a time and first in order, a vertex within eps of its predecessor
            # or of the line through its neighbours
            while len(hull) > 2:
                v = xy[hull]
                a, c = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
                ac, ab = c - a, v - a
                n = np.hypot(ac[:, 0], ac[:, 1])
                cross = np.abs(ac[:, 0] * ab[:, 1] - ac[:, 1] * ab[:, 0])
                off = np.divide(cross, n, out=np.zeros_like(n), where=n > 0)
                bad = np.flatnonzero((np.hypot(ab[:, 0], ab[:, 1]) <= eps) | (off <= eps))
                if not len(bad):
                    break
                hull.pop(int(bad[0]))
            if len(hull) >= 3:
                return np.array(hull)
    if len(xy) == 0:
        return np.zeros(0, int)
    # a point or a segment: the extremes along the spread
    centred = xy - xy.mean(0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0] if len(xy) > 1 else np.zeros(2)
    t = centred @ axis
    lo, hi = int(np.argmin(t)), int(np.argmax(t))
    return np.array([lo]) if t[hi] - t[lo] <= eps else np.array([lo, hi])


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of y on x (0 when x does not vary)."""
    dx = x - x.mean()
    var = dx @ dx
    return float(dx @ (y - y.mean()) / var) if var > 0 else 0.0


def _conforms(turning: float, extent: float, tol: float, convex: bool = False) -> bool:
    """Whether link and object touch along the whole extent (m) of an axis over which the
    object's normal turns by `turning` (rad): the surface is flat there, or its sagitta over the
    extent (turning * extent / 8, a circular arc) is more than the tolerance band explains."""
    if turning <= FLAT_TURNING:
        return True
    return not convex and turning * extent / 8.0 > CONFORM_SAGITTA * tol


__all__ = [
    "FLAT_TURNING",
    "CONFORM_SAGITTA",
    "SurfaceQuery",
    "simplify_polygon",
    "region_of",
]
