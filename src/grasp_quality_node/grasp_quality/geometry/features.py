"""The real (sharp) features of a triangle mesh, for contact location (`contacts.py`).

Adjacent triangles within `COPLANAR_ANGLE` of each other merge into one facet, so the diagonal of a
box face is not an edge. Sharp edges are the edges between two facets, chained across vertices
where they continue straight on (a vertex in the middle of a straight edge is not a corner).
Corners are the ends of sharp edges. A facet of a convex mesh also gets its boundary polygon.

Features are computed once per mesh and kept in the mesh's own trimesh cache, which trimesh
clears when the mesh's vertices or faces change (an object's are built at load, see
`model.objects`).

`smooth_surface` groups the facets into smooth regions: facets joined across edges whose
dihedral angle is at most `smooth_angle` (a tessellated sphere, cylinder or scanned surface is
one region; a box face is one region of its own, its 90 degree edges are sharp), with a
crease-aware normal at each triangle corner (the angle-weighted mean of the normals of the
region's triangles around the vertex), for the contact regions of `contact.regions`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from grasp_quality.geometry.boxes import BoxIndex
from grasp_quality.geometry.polygons import convex_hull_2d, plane_basis, unit

#: adjacent triangles closer than this (rad) to coplanar are one facet
COPLANAR_ANGLE = 1e-3
#: a facet of two triangles or more at least this many times wider (2 area / perimeter) than
#: every facet next to it in its smooth region is a flat face (a CAD face between tangent
#: fillets), not a coarse sample of a curved surface (whose facets are about as wide as their
#: neighbours)
FLAT_FACE_RATIO = 4.0


@dataclass(frozen=True, eq=False)
class MeshFeatures:
    """Features of a closed, outward-wound triangle mesh, in the mesh frame (m).

    tri (T, 3, 3) triangle corners; tri_source (T,) index of each triangle in the mesh's faces
    (zero-area faces are left out); tri_normal (T, 3) outward unit; tri_facet (T,) facet index;
    tri_side_normal (T, 3, 3) outward unit in-plane normals of the sides a-b, b-c, c-a with
    tri_side_offset (T, 3) (``p . n <= offset`` inside); tri_lo, tri_hi (T, 3) bounding boxes,
    tri_index their `BoxIndex`.
    facet_normal (F, 3) outward unit; facet_offset (F,) (``p . n = offset`` on the facet);
    facet_convex (F,) bool, whether the facet is a convex polygon.
    edges (E, 2) vertex indices of the sharp edges; edge_facets (E, 2); edge_convex (E,) bool;
    edge_index the `BoxIndex` of their bounding boxes. corners (C,) vertex indices (corner_index
    their `BoxIndex`); corner_facets (C, K) and corner_edges (C, K) the incident
    facets and sharp edges, padded with -1; corner_far (C, K) the far vertex of each incident
    sharp edge (-1 pad).
    Convex meshes only (else empty): facet_loop (F, K) boundary vertex indices counter-clockwise
    about the normal, padded by repeating the first; facet_loop_len (F,); facet_side_normal
    (F, K, 3) outward in-plane unit normals of the boundary sides, facet_side_offset (F, K),
    padded with zero normals and offsets.
    """

    vertices: np.ndarray
    tri: np.ndarray
    tri_source: np.ndarray
    tri_normal: np.ndarray
    tri_facet: np.ndarray
    tri_side_normal: np.ndarray
    tri_side_offset: np.ndarray
    tri_lo: np.ndarray
    tri_hi: np.ndarray
    tri_index: BoxIndex
    facet_normal: np.ndarray
    facet_offset: np.ndarray
    facet_convex: np.ndarray
    edges: np.ndarray
    edge_facets: np.ndarray
    edge_convex: np.ndarray
    edge_index: BoxIndex
    corners: np.ndarray
    corner_facets: np.ndarray
    corner_edges: np.ndarray
    corner_far: np.ndarray
    corner_index: BoxIndex
    facet_loop: np.ndarray
    facet_loop_len: np.ndarray
    facet_side_normal: np.ndarray
    facet_side_offset: np.ndarray


def _split_turning_facets(facet, normal, area, flat_pairs, good) -> np.ndarray:
    """Facet labels (n_faces,) with no facet turning: a chain of triangles each within
    COPLANAR_ANGLE of the next turns by more over its length (the side of a cylinder or cone of
    more than 2 pi / COPLANAR_ANGLE = 6,283 sections was one facet), so a facet whose triangles
    leave its mean normal by more is grown again from seeds, a triangle joining a neighbour's
    facet only within COPLANAR_ANGLE of the seed's normal (so within 2 COPLANAR_ANGLE of the
    facet's mean)."""
    n_labels = int(facet.max(initial=-1)) + 1
    mean = np.zeros((n_labels, 3))
    np.add.at(mean, facet[good], normal[good] * area[good, None])
    mean = unit(mean)
    cos_limit = np.cos(COPLANAR_ANGLE)
    bad = good & (np.einsum("ij,ij->i", normal, mean[facet]) < cos_limit)
    if not bad.any():
        return facet
    turning = np.isin(facet, np.unique(facet[bad])) & good
    pairs = flat_pairs[turning[flat_pairs[:, 0]] & turning[flat_pairs[:, 1]]]
    neighbours: dict[int, list[int]] = {}
    for a, b in pairs.tolist():
        neighbours.setdefault(a, []).append(b)
        neighbours.setdefault(b, []).append(a)
    out = facet.copy()
    done = ~turning
    label = n_labels
    for seed in np.flatnonzero(turning).tolist():
        if done[seed]:
            continue
        done[seed] = True
        out[seed] = label
        n0 = normal[seed]
        stack = [seed]
        while stack:
            t = stack.pop()
            for u in neighbours.get(t, ()):
                if not done[u] and float(normal[u] @ n0) >= cos_limit:
                    done[u] = True
                    out[u] = label
                    stack.append(u)
        label += 1
    return out


def mesh_features(mesh: trimesh.Trimesh, convex: bool = False) -> MeshFeatures:
    """The (cached) features of `mesh`; with `convex`, of its convex hull unless it is convex
    already, with the facet polygons."""
    key = ("grasp_quality.geometry.features", bool(convex))
    cached = mesh._cache[key]
    if cached is None:
        source = mesh if not convex or mesh.is_convex else mesh.convex_hull
        cached = _compute(source, convex)
        mesh._cache[key] = cached
    return cached


def _compute(mesh: trimesh.Trimesh, convex: bool) -> MeshFeatures:
    v = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    area = np.asarray(mesh.area_faces, dtype=float)
    good = area > 1e-16
    normal = np.asarray(mesh.face_normals, dtype=float)
    adj = np.asarray(mesh.face_adjacency, dtype=np.int64).reshape(-1, 2)
    flat = np.asarray(mesh.face_adjacency_angles, dtype=float) < COPLANAR_ANGLE
    n_faces = len(faces)
    graph = coo_matrix(
        (np.ones(int(flat.sum())), (adj[flat, 0], adj[flat, 1])), shape=(n_faces, n_faces)
    )
    _, facet = connected_components(graph, directed=False)
    facet = _split_turning_facets(facet, normal, area, adj[flat], good)
    # renumber facets over the non-degenerate triangles only
    used, facet = _unique_inverse(facet[good])
    remap = -np.ones(n_faces, dtype=np.int64)
    remap[np.flatnonzero(good)] = facet
    n_facets = len(used)
    fn = np.zeros((n_facets, 3))
    np.add.at(fn, facet, normal[good] * area[good, None])
    fn = unit(fn)
    tri = v[faces[good]]
    f_off = np.zeros(n_facets)
    f_off[facet] = np.einsum("ij,ij->i", fn[facet], tri[:, 0])

    fa, fb = remap[adj[:, 0]], remap[adj[:, 1]]
    sharp = (~flat) & (fa >= 0) & (fb >= 0) & (fa != fb)
    edges, e_fac, e_cvx = _chain(
        v,
        np.asarray(mesh.face_adjacency_edges)[sharp],
        np.stack([fa[sharp], fb[sharp]], 1),
        np.asarray(mesh.face_adjacency_convex)[sharp],
    )
    corners = np.unique(edges)
    c_edges = _incidence(corners, np.c_[edges.ravel(), np.repeat(np.arange(len(edges)), 2)])
    ends = edges[np.maximum(c_edges, 0)]  # (C, K, 2)
    c_far = np.where(ends[..., 0] == corners[:, None], ends[..., 1], ends[..., 0])
    c_far[c_edges < 0] = -1
    c_facets = _incidence(corners, np.c_[faces[good].ravel(), np.repeat(facet, 3)])

    tn = normal[good]
    side_n = unit(np.cross(np.roll(tri, -1, axis=1) - tri, tn[:, None, :]))
    loops = _facet_loops(v, faces[good], facet, fn) if convex else None
    return MeshFeatures(
        vertices=v,
        tri=tri,
        tri_source=np.flatnonzero(good),
        tri_normal=tn,
        tri_facet=facet,
        tri_side_normal=side_n,
        tri_side_offset=np.einsum("tsk,tsk->ts", side_n, tri),
        tri_lo=tri.min(1),
        tri_hi=tri.max(1),
        tri_index=BoxIndex(tri.min(1), tri.max(1)),
        facet_normal=fn,
        facet_offset=f_off,
        facet_convex=_facets_convex(tri, facet, fn, area[good], faces[good]),
        edges=edges,
        edge_facets=e_fac,
        edge_convex=e_cvx,
        edge_index=BoxIndex(
            np.minimum(v[edges[:, 0]], v[edges[:, 1]]), np.maximum(v[edges[:, 0]], v[edges[:, 1]])
        ),
        corners=corners,
        corner_facets=c_facets,
        corner_edges=c_edges,
        corner_far=c_far,
        corner_index=BoxIndex(v[corners], v[corners]),
        **(
            loops
            or dict(
                facet_loop=np.zeros((0, 1), int),
                facet_loop_len=np.zeros(0, int),
                facet_side_normal=np.zeros((0, 1, 3)),
                facet_side_offset=np.zeros((0, 1)),
            )
        ),
    )


def _facets_convex(tri, facet, fn, area, faces=None):
    """(F,) whether each facet (its triangles' union) fills its convex hull (its area at least
    the hull's, to 1e-6). `faces` (T, 3) the triangles' vertex indices: facets of two triangles
    sharing an edge (a quad: a UV mesh's, a cylinder's side) are then decided at once."""
    count = np.bincount(facet, minlength=len(fn))
    out = count == 1  # one triangle: convex (a fine curved mesh is all of these)
    order = np.argsort(facet, kind="stable")
    start = np.cumsum(count) - count
    rest = count > 1
    if faces is not None:
        quad = np.flatnonzero(count == 2)
        first, second = order[start[quad]], order[start[quad] + 1]
        done = _quads_convex(tri, fn[quad], area, faces, first, second)
        known = done >= 0
        out[quad[known]] = done[known] == 1
        rest[quad[known]] = False
    for f in np.flatnonzero(rest).tolist():
        members = order[start[f] : start[f] + count[f]]
        pts = tri[members].reshape(-1, 3)
        xy = (pts - pts[0]) @ plane_basis(fn[f]).T
        scale = max(float(np.ptp(xy, axis=0).max()), 1e-12)
        hull = xy[convex_hull_2d(xy, 1e-9 * scale)]
        if len(hull) < 3:
            continue
        x, y = hull[:, 0], hull[:, 1]
        hull_area = 0.5 * abs(np.sum(x * np.roll(y, -1) - y * np.roll(x, -1)))
        out[f] = area[members].sum() >= hull_area * (1 - 1e-6)
    return out


def _quads_convex(tri, normal, area, faces, first, second) -> np.ndarray:
    """(Q,) 1 where the two triangles `first`, `second` (Q,) of a facet with unit `normal`
    (Q, 3) fill their convex hull, 0 where not, -1 where they do not share exactly one edge
    (left to the general test). Sharing edge (a, b), apexes c and d: the hull is the union when
    a and b lie on either side of line cd, else the triangle of c, d and the farther of a, b."""
    fa, fb = faces[first], faces[second]
    in_b = (fa[:, :, None] == fb[:, None, :]).any(axis=2)  # (Q, 3) corners of first in second
    in_a = (fb[:, :, None] == fa[:, None, :]).any(axis=2)
    ok = (in_b.sum(axis=1) == 2) & (in_a.sum(axis=1) == 2)
    c = tri[first, np.argmin(in_b, axis=1)]  # the apex of first
    d = tri[second, np.argmin(in_a, axis=1)]  # the apex of second
    shared = np.argsort(~in_b, axis=1, kind="stable")[:, :2]
    a, b = tri[first[:, None], shared][:, 0], tri[first[:, None], shared][:, 1]
    cd = d - c
    s_a = np.einsum("ij,ij->i", np.cross(cd, a - c), normal)  # twice the signed areas
    s_b = np.einsum("ij,ij->i", np.cross(cd, b - c), normal)
    union = area[first] + area[second]
    hull = np.where(s_a * s_b <= 0.0, union, 0.5 * np.maximum(np.abs(s_a), np.abs(s_b)))
    out = np.where(union >= hull * (1 - 1e-6), 1, 0)
    out[~ok] = -1
    return out


def _unique_inverse(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the distinct values of int array `keys`, sorted; the index of each key among them), as
    np.unique(keys, return_inverse=True) by a sort (see `_sorted_unique`)."""
    keys = np.asarray(keys).ravel()
    order = np.argsort(keys, kind="stable")
    k = keys[order]
    first = np.r_[True, k[1:] != k[:-1]] if len(k) else np.zeros(0, bool)
    inverse = np.empty(len(keys), dtype=np.int64)
    inverse[order] = np.cumsum(first) - 1
    return k[first], inverse


def _sorted_unique(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the distinct values of int array `keys`, sorted; how often each occurs): a sort and a
    run-length count (numpy's hashed unique costs 30 times more on a million large keys)."""
    k = np.sort(np.asarray(keys).ravel())
    if not len(k):
        return k, np.zeros(0, dtype=np.int64)
    start = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    return k[start], np.diff(np.r_[start, len(k)])


def _members(facet, n_facets):
    """[indices of the triangles of each facet] (one sort, not one scan per facet)."""
    order = np.argsort(facet, kind="stable")
    return np.split(order, np.searchsorted(facet[order], np.arange(1, n_facets)))


def _chain(v, edges, e_fac, e_cvx):
    """Merge sharp edges that continue straight on through a vertex between the same facets.

    Returns (edges (E', 2), their facets (E', 2), convex (E',)), sorted by end vertices: a
    chain's ends in increasing order, its facets those of its first edge, convex if all its
    edges are."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    e_fac = np.asarray(e_fac, dtype=np.int64).reshape(-1, 2)
    e_cvx = np.asarray(e_cvx, dtype=bool).reshape(-1)
    n = len(edges)
    if n == 0:
        return edges, np.zeros((0, 2), np.int64), np.zeros(0, bool)
    # the vertices where exactly two sharp edges meet: their two edges i < j
    ends = edges.ravel()
    owner = np.repeat(np.arange(n), 2)
    order = np.lexsort((owner, ends))
    ends, owner = ends[order], owner[order]
    start = np.flatnonzero(np.r_[True, ends[1:] != ends[:-1]])
    count = np.diff(np.r_[start, len(ends)])
    two = start[count == 2]
    x, i, j = ends[two], owner[two], owner[two + 1]
    same = np.all(np.sort(e_fac[i], axis=1) == np.sort(e_fac[j], axis=1), axis=1)
    x, i, j = x[same], i[same], j[same]
    far_i = np.where(edges[i, 0] == x, edges[i, 1], edges[i, 0])
    far_j = np.where(edges[j, 0] == x, edges[j, 1], edges[j, 0])
    straight = np.einsum("ij,ij->i", unit(v[far_i] - v[x]), unit(v[far_j] - v[x])) <= -np.cos(
        COPLANAR_ANGLE
    )
    graph = coo_matrix((np.ones(int(straight.sum())), (i[straight], j[straight])), shape=(n, n))
    _, group = connected_components(graph, directed=False)
    # each group's first edge, convexity, and end vertices (those of one of its edges only)
    n_groups = int(group.max()) + 1
    first = np.full(n_groups, n)
    np.minimum.at(first, group, np.arange(n))
    convex = np.ones(n_groups, bool)
    np.logical_and.at(convex, group, e_cvx)
    width = int(edges.max()) + 1
    key, seen = _sorted_unique(np.repeat(group.astype(np.int64), 2) * width + edges.ravel())
    single = np.c_[key // width, key % width][seen == 1]  # sorted by group, then vertex
    chain = np.bincount(single[:, 0], minlength=n_groups) == 2
    lone = np.flatnonzero(~chain[group])  # (a closed straight loop cannot happen) the parts
    out = np.vstack([single[chain[single[:, 0]], 1].reshape(-1, 2), edges[lone]])
    fac = np.vstack([e_fac[first[chain]], e_fac[lone]])
    cvx = np.r_[convex[chain], e_cvx[lone]]
    by_first = np.argsort(np.r_[first[chain], lone], kind="stable")  # as the edges came
    out, fac, cvx = out[by_first], fac[by_first], cvx[by_first]
    order = np.lexsort(out.T[::-1])
    return out[order], fac[order], cvx[order]


def _incidence(corners, pairs):
    """(C, K) indices incident to each corner from `pairs` (P, 2) of (vertex index, index),
    each row once, in increasing order, padded with -1; `corners` (C,) sorted vertex indices."""
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    if not len(corners):
        return -np.ones((0, 1), dtype=np.int64)
    width = int(pairs[:, 1].max(initial=0)) + 1
    key = _sorted_unique(pairs[:, 0] * width + pairs[:, 1])[0]  # by vertex, then index
    pairs = np.c_[key // width, key % width]
    row = np.minimum(np.searchsorted(corners, pairs[:, 0]), len(corners) - 1)
    keep = corners[row] == pairs[:, 0]
    pairs, row = pairs[keep], row[keep]
    counts = np.bincount(row, minlength=len(corners))
    out = -np.ones((len(corners), max(int(counts.max(initial=0)), 1)), dtype=np.int64)
    out[row, np.arange(len(row)) - (np.cumsum(counts) - counts)[row]] = pairs[:, 1]
    return out


def _facet_loops(v, faces, facet, fn):
    """Boundary polygons of the facets of a convex mesh (see MeshFeatures)."""
    loops = []
    members = _members(facet, len(fn))
    for f in range(len(fn)):
        idx = np.unique(faces[members[f]])
        xy = (v[idx] - v[idx[0]]) @ plane_basis(fn[f]).T
        scale = max(float(np.ptp(xy, axis=0).max()), 1e-12)
        loops.append(idx[convex_hull_2d(xy, 1e-9 * scale)])
    k = max(len(x) for x in loops)
    loop = np.array([np.r_[x, np.full(k - len(x), x[0])] for x in loops], dtype=np.int64)
    length = np.array([len(x) for x in loops])
    p, q = v[loop], v[np.roll(loop, -1, axis=1)]  # a loop of length K closes by the roll,
    side = unit(np.cross(q - p, fn[:, None, :]))  # a shorter one by the padding (= first)
    pad = np.arange(k)[None, :] >= length[:, None]
    side[pad] = 0.0
    off = np.einsum("fks,fks->fk", side, p)
    return dict(
        facet_loop=loop, facet_loop_len=length, facet_side_normal=side, facet_side_offset=off
    )


@dataclass(frozen=True, eq=False)
class SmoothSurface:
    """Smooth regions of a mesh at one `angle` (rad), over the triangles of its `MeshFeatures`.

    tri_region (T,) region index of each triangle; facet_region (F,) of each facet;
    corner_normal (T, 3, 3) outward unit normal at each triangle corner (crease-aware: the
    angle-weighted mean over the region's triangles at that vertex; a flat face's own normal);
    facet_flat (F,) bool, the flat faces: facets of two triangles or more, FLAT_FACE_RATIO
    times wider than every facet next to them in their region (a CAD face between tangent
    fillets); facet_adjacency (F, F)
    sparse bool, facets sharing an edge (the diagonal set). The bent edges inside regions, for
    `bending`: bend_a, bend_b (E, 3) their ends (m), bend_angle (E,) their signed dihedral angle
    (rad, > 0 convex), bend_region (E,) their region, bend_index the `BoxIndex` of their boxes.
    """

    angle: float
    tri_region: np.ndarray
    facet_region: np.ndarray
    corner_normal: np.ndarray
    facet_flat: np.ndarray
    facet_adjacency: object
    bend_a: np.ndarray
    bend_b: np.ndarray
    bend_angle: np.ndarray
    bend_region: np.ndarray
    bend_index: BoxIndex

    def bending(
        self, tri: np.ndarray, centre: np.ndarray, radius: float, region: int
    ) -> np.ndarray:
        """(3, 3) the surface's curvature tensor (1/m) averaged over the ball of `radius` (m)
        about `centre` (3,), from the bent edges of smooth region `region` inside it (the
        normal-cycle estimate of Cohen-Steiner and Morvan 2003): T = sum_e angle_e |e in ball|
        e e^T / area in ball, over unit edge directions e. An edge bends the surface across
        itself, not along itself, so the normal curvature along a tangent direction u is
        trace(T) - u^T T u (`curvature_along`). `tri` (k, 3, 3) are the region's triangles near the
        ball, for its area (exact: `area_in_ball`).
        Zero when no bent edge or no area lies in the ball."""
        c = np.asarray(centre, dtype=float)
        sel = self.bend_index.overlapping(c - radius, c + radius)
        sel = sel[self.bend_region[sel] == region]
        a, b, angle = self.bend_a[sel], self.bend_b[sel], self.bend_angle[sel]
        out = np.zeros((3, 3))
        if not len(a) or not len(tri):
            return out
        d = b - a
        dd = np.einsum("ij,ij->i", d, d)
        f = a - c
        half_b = np.einsum("ij,ij->i", d, f)
        disc = half_b**2 - dd * (np.einsum("ij,ij->i", f, f) - radius**2)
        root = np.sqrt(np.clip(disc, 0.0, None))
        t0 = np.clip((-half_b - root) / dd, 0.0, 1.0)
        t1 = np.clip((-half_b + root) / dd, 0.0, 1.0)
        inside = np.where(disc > 0, t1 - t0, 0.0) * np.sqrt(dd)  # |e in ball| (m)
        e = d / np.sqrt(dd)[:, None]
        area = float(np.sum(area_in_ball(tri, c, radius)))
        if area <= 0:
            return out
        return np.einsum("i,ij,ik->jk", angle * inside, e, e) / area

    def normals_at(self, tris: np.ndarray, points: np.ndarray, corners: np.ndarray) -> np.ndarray:
        """(n, 3) outward unit normals at points (n, 3) on triangles `tris` (n,) with corners
        (n, 3, 3), interpolated from the corner normals (barycentric; a degenerate triangle
        gets the mean of its corner normals)."""
        a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
        n = np.cross(b - a, c - a)
        nn = np.einsum("ij,ij->i", n, n)
        safe = np.where(nn > 0, nn, 1.0)
        w1 = np.einsum("ij,ij->i", np.cross(c - b, points - b), n) / safe
        w2 = np.einsum("ij,ij->i", np.cross(a - c, points - c), n) / safe
        w = np.clip(np.stack([w1, w2, 1.0 - w1 - w2], 1), 0.0, None)
        w = w / np.maximum(w.sum(1), 1e-12)[:, None]
        w[nn <= 0] = 1.0 / 3.0
        return unit(np.einsum("ic,icj->ij", w, self.corner_normal[tris]))


def curvature_along(tensor: np.ndarray, normal: np.ndarray, u: np.ndarray) -> float:
    """|normal curvature| (1/m) along the unit tangent `u` (3,) of a `SmoothSurface.bending`
    tensor (3, 3) at a point with unit `normal` (3,)."""
    p = np.eye(3) - np.outer(normal, normal)
    t = p @ tensor @ p
    return abs(float(np.trace(t) - u @ t @ u))


def area_in_ball(tri: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """(k,) the area (m^2) of each triangle of (k, 3, 3) inside the ball of `radius` (m) about
    `centre` (3,): the disc where the ball cuts the triangle's plane, intersected with the
    triangle exactly (a sum over its edges of the signed areas of the disc and the triangle
    (centre, edge): a triangle where the edge runs inside, a circular sector where outside)."""
    tri = np.asarray(tri, dtype=float).reshape(-1, 3, 3)
    if not len(tri):
        return np.zeros(0)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    nn = np.linalg.norm(n, axis=1)
    ok = nn > 0
    n = np.where(ok[:, None], n / np.where(ok, nn, 1.0)[:, None], 0.0)
    d = np.einsum("kj,kj->k", tri[:, 0] - centre, n)
    rr = np.clip(radius**2 - d**2, 0.0, None)  # disc radius squared
    rel = tri - (centre + d[:, None] * n)[:, None, :]  # corners about the disc's centre
    # 2-D coordinates in the plane
    u = rel[:, 1] - rel[:, 0]
    u = u / np.maximum(np.linalg.norm(u, axis=1), 1e-300)[:, None]
    v = np.cross(n, u)
    x = np.stack([np.einsum("kcj,kj->kc", rel, u), np.einsum("kcj,kj->kc", rel, v)], axis=2)
    p, q = x, np.roll(x, -1, axis=1)  # (k, 3, 2) each edge p -> q
    e = q - p
    a2 = np.einsum("kci,kci->kc", e, e)
    b = np.einsum("kci,kci->kc", e, p)
    c2 = np.einsum("kci,kci->kc", p, p) - rr[:, None]
    disc = b**2 - a2 * c2
    root = np.sqrt(np.clip(disc, 0.0, None))
    safe = np.maximum(a2, 1e-300)
    t0 = np.where(disc > 0, np.clip((-b - root) / safe, 0.0, 1.0), 1.0)
    t1 = np.where(disc > 0, np.clip((-b + root) / safe, 0.0, 1.0), 1.0)
    pa, pb = p + t0[..., None] * e, p + t1[..., None] * e

    def cross(s, t):
        return s[..., 0] * t[..., 1] - s[..., 1] * t[..., 0]

    def sector(s, t):
        return 0.5 * rr[:, None] * np.arctan2(cross(s, t), np.einsum("kci,kci->kc", s, t))

    area = sector(p, pa) + 0.5 * cross(pa, pb) + sector(pb, q)
    return np.where(ok, np.abs(area.sum(axis=1)), 0.0)


def _flat_faces(mesh, f: MeshFeatures, adj, ok, smooth, fa, fb) -> np.ndarray:
    """(F,) bool: facets of two triangles or more at least FLAT_FACE_RATIO times wider
    (2 area / perimeter) than each facet they meet across a smooth edge (`adj` (A, 2) adjacent
    triangles, `ok` their rows of
    mesh.face_adjacency, `smooth` (A,) whether their edge is smooth, `fa`, `fb` their facets)."""
    n_facets = len(f.facet_normal)
    area = np.zeros(n_facets)
    np.add.at(area, f.tri_facet, np.asarray(mesh.area_faces, dtype=float)[f.tri_source])
    edge_v = np.asarray(mesh.face_adjacency_edges, dtype=np.int64).reshape(-1, 2)[ok]
    verts = np.asarray(mesh.vertices, dtype=float)
    length = np.linalg.norm(verts[edge_v[:, 0]] - verts[edge_v[:, 1]], axis=1)
    border = fa != fb
    perimeter = np.zeros(n_facets)
    np.add.at(perimeter, fa[border], length[border])
    np.add.at(perimeter, fb[border], length[border])
    width = np.divide(2.0 * area, perimeter, out=np.zeros(n_facets), where=perimeter > 0)
    pair = border & smooth
    widest = np.zeros(n_facets)  # the widest facet across a smooth edge
    np.maximum.at(widest, fa[pair], width[fb[pair]])
    np.maximum.at(widest, fb[pair], width[fa[pair]])
    # two coplanar triangles at least: a lone triangle among slivers (a noisy UV sphere's near
    # its poles, a scan's) is not a face
    count = np.bincount(f.tri_facet, minlength=n_facets)
    return (widest > 0) & (width >= FLAT_FACE_RATIO * widest) & (count >= 2)


def smooth_surface(mesh: trimesh.Trimesh, angle: float) -> SmoothSurface:
    """The (cached) smooth regions of `mesh` at dihedral angle `angle` (rad); see the module
    docstring."""
    key = ("grasp_quality.geometry.smooth_surface", float(angle))
    cached = mesh._cache[key]
    if cached is None:
        cached = _smooth(mesh, mesh_features(mesh), float(angle))
        mesh._cache[key] = cached
    return cached


def _smooth(mesh: trimesh.Trimesh, f: MeshFeatures, angle: float) -> SmoothSurface:
    n_tri = len(f.tri)
    remap = -np.ones(len(mesh.faces), dtype=np.int64)
    remap[f.tri_source] = np.arange(n_tri)
    adj = remap[np.asarray(mesh.face_adjacency, dtype=np.int64).reshape(-1, 2)]
    ok = np.all(adj >= 0, axis=1)
    adj = adj[ok]
    smooth = np.asarray(mesh.face_adjacency_angles, dtype=float)[ok] <= angle
    graph = coo_matrix(
        (np.ones(int(smooth.sum())), (adj[smooth, 0], adj[smooth, 1])), shape=(n_tri, n_tri)
    )
    _, region = connected_components(graph, directed=False)
    n_facets = len(f.facet_normal)
    facet_region = np.zeros(n_facets, dtype=np.int64)
    facet_region[f.tri_facet] = region
    # angle-weighted corner normals per (vertex, region)
    faces = np.asarray(mesh.faces, dtype=np.int64)[f.tri_source]
    t = f.tri
    e1, e2 = np.roll(t, -1, axis=1) - t, np.roll(t, 1, axis=1) - t
    cosang = np.einsum("tck,tck->tc", unit(e1), unit(e2))
    weight = np.arccos(np.clip(cosang, -1.0, 1.0))
    key = faces * (int(region.max()) + 1 if n_tri else 1) + region[:, None]
    uniq, inv = _unique_inverse(key.ravel())
    acc = np.zeros((len(uniq), 3))
    np.add.at(acc, inv, (weight[:, :, None] * f.tri_normal[:, None, :]).reshape(-1, 3))
    corner = unit(acc)[inv].reshape(n_tri, 3, 3)
    fa, fb = f.tri_facet[adj[:, 0]], f.tri_facet[adj[:, 1]]
    facet_flat = _flat_faces(mesh, f, adj, ok, smooth, fa, fb)
    # a flat face keeps its own normal at its corners: the smooth normal is constant on it
    on_flat = facet_flat[f.tri_facet]
    corner[on_flat] = f.facet_normal[f.tri_facet[on_flat]][:, None, :]
    diag = np.arange(n_facets)
    facet_adj = coo_matrix(
        (np.ones(2 * len(fa) + n_facets, bool), (np.r_[fa, fb, diag], np.r_[fb, fa, diag])),
        shape=(n_facets, n_facets),
    ).tocsr()
    # bent edges inside a region: signed dihedral angle (convex > 0), ends
    edge_v = np.asarray(mesh.face_adjacency_edges, dtype=np.int64).reshape(-1, 2)[ok]
    convex_edge = np.asarray(mesh.face_adjacency_convex, dtype=bool)[ok]
    angles = np.asarray(mesh.face_adjacency_angles, dtype=float)[ok]
    bent = smooth & (angles > 0) & (region[adj[:, 0]] == region[adj[:, 1]])
    verts = np.asarray(mesh.vertices, dtype=float)
    bend_a, bend_b = verts[edge_v[bent, 0]], verts[edge_v[bent, 1]]
    bend_angle = np.where(convex_edge[bent], angles[bent], -angles[bent])
    bend_region = region[adj[bent, 0]]
    for a in (region, facet_region, corner, facet_flat, bend_a, bend_b, bend_angle, bend_region):
        a.setflags(write=False)
    return SmoothSurface(
        angle,
        region,
        facet_region,
        corner,
        facet_flat,
        facet_adj,
        bend_a,
        bend_b,
        bend_angle,
        bend_region,
        BoxIndex(np.minimum(bend_a, bend_b), np.maximum(bend_a, bend_b)),
    )
