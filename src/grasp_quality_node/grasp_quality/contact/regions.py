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
   group (connectivity through the object surface).
3. Each point of a group gets the surface normal of the smooth surface there (barycentric
   interpolation of crease-aware corner normals). A group of patches whose normals all agree
   within `CONFORM_ANGLE` is flat: its patches are kept exactly as found (so a flat face, at any
   tessellation, gives today's polygon, and the polyhedral handset is unchanged).
4. A curved group is one region. Its points are projected on the tangent plane of its mean
   normal; their convex hull gives the outline, with a long axis and a width. Along each of the
   two axes the surfaces conform when the normal turns by at most `CONFORM_ANGLE` over the
   region's extent (the turning is the least-squares slope of the normal's component along the
   axis, times the extent: a scanned surface's noise averages out). Where they do not conform
   (a sphere, across a cylinder) the extent is an artefact of the contact tolerance (the band of
   width 2 sqrt(2 R tol) on a radius R) and the region collapses to its middle along that axis:
   a sphere gives a POINT, a cylinder a LINE along its axis, a gently curved large surface a
   PLANE. A PLANE outline is simplified to at most `max_vertices` vertices (dropping the vertex
   whose removal loses least area: the polygon stays inside the hull, so the wrenches are a
   subset and epsilon a lower bound).
5. Every vertex of a region lies on the object surface and carries its own surface normal
   (`ContactPatch.normals`): a curved region keeps its spread of normals.
"""

from __future__ import annotations

import math

import numpy as np

from grasp_quality.geometry.features import MeshFeatures, SmoothSurface
from grasp_quality.geometry.polygons import (
    closest_on_triangles,
    convex_hull_2d,
    plane_basis,
    unit,
    width_and_axis,
)

#: the surfaces conform along an axis when the normal turns by at most this (rad) over the region
CONFORM_ANGLE = math.radians(1.0)


class SurfaceQuery:
    """Closest points and smooth normals on the object triangles near a set of points."""

    def __init__(self, obj: MeshFeatures, surf: SmoothSurface, points: np.ndarray, reach: float):
        lo, hi = points.min(0) - reach, points.max(0) + reach
        self.obj, self.surf = obj, surf
        self.cand = np.flatnonzero(np.all(obj.tri_lo <= hi, 1) & np.all(obj.tri_hi >= lo, 1))

    def closest(self, p: np.ndarray):
        """(closest point (3,), its triangle, distances (c,) to the candidate triangles)."""
        t = self.obj.tri[self.cand]
        q = closest_on_triangles(p, t[:, 0], t[:, 1], t[:, 2])
        d = np.linalg.norm(q - p, axis=1)
        k = int(np.argmin(d))
        return q[k], int(self.cand[k]), d

    def touched(self, p: np.ndarray, eps: float) -> np.ndarray:
        """Object triangles within eps of p (at least the closest one)."""
        _, k, d = self.closest(p)
        near = self.cand[d <= max(eps, d.min() + 1e-12)]
        return near if len(near) else np.array([k])

    def project(self, p: np.ndarray):
        """(point on the surface (3,), inward unit normal (3,)) nearest to p."""
        q, k, _ = self.closest(p)
        return q, -self.surf.normal_at(k, q, self.obj.tri[k])

    def inward_normal(self, p: np.ndarray) -> np.ndarray:
        return self.project(p)[1]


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


def _turning(x: np.ndarray, y: np.ndarray, extent: float) -> float:
    """|least-squares slope of y on x| * extent (rad, for y a normal component)."""
    dx = x - x.mean()
    var = dx @ dx
    if var <= 0:
        return 0.0
    return abs(dx @ (y - y.mean()) / var) * extent


def region_of(
    points: np.ndarray,
    query: SurfaceQuery,
    eps: float,
    narrow: float,
    narrow_aspect: float,
    max_vertices: int,
):
    """The region (kind, vertices (k, 3), inward normals (k, 3)) of a curved group's points
    (n, 3) on the object surface; kind is 'point', 'line' or 'plane' (see the module doc)."""
    normals = np.array([query.inward_normal(p) for p in points])
    nbar = unit(normals.mean(0))
    if not nbar.any():
        nbar = normals[0]
    basis = plane_basis(nbar)
    c = points.mean(0)
    xy = (points - c) @ basis.T
    hull = convex_hull_2d(xy, eps)
    if len(hull) == 1:
        return "point", *_on_surface(query, c + xy[hull] @ basis)
    width, axis, along, across = width_and_axis(xy[hull])
    perp = np.array([-axis[1], axis[0]])
    a3, b3 = axis @ basis, perp @ basis
    len_a, len_b = along[1] - along[0], across[1] - across[0]
    conform_a = _turning(xy @ axis, normals @ a3, len_a) <= CONFORM_ANGLE
    conform_b = len_b <= eps or _turning(xy @ perp, normals @ b3, len_b) <= CONFORM_ANGLE
    mid_a, mid_b = 0.5 * (along[0] + along[1]), 0.5 * (across[0] + across[1])
    if (
        conform_a
        and conform_b
        and not (width <= eps or (width <= narrow and len_a >= narrow_aspect * width))
    ):
        poly = xy[hull][simplify_polygon(xy[hull], max_vertices)]
        return "plane", *_on_surface(query, c + poly @ basis)
    if conform_a:
        ends = np.array([t * axis + mid_b * perp for t in along])
        return "line", *_on_surface(query, c + ends @ basis)
    if conform_b and len_b > eps:
        ends = np.array([mid_a * axis + t * perp for t in across])
        return "line", *_on_surface(query, c + ends @ basis)
    centre = (mid_a * axis + mid_b * perp)[None]
    return "point", *_on_surface(query, c + centre @ basis)


def _on_surface(query: SurfaceQuery, points: np.ndarray):
    out = [query.project(p) for p in points]
    return np.array([q for q, _ in out]), np.array([n for _, n in out])


__all__ = ["CONFORM_ANGLE", "SurfaceQuery", "simplify_polygon", "region_of"]
