"""Contact location between one hand link and the object (Miller & Allen 1999, section 3.3.1).

The contact region of a link is the part of its surface within `tolerance` of the object surface
(the fingers closed to a gap in (0, tolerance]; a penetration of up to `tolerance` is accepted
too). Each independent region is classified: a point is a POINT contact (1 vertex), a segment a
LINE contact (its 2 end points), a polygon a PLANE contact (the corners of its convex hull, which
spans the same wrenches as the region). Each vertex becomes one point contact with the patch's
normal and mu (Nguyen's decomposition; `engine.patch_point_contacts`). Vertices lie on the object
surface, in the object frame (a curved region's collapsed POINT on the surface's osculating
sphere, within the mesh's sagitta plus 2 tol of the mesh: regions.py).

The normal comes from the surface that has a defined tangent plane, found by feature pairs
between the link and the object (real, sharp features only: `features.py`):

* link face on object face, parallel within `PARALLEL_ANGLE`: the overlap, clipped to the
  tolerance band (a polygon, or a segment / point where they only just overlap), object normal;
* link edge on object face (edge parallel to it): LINE, object face normal;
* object edge on link face: LINE, link face normal;
* link corner on object face: POINT, object face normal; object corner on link face: POINT, link
  face normal (only if the corner's own edges leave the face's plane: else an edge of it drapes
  over the face's boundary and is an edge crossing);
* two non-parallel edges crossing: POINT, the cross product of the edges, kept inside both edges'
  cones of face normals (an edge lying over the next face gets that face's normal); a link edge
  across a concave object edge (in the valley) touches both faces: a POINT on each, face normals;
* a corner touching an edge or a corner, and two parallel edges touching, have no tangent plane:
  dropped, and returned as `DroppedContact` with the reason.

Overlapping findings are merged: a POINT within 2 tol of a LINE or PLANE (within tol of a POINT)
whose normal is within `SAME_NORMAL_ANGLE` of its own is part of it (a corner of a face
contact), and a drop within 2 tol of any patch is left out. A segment at most 2 tol long is a
POINT at its middle. A planar region at most
`narrow_width` wide and at least `NARROW_ASPECT` times as long is a LINE along its midline: the
thin facet of a faceted cylinder stands for a line (the paper's remark on the faceted DLR palm).
A sphere shape always touches in a POINT at the object's closest point, normal from the sphere
centre to it (one per local minimum: a sphere in a concave corner touches each face).

On a tessellated curved surface the findings of one smooth region become one region
(`regions.py`); on a curved convex crease (a fine cylinder's or mug's rim: a chain of sharp edges
between the same two smooth regions) the patches of one link become one POINT where the link
touches it (`_Context._creases`).

Assumptions: link meshes are convex (boxes, prisms, convex hulls; a non-convex link mesh is
replaced by its convex hull). The object mesh is closed, outward-wound, with shared vertices, and
may be non-convex: the work is per object triangle and facet, never on its convex hull.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from grasp_quality import validate
from grasp_quality.contact.friction import friction_cone_edges
from grasp_quality.contact.regions import (
    FLAT_TURNING,
    MIN_LINE_TOLERANCES,
    SurfaceQuery,
    region_of,
    simplify_polygon,
)
from grasp_quality.defaults import (
    DEFAULT_CONE_EDGES,
    DEFAULT_CONTACT_TOLERANCE,
    DEFAULT_SMOOTH_ANGLE,
    MAX_REGION_VERTICES,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.features import (
    MeshFeatures,
    SmoothSurface,
    mesh_features,
    smooth_surface,
)
from grasp_quality.geometry.polygons import (
    clip_polygon,
    clip_segments,
    closest_on_segments,
    closest_on_triangles,
    closest_on_triangles_many,
    convex_hull_2d,
    cross,
    distance_to_patch,
    plane_basis,
    unit,
    width_and_axis,
)
from grasp_quality.model.shapes import MESH, SPHERE
from grasp_quality.status import PatchType

if TYPE_CHECKING:
    import trimesh
    from numpy.typing import ArrayLike

    from grasp_quality.model.shapes import Shape

POINT, LINE, PLANE = PatchType.POINT, PatchType.LINE, PatchType.PLANE

#: faces (and an edge and a face) closer than this to parallel (rad) are in contact as a whole
PARALLEL_ANGLE = math.radians(1.0)
#: planar regions at most this wide (m) and NARROW_ASPECT times as long are LINE contacts
NARROW_PLANE_WIDTH = 3e-3
NARROW_ASPECT = 4.0
#: lengths below this fraction of the tolerance are zero (clipping, merging, degeneracy)
EPS_FRACTION = 1e-3

#: a POINT within 2 tol of a patch whose normal is within this angle (rad) of its own is redundant
SAME_NORMAL_ANGLE = math.radians(10.0)

_COS, _SIN = math.cos(PARALLEL_ANGLE), math.sin(PARALLEL_ANGLE)
_COS_SAME = math.cos(SAME_NORMAL_ANGLE)
#: patches on a convex curved crease (a rim) are one POINT when they span at most this many
#: times its tolerance band (`_crease_point`)
CREASE_BAND = 1.5
_TYPE_ORDER = {POINT: 0, LINE: 1, PLANE: 2}


@dataclass(frozen=True, eq=False)
class ContactPatch:
    """A contact region between a link and the object; arrays read-only, object frame (m).

    link: link name; type: POINT | LINE | PLANE; vertices (k, 3) the patch corners (k = 1, 2,
    >= 3), a PLANE counter-clockwise about the normal; position (3,) centroid of the vertices;
    normal (3,) unit, into the object (a curved region's mean normal); mu: static friction
    coefficient; normals (k, 3) unit inward normal at each vertex on a curved region (None: all
    equal to `normal`; see `vertex_normals`).
    """

    link: str
    type: PatchType
    vertices: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    mu: float
    normals: np.ndarray | None = None

    @property
    def vertex_normals(self) -> np.ndarray:
        """(k, 3) unit inward normal at each vertex: its own on a curved region (`regions.py`),
        else the patch's `normal` repeated."""
        if self.normals is not None:
            return self.normals
        return np.repeat(self.normal[None], len(self.vertices), axis=0)

    def cone_edges(self, edges: int = DEFAULT_CONE_EDGES) -> np.ndarray:
        """(k, m, 3) the friction pyramid's edge forces at each of the k vertices, about each
        vertex's own normal (unit normal component; a frictionless patch repeats its normal m
        times). See `contact.friction`."""
        return friction_cone_edges(self.vertex_normals, self.mu, edges)

    @property
    def transmits_friction(self) -> bool:
        """False for a frictionless patch, whose pyramid is its normal alone."""
        return self.mu > 0.0


@dataclass(frozen=True, eq=False)
class DroppedContact:
    """An unstable contact (no tangent plane) left out of the grasp: link name, position (3,)
    on the object (object frame, m) and the reason."""

    link: str
    position: np.ndarray
    reason: str


def find_patches(
    link_name: str,
    shapes: Sequence[Shape],
    link_pose_in_object: ArrayLike,
    object_mesh: trimesh.Trimesh,
    *,
    mu: float,
    tolerance: float = DEFAULT_CONTACT_TOLERANCE,
    narrow_width: float = NARROW_PLANE_WIDTH,
    smooth_angle: float = DEFAULT_SMOOTH_ANGLE,
    max_region_vertices: int = MAX_REGION_VERTICES,
) -> tuple[list[ContactPatch], list[DroppedContact]]:
    """Contact patches of one link on the object (see the module docstring).

    link_name: str; shapes: sequence of `shapes.Shape` (kind 'mesh' or 'sphere') in the link
    frame; link_pose_in_object: (4, 4) link frame in the object frame; object_mesh:
    trimesh.Trimesh in the object frame (closed); mu: friction coefficient of the pair;
    tolerance: contact distance (m); narrow_width: planar regions narrower than this (m), and
    NARROW_ASPECT times as long, are LINE contacts (0: never); smooth_angle: object edges with
    a dihedral angle at most this (rad) are smooth, and the findings on one smooth part of the
    object form one region (0: never; `regions.py`); max_region_vertices: most vertices of a
    curved region's outline (>= 3). Mesh features are cached on the meshes (trimesh's cache;
    an object's are built at load).
    Returns (patches, dropped): lists of ContactPatch and DroppedContact, sorted by type
    (point, line, plane) and position.
    """
    pose = np.asarray(link_pose_in_object, dtype=float)
    if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
        raise GraspInputError(f"link {link_name!r}: link_pose_in_object must be a finite 4x4")
    tolerance = validate.tolerance(tolerance)
    mu = validate.coefficient(mu, f"link {link_name!r}")
    narrow_width = validate.number(narrow_width, "narrow_width", nonnegative=True)
    smooth_angle = validate.smooth_angle(smooth_angle)
    max_region_vertices = validate.region_vertices(max_region_vertices)
    obj = mesh_features(object_mesh)
    ctx = _Context(
        link_name,
        float(mu),
        float(tolerance),
        EPS_FRACTION * float(tolerance),
        float(narrow_width),
        max_region_vertices,
    )
    for i, shape in enumerate(shapes):
        frame = pose @ np.asarray(shape.origin, dtype=float)
        if shape.kind == SPHERE:
            _sphere(ctx, frame[:3, 3], float(shape.radius), obj)
        elif shape.kind == MESH and shape.mesh is not None:
            _mesh(ctx, mesh_features(shape.mesh, convex=True), frame, obj)
        else:
            raise GraspInputError(
                f"link {link_name!r}: shape {i} has kind {shape.kind!r} "
                "(expected 'mesh' with a mesh, or 'sphere')"
            )
    if smooth_angle > 0:
        ctx.smooth(obj, smooth_surface(object_mesh, smooth_angle), _link_nearest(shapes, pose))
    return ctx.results()


class _Context:
    """Collects the patches and drops of one link."""

    def __init__(self, link, mu, tol, eps, narrow, max_vertices):
        self.link, self.mu, self.tol, self.eps, self.narrow = link, mu, tol, eps, narrow
        self.max_vertices = max_vertices  # most outline vertices of a PLANE
        self.patches, self.drops, self.support = [], [], {}
        self.band = []  # object triangles (arrays of indices) that may lie within tol of the link
        self.on_facet = {}  # id of a face-face patch -> the object facet it lies on

    def add(self, kind, vertices, normal, support=None, normals=None):
        """A patch; `support` (k, 3): the region it stands for, if not its vertices; `normals`
        (k, 3): per-vertex inward normals of a curved region (`normal` is then their mean).

        A LINE no longer than MIN_LINE_TOLERANCES tolerances is a POINT at its middle: its two
        cones would be near-duplicate wrenches (a Qhull "dupridge") for no information."""
        v = np.array(vertices, dtype=float).reshape(-1, 3)
        nv = None if normals is None else unit(np.array(normals, dtype=float).reshape(-1, 3))
        if kind == LINE and np.linalg.norm(v[-1] - v[0]) <= MIN_LINE_TOLERANCES * self.tol:
            kind, v = POINT, v.mean(0, keepdims=True)
            nv = None if nv is None else unit(nv.mean(0, keepdims=True))
        if nv is not None:
            normal = nv.mean(0)
            if np.allclose(nv, nv[0], rtol=0.0, atol=1e-12):
                nv = None
        n = np.array(normal, dtype=float) / np.linalg.norm(normal)
        c = v.mean(0)
        for a in (v, n, c) + (() if nv is None else (nv,)):
            a.setflags(write=False)
        self.patches.append(ContactPatch(self.link, kind, v, c, n, self.mu, nv))
        self.support[id(self.patches[-1])] = v if support is None else support

    def add_region(self, points, normal):
        """A flat region given by points (k, 3) in the plane with `normal`: point/line/plane."""
        basis = plane_basis(normal)
        xy = (points - points[0]) @ basis.T
        hull = convex_hull_2d(xy, self.eps)
        if len(hull) == 1:
            return self.add(POINT, points[hull], normal)
        width, axis, along, across = width_and_axis(xy[hull])
        if along[1] - along[0] <= self.eps:
            return self.add(POINT, points[hull].mean(0, keepdims=True), normal)
        if width <= self.eps or (
            width <= self.narrow and along[1] - along[0] >= NARROW_ASPECT * width
        ):
            mid = 0.5 * (across[0] + across[1])
            perp = np.array([-axis[1], axis[0]])
            ends = [t * axis + mid * perp for t in along]
            return self.add(LINE, points[0] + np.array(ends) @ basis, normal, points[hull])
        if len(hull) > self.max_vertices:  # a fine mesh's curved outline (a cap's arc)
            keep = hull[simplify_polygon(xy[hull], self.max_vertices)]
            return self.add(PLANE, points[keep], normal, points[hull])
        return self.add(PLANE, points[hull], normal)

    def drop(self, position, reason, support=None):
        """A dropped contact; `support` (k, 3): the points or segment it covers."""
        p = np.array(position, dtype=float)
        p.setflags(write=False)
        self.drops.append(DroppedContact(self.link, p, reason))
        self.support[id(self.drops[-1])] = p[None] if support is None else support

    def _near(self, points, patches, normals=None):
        """(n,) whether points (n, 3) lie within 2 tol of one of `patches` (a POINT: within
        tol) whose normal is within SAME_NORMAL_ANGLE of theirs, when `normals` (n, 3)."""
        near = np.zeros(len(points), bool)
        for q in patches:
            ok = ~near if normals is None else ~near & (normals @ q.normal >= _COS_SAME)
            if ok.any():
                reach = self.tol if q.type == POINT else 2 * self.tol
                d = distance_to_patch(points[ok], self.support[id(q)], q.normal)
                near[np.flatnonzero(ok)[d <= reach]] = True
        return near

    def smooth(self, obj: MeshFeatures, surf: SmoothSurface, nearest=None):
        """Findings on one smooth part of the object become one region (see `regions.py`)."""
        if surf.angle <= 0:
            return
        alone = self._alone(obj, surf)
        if alone:  # and the POINTs such a patch holds (its outline's mesh corners): as results()
            held = [p for p in self.patches if id(p) in alone]
            points = [p for p in self.patches if p.type == POINT and id(p) not in alone]
            if points:
                pos = np.array([p.position for p in points])
                near = self._near(pos, held, np.array([p.normal for p in points]))
                gone = {id(p) for p, n in zip(points, near) if n}
                self.patches = [p for p in self.patches if id(p) not in gone]
        items = [it for it in list(self.patches) + list(self.drops) if id(it) not in alone]
        if not items:
            return
        pts = [
            np.vstack(
                [np.reshape(getattr(it, "vertices", it.position), (-1, 3)), self.support[id(it)]]
            )
            for it in items
        ]
        query = SurfaceQuery(obj, surf, np.vstack(pts), self.tol)
        if len(query.cand) == 0:
            return
        query.batch(np.vstack(pts + [np.reshape(it.position, (1, 3)) for it in items]))
        # a finding's smooth region is the one at its middle (a line across a cylinder's side
        # may end on the sharp rim); its facets are the ones its points touch in that region
        facets, region, touched, on_flat = [], [], [], []
        for it, p in zip(items, pts):
            core = np.reshape(it.position, (1, 3))
            at = query.touched(core[0], self.eps)
            r = np.unique(surf.tri_region[at])
            on_flat.append(
                isinstance(it, ContactPatch)
                and len(at) > 0
                and bool(surf.facet_flat[obj.tri_facet[at]].all())
            )
            tris = np.unique(np.concatenate([query.touched(x, self.eps) for x in p]))
            if len(r) == 1:
                tris = tris[surf.tri_region[tris] == r[0]]
            touched.append(tris)
            facets.append(np.unique(obj.tri_facet[tris]))
            region.append(int(r[0]) if len(r) == 1 and len(tris) else -1)
        # a drop is eligible only on a smooth edge or corner (two facets or more of one region)
        eligible = [
            region[i] >= 0 and (isinstance(it, ContactPatch) or len(facets[i]) > 1)
            for i, it in enumerate(items)
        ]
        remove = set()
        idx = np.flatnonzero(eligible)
        # one group: same region, facets the same or adjacent (transitively), or joined through
        # the link's tolerance band
        regions = np.asarray(region, dtype=np.int64)[idx]
        label = _linked_groups([facets[i] for i in idx], regions, surf.facet_adjacency)
        if len(np.unique(label)) > len(np.unique(regions)):  # apart on one region
            parts = self._band_parts(obj, surf, [facets[i] for i in idx])
            if parts is not None:
                label = _joined(label, _linked_groups(parts, regions, None))
        work = []  # the groups left to make regions of
        curved = []  # the POINTs made of curved regions' findings
        for members in (idx[label == g].tolist() for g in np.unique(label)):
            flat = [i for i in members if on_flat[i]]
            if flat and len(flat) == len(members):
                continue  # a flat face's patches (their corners may touch its fillets)
            if not flat:
                work.append(members)
                continue
            # a flat face (between tangent fillets) and its neighbours: the face's patches as
            # found; the rest, each connected part on its own (a pad overhanging two opposite
            # fillets), is the tolerance band on a fillet at the face's edge, part of the face
            # contact when the face part is the wider (a pad laid on the face), else a region
            # of its own (a pad tilted on to the fillet)
            face = [items[i] for i in flat]
            # findings within the face's patches (their corners, on the face's border) are
            # part of them
            rest = [i for i in members if not on_flat[i]]
            inside = {i for i in rest if self._near(pts[i], face).all()}
            remove.update(id(items[i]) for i in inside)
            rest = [i for i in rest if i not in inside]
            if not rest:
                continue
            normal = unit(np.sum([it.normal for it in face], axis=0))
            wide = _narrow_width(np.vstack([pts[i] for i in flat]), normal, self.eps)
            part_of = _linked_groups(
                [facets[i] for i in rest],
                np.asarray([region[i] for i in rest], dtype=np.int64),
                surf.facet_adjacency,
            )
            for g2 in np.unique(part_of):
                part = [rest[k] for k in np.flatnonzero(part_of == g2)]
                band = _narrow_width(np.vstack([pts[i] for i in part]), normal, self.eps)
                if wide > 2.0 * band:
                    remove.update(id(items[i]) for i in part)
                else:
                    work.append(part)
        for members in work:
            P = np.vstack([pts[i] for i in members])
            tris = np.unique(np.concatenate([touched[i] for i in members]))
            has_drop = any(not isinstance(items[i], ContactPatch) for i in members)
            # flat where the smooth surface is one plane: every corner normal of the touched
            # triangles is within FLAT_TURNING of their mean (a box face at any tessellation)
            cn = surf.corner_normal[tris].reshape(-1, 3)
            if not has_drop and np.min(cn @ unit(cn.sum(0))) >= math.cos(FLAT_TURNING):
                continue  # flat: the patches as found
            kind, verts, normals = region_of(
                P,
                query,
                self.tol,
                self.eps,
                self.narrow,
                NARROW_ASPECT,
                self.max_vertices,
                region[members[0]],
                nearest,
            )
            remove.update(id(items[i]) for i in members)
            self.add(PatchType(kind), verts, normals.mean(0), P, normals)
            if self.patches[-1].type == POINT:
                curved.append(self.patches[-1])
        on_crease = [
            i for i, it in enumerate(items) if region[i] < 0 and isinstance(it, ContactPatch)
        ]
        if on_crease and nearest is not None:
            remove |= self._creases(
                obj,
                surf,
                [items[i] for i in on_crease],
                [pts[i] for i in on_crease],
                nearest,
                remove,
            )
            remove |= self._held_by_rim(obj, [items[i] for i in on_crease], curved, remove)
        if remove:
            self.patches = [p for p in self.patches if id(p) not in remove]
            self.drops = [d for d in self.drops if id(d) not in remove]

    def _alone(self, obj: MeshFeatures, surf: SmoothSurface) -> set:
        """Ids of the face-face patches on a facet that is a smooth region of its own (a
        cylinder's cap, a box's face), their middle farther than tol from its edges: flat, so
        kept as found by `smooth` in any case, and left out of it (a pad on the cap of a
        50,000-section cylinder, a fan of 50,000 slivers, cost seconds of closest-point
        queries for nothing)."""
        if not self.on_facet:
            return set()
        size = np.bincount(surf.facet_region, minlength=int(surf.facet_region.max()) + 1)
        out = set()
        for p in self.patches:
            f = self.on_facet.get(id(p))
            if f is None or size[surf.facet_region[f]] != 1:
                continue
            own = np.flatnonzero((obj.edge_facets == f).any(axis=1))
            a, b = obj.vertices[obj.edges[own, 0]], obj.vertices[obj.edges[own, 1]]
            c = np.asarray(p.position, dtype=float)
            if (
                not len(own)
                or np.min(np.linalg.norm(closest_on_segments(c, a, b) - c, axis=1)) > self.tol
            ):
                out.add(id(p))
        return out

    def _held_by_rim(self, obj: MeshFeatures, on_crease, curved, removed) -> set:
        """Ids of the POINTs of `curved` (made of a curved region's findings) within tol of a
        POINT of `on_crease` left as found on a convex sharp edge (a link edge crossing a
        cylinder's rim: the edges' crossing, with their cross product as normal), with a
        normal on the same side: one contact, the rim's (a link corner just past the rim, on
        the side, is part of it; at 512 to 2,048 sections it was a second POINT and the hull
        volume +34 %, at 8,192 the rim's POINT alone). `removed`: ids already replaced."""
        rim = []
        for p in on_crease:
            if p.type != POINT or id(p) in removed:
                continue
            v = p.vertices[0]
            near = obj.edge_index.overlapping(v - self.eps, v + self.eps)
            a, b = obj.vertices[obj.edges[near, 0]], obj.vertices[obj.edges[near, 1]]
            hit = near[np.linalg.norm(closest_on_segments(v, a, b) - v, axis=1) <= self.eps]
            if len(hit) and obj.edge_convex[hit].all():
                rim.append(p)
        return {
            id(q)
            for q in curved
            if id(q) not in removed
            and any(
                np.linalg.norm(q.vertices[0] - r.vertices[0]) <= self.tol
                and float(q.normal @ r.normal) > 0.0
                for r in rim
            )
        }

    def _band_parts(self, obj: MeshFeatures, surf: SmoothSurface, facets: list):
        """Per finding (its facets: arrays of facet indices), the parts of the link's tolerance
        band it touches (an array of part labels, maybe empty); None without a band.

        The band is the object facets near the link (`band`: the triangles that the link's
        faces and the triangle's plane do not separate by more than tol, or within tol of a
        sphere shape), in parts joined across shared edges within one smooth region, flat faces
        left out (each side of one is its own part: `smooth`). The feature pairs find a contact
        only where a link face is parallel to a facet, or on a sharp edge; on a very fine curved
        mesh sharp edges are rounding noise (a cylinder of 50,000 sections stored in float32:
        dihedral angles over 1e-3 rad among ones of 1e-4), whose findings lie across the band
        from the parallel facets, with no finding on the facets between. Through the band they
        are one contact, as on a coarser mesh."""
        if not self.band:
            return None
        band = np.unique(obj.tri_facet[np.concatenate(self.band)])
        band = band[~surf.facet_flat[band]]
        if len(band) < 2:
            return None
        sub = surf.facet_adjacency[band][:, band].tocoo()
        same = surf.facet_region[band[sub.row]] == surf.facet_region[band[sub.col]]
        graph = coo_matrix(
            (np.ones(int(same.sum())), (sub.row[same], sub.col[same])), shape=(len(band),) * 2
        )
        _, part = connected_components(graph, directed=False)
        return [np.unique(part[np.searchsorted(band, f[np.isin(f, band)])]) for f in facets]

    def _creases(self, obj, surf, items, pts, nearest, replaced=frozenset()):
        """Patches on one curved convex crease of the object become one POINT; returns the ids
        of the patches replaced.

        A crease is a chain of sharp edges between the same two smooth regions (a cylinder's or
        a mug's rim at any number of sections). A convex link on a crease that bends away from
        it (its curvature towards the inside of the contact normal) touches it at one point,
        but the feature pairs give a point or a line at every mesh vertex or edge within the
        tolerance band. Patches whose points all lie within eps of crease edges of one region
        pair, joined through a crease edge that points of both lie on, with normals within
        SAME_NORMAL_ANGLE, are one contact when the crease turns there by more than
        FLAT_TURNING (`_crease_point`): a POINT at the patches' points nearest to the link
        (their mean, moved onto the nearest of their crease edges), with their mean normal, if
        the link is within tol of it (else they are separate contacts: two shapes of the link,
        a rim with a dent). Such POINTs within tol of each other, and any other POINT of the
        link within tol with a normal on the same side (not among `replaced`, the ids of
        patches the smooth regions already replaced), are one POINT with their mean normal. A
        straight crease (a box's edge) and a concave one keep the patches as found.
        """
        n_regions = int(surf.facet_region.max(initial=0)) + 1
        fr = surf.facet_region
        every = np.vstack(pts)
        near = obj.edge_index.overlapping(every.min(0) - self.eps, every.max(0) + self.eps)
        if not len(near):
            return set()
        ra, rb = fr[obj.edge_facets[near, 0]], fr[obj.edge_facets[near, 1]]
        crease = ra != rb
        near = near[crease]
        pair_of = (np.minimum(ra, rb) * n_regions + np.maximum(ra, rb))[crease]
        if not len(near):
            return set()
        A, B = obj.vertices[obj.edges[near, 0]], obj.vertices[obj.edges[near, 1]]
        on = np.zeros((len(every), len(near)), bool)  # point within eps of crease edge
        for s0 in range(0, len(every), 256):
            chunk = every[s0 : s0 + 256]
            q = closest_on_segments(chunk, A, B)  # (points, edges, 3)
            on[s0 : s0 + 256] = np.linalg.norm(q - chunk[:, None, :], axis=2) <= self.eps
        starts = np.cumsum([0] + [len(p) for p in pts[:-1]])
        all_on = np.logical_and.reduceat(on.any(axis=1), starts)
        item_edges = np.logical_or.reduceat(on, starts, axis=0)
        keep, pairs, edges = [], [], []
        for k in np.flatnonzero(all_on):  # every point on a crease edge
            hit = np.flatnonzero(item_edges[k])
            if np.any(pair_of[hit] != pair_of[hit[0]]):
                continue  # on a corner of two creases
            keep.append(int(k))
            edges.append(near[hit])
            pairs.append(int(pair_of[hit[0]]))
        if not keep:
            return set()
        # joined through a crease edge that points of both lie on
        label = _linked_groups(edges, np.asarray(pairs, dtype=np.int64), None)
        removed, made = set(), set()
        for g in np.unique(label):
            members = np.flatnonzero(label == g)
            found = []  # (point, patch indices, normal) of each normal cluster's crease POINT
            for cluster in _normal_clusters([items[keep[m]].normal for m in members]):
                group = [keep[m] for m in members[cluster]]
                if len(group) == 1 and items[group[0]].type == POINT:
                    continue
                own = np.unique(np.concatenate([edges[m] for m in members[cluster]]))
                normal = unit(np.sum([items[i].normal for i in group], axis=0))
                P = np.unique(np.vstack([pts[i] for i in group]), axis=0)
                if not _crease_point(obj, own, fr, normal, P, self.tol):
                    continue
                gap = np.linalg.norm(nearest(P) - P, axis=1)
                c = P[gap <= gap.min() + self.eps].mean(0)
                a, b = obj.vertices[obj.edges[own, 0]], obj.vertices[obj.edges[own, 1]]
                on_edges = closest_on_segments(c, a, b)
                c = on_edges[np.argmin(np.linalg.norm(on_edges - c, axis=1))]
                if np.linalg.norm(nearest(c) - c) > self.tol:
                    continue  # the link is not there: separate contacts (two shapes, a dent)
                found.append((c, group, normal))
            # clusters whose POINTs are within tol of each other are one contact, and so is a
            # POINT of the link found on either side within tol of it (a fine rim's patches
            # with the flat side's normal and with the curved side's): one POINT, the mean
            # normal of all their patches
            while found:
                c, group, _ = found.pop(0)
                n0 = unit(np.sum([items[i].normal for i in group], axis=0))

                def joins(point, normal, c=c, n0=n0):  # the same place, the same side
                    return np.linalg.norm(point - c) <= self.tol and float(normal @ n0) > 0.0

                same = [f for f in found if joins(f[0], f[2])]
                found = [f for f in found if not joins(f[0], f[2])]
                group = [items[i] for i in group + [i for _, gr, _ in same for i in gr]]
                taken = {id(it) for it in group} | removed | made | set(replaced)
                group += [
                    p
                    for p in self.patches
                    if p.type == POINT and id(p) not in taken and joins(p.vertices[0], p.normal)
                ]
                normal = unit(np.sum([it.normal for it in group], axis=0))
                P = np.unique(np.vstack([self.support[id(it)] for it in group]), axis=0)
                removed.update(id(it) for it in group)
                self.add(POINT, c[None], normal, P)
                made.add(id(self.patches[-1]))
        return removed

    def results(self):
        """Sorted patches and drops. A POINT that a higher-dimensional patch (or another POINT)
        with about the same normal already holds is left out (a face contact's corner); so is a
        drop within 2 tol of any patch (a corner of a face contact is not unstable) or within
        tol of another drop (the end of a parallel-edge contact)."""
        kept = [p for p in self.patches if p.type != POINT]
        points = [p for p in self.patches if p.type == POINT]
        if points:
            pos = np.array([p.position for p in points])
            nrm = np.array([p.normal for p in points])
            redundant = self._near(pos, kept, nrm)
            accepted = []
            for i, p in enumerate(points):
                if not (redundant[i] or self._near(pos[i : i + 1], accepted, nrm[i : i + 1])[0]):
                    accepted.append(p)
            kept += accepted
        drops = []
        if self.drops:  # segments (parallel edges) first: they hold their ends
            order = sorted(self.drops, key=lambda d: -len(self.support[id(d)]))
            far = ~self._near(np.array([d.position for d in order]), kept)
            for d, ok in zip(order, far):
                if ok and not any(
                    distance_to_patch(d.position[None], self.support[id(e)], np.zeros(3))[0]
                    <= self.tol
                    for e in drops
                ):
                    drops.append(d)
        patches = sorted(kept, key=lambda p: (_TYPE_ORDER[p.type], tuple(np.round(p.position, 9))))
        drops.sort(key=lambda d: (d.reason, tuple(np.round(d.position, 9))))
        return patches, drops


def _narrow_width(points: np.ndarray, normal: np.ndarray, eps: float) -> float:
    """Least width (m) of points (n, 3) projected on the plane with `normal` (3,)."""
    xy = points @ plane_basis(normal).T
    hull = convex_hull_2d(xy, eps)
    return float(width_and_axis(xy[hull])[0]) if len(hull) >= 3 else 0.0


def _linked_groups(sets, region, adjacency) -> np.ndarray:
    """(n,) a group label per finding (the smallest index in its group): findings with integer
    arrays `sets` (n arrays: facets, or vertices) are linked when they share a `region` (n,)
    and an element of one is an element of the other or adjacent to it (`adjacency`, a CSR
    matrix with the diagonal set, e.g. `SmoothSurface.facet_adjacency`; None: only the same
    element); groups are the linked findings' connected components.

    A graph of the findings and the (region, element) pairs they touch, joined where two
    touched elements of one region are adjacent: its components are the groups, at a cost
    linear in what the findings touch (every finding at a cone's apex touches all of its
    thousands of facets: linking findings pair by pair took findings^2 x facets, 25 GB)."""
    n = len(sets)
    region = np.asarray(region, dtype=np.int64)
    lens = np.array([len(f) for f in sets], dtype=np.int64)
    if n == 0 or not lens.sum():
        return np.arange(n)
    mine = np.concatenate([np.asarray(f, dtype=np.int64) for f in sets])
    owner = np.repeat(np.arange(n), lens)
    width = int(mine.max()) + 1
    nodes, node = np.unique((region[owner] - region.min()) * width + mine, return_inverse=True)
    rows, cols = [owner], [n + node]
    if adjacency is not None and len(nodes) > 1:
        element, where = nodes % width, nodes // width
        sub = adjacency[element][:, element].tocoo()
        same = where[sub.row] == where[sub.col]
        rows.append(n + sub.row[same])
        cols.append(n + sub.col[same])
    r, c = np.concatenate(rows), np.concatenate(cols)
    size = n + len(nodes)
    graph = coo_matrix((np.ones(len(r)), (r, c)), shape=(size, size))
    _, comp = connected_components(graph, directed=False)
    first = np.full(int(comp.max()) + 1, n)
    np.minimum.at(first, comp[:n], np.arange(n))
    return first[comp[:n]]


def _joined(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,) group labels (the smallest index in each group) of the union of two groupings `a`,
    `b` (n,) given as labels."""
    n = len(a)
    if not n:
        return a
    rows = np.r_[np.arange(n), np.arange(n)]
    graph = coo_matrix((np.ones(2 * n), (rows, np.r_[a, b])), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    first = np.full(int(comp.max()) + 1, n)
    np.minimum.at(first, comp, np.arange(n))
    return first[comp]


def _normal_clusters(normals) -> list[np.ndarray]:
    """Indices of `normals` (unit, n) in clusters: each joins the first cluster whose first
    normal is within SAME_NORMAL_ANGLE of its own, else starts one."""
    heads, clusters = [], []
    for i, n in enumerate(normals):
        for h, c in zip(heads, clusters):
            if float(np.dot(h, n)) >= _COS_SAME:
                c.append(i)
                break
        else:
            heads.append(np.asarray(n))
            clusters.append([i])
    return [np.array(c) for c in clusters]


def _crease_point(obj: MeshFeatures, own, region, normal, points, tol: float) -> bool:
    """Whether patches at `points` (k, 3) on the crease through sharp edges `own` (of one
    region pair; `region` the facets' smooth regions) are one point contact with `normal`: the
    crease bends towards the inside of `normal` (into the object: convex as seen from the link)
    at every crease vertex of `own`, with a curvature whose tolerance band,
    2 sqrt(2 tol / kappa), holds the points' extent along it (CREASE_BAND times: a coarse rim's
    chords), and turns over that extent by more than FLAT_TURNING. The curvature at a crease
    vertex is its turning over the shorter of its two crease edges (median over the vertices of
    `own`); a straight crease (a box's edge, a capsule's straight side between its curved ends:
    its points reach farther than that band) keeps its patches."""
    verts = np.unique(obj.edges[own])
    lo, hi = obj.vertices[verts].min(0), obj.vertices[verts].max(0)
    span = float(np.max(np.linalg.norm(np.diff(obj.vertices[obj.edges[own]], axis=1), axis=2)))
    cand = obj.edge_index.overlapping(lo - span, hi + span)
    pair = np.sort(region[obj.edge_facets[own[0]]])
    cand = cand[np.all(np.sort(region[obj.edge_facets[cand]], axis=1) == pair, axis=1)]
    ce = obj.edges[cand]
    kappa = []
    for v in verts:
        at = np.flatnonzero((ce == v).any(axis=1))
        if len(at) != 2:
            continue  # the crease ends here, or branches
        u, w = (int(e[0] if e[1] == v else e[1]) for e in ce[at])
        a = obj.vertices[v] - obj.vertices[u]
        b = obj.vertices[w] - obj.vertices[v]
        la, lb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
        if la <= 0 or lb <= 0:
            continue
        turn = b / lb - a / la  # towards the centre of curvature
        angle = math.acos(max(-1.0, min(1.0, float(a @ b) / (la * lb))))
        if angle > 0 and float(turn @ normal) <= 0:
            return False  # concave here (a dent, the inside of a rim)
        kappa.append(angle / min(la, lb))
    if not kappa or float(np.median(kappa)) <= 0:
        return False  # straight here
    k = float(np.median(kappa))
    axis = obj.vertices[obj.edges[own, 1]] - obj.vertices[obj.edges[own, 0]]
    axis = unit(np.sum(axis * np.sign(axis @ axis[0])[:, None], axis=0))
    extent = float(np.ptp(points @ axis))
    if k * extent <= FLAT_TURNING:
        return False  # flat over the points' extent: the patches as found
    return extent <= CREASE_BAND * 2.0 * math.sqrt(2.0 * tol / k)


def _link_nearest(shapes, pose):
    """The function p (3,) or (n, 3) -> the link's closest point(s) (same shape) to p, object
    frame (its convex shapes placed at `pose`; placed on the first call)."""
    parts = []

    def place():
        for shape in shapes:
            frame = pose @ np.asarray(shape.origin, dtype=float)
            if shape.kind == SPHERE:
                parts.append(("s", frame[:3, 3], float(shape.radius)))
            elif shape.mesh is not None:
                t = mesh_features(shape.mesh, convex=True).tri
                parts.append(("m", t @ frame[:3, :3].T + frame[:3, 3], None))

    def nearest(p):
        if not parts:
            place()
        pts = np.asarray(p, dtype=float).reshape(-1, 3)
        best = np.zeros_like(pts)
        bd = np.full(len(pts), math.inf)
        for kind, g, r in parts:
            if kind == "s":
                v = pts - g
                d = np.linalg.norm(v, axis=1)
                q = np.where(d[:, None] > 0, g + r * v / np.where(d > 0, d, 1.0)[:, None], g)
            else:
                qs = closest_on_triangles_many(pts, g[:, 0], g[:, 1], g[:, 2])  # (n, T, 3)
                k = np.argmin(np.linalg.norm(qs - pts[:, None, :], axis=2), axis=1)
                q = qs[np.arange(len(pts)), k]
            dq = np.linalg.norm(q - pts, axis=1)
            better = dq < bd
            best[better], bd[better] = q[better], dq[better]
        return best.reshape(np.shape(p))

    return nearest


def _sphere(ctx, centre, radius, obj: MeshFeatures):
    tol = ctx.tol
    lo, hi = centre - radius - tol, centre + radius + tol
    tris = obj.tri_index.overlapping(lo, hi)
    if len(tris) == 0:
        return
    t = obj.tri[tris]
    q = closest_on_triangles(centre, t[:, 0], t[:, 1], t[:, 2])
    dist = np.linalg.norm(q - centre, axis=1)
    gap = dist - radius
    ctx.band.append(tris[np.abs(gap) <= tol])
    merge = 1.5 * math.sqrt(2.0 * radius * tol) + tol  # the cap within tol of a plane
    kept = []
    for k in np.argsort(gap, kind="stable"):
        if abs(gap[k]) > tol or dist[k] <= 0:
            continue
        if all(np.linalg.norm(q[k] - q[j]) > merge for j in kept):
            kept.append(k)
            ctx.add(POINT, q[k : k + 1], (q[k] - centre) / dist[k])


def _mesh(ctx, link: MeshFeatures, frame, obj: MeshFeatures):
    """All feature pairs of one convex link mesh placed at `frame` (4, 4) against the object."""
    tol = ctx.tol
    rot, trans = frame[:3, :3], frame[:3, 3]
    V = link.vertices @ rot.T + trans
    lo, hi = V.min(0) - tol, V.max(0) + tol
    tris = obj.tri_index.overlapping(lo, hi)
    if len(tris) == 0:
        return
    L = _Placed(link, V, rot, trans)
    # separating planes: a triangle whose plane has the whole link more than tol on one side,
    # or whose corners are all more than tol outside one link face, is out of reach
    m = obj.tri_normal[tris]
    dm = np.einsum("ij,ij->i", m, obj.tri[tris, 0])
    D = V @ m.T - dm  # (V, Tc) link vertex heights
    near = (D.min(0) <= tol) & (D.max(0) >= -tol)
    near &= ~np.any(np.all(obj.tri[tris] @ L.nF.T - L.dF > tol, axis=1), axis=1)
    if not near.any():
        return
    tris, m, dm, D = tris[near], m[near], dm[near], D[:, near]
    ctx.band.append(tris)
    ow = obj.vertices
    oe = obj.edges
    # object edges and corners within the link's box first (a fine mesh has many), then the
    # ones not more than tol outside one link face
    box = obj.edge_index.overlapping(lo, hi)
    s0, s1 = ow[oe[box, 0]] @ L.nF.T - L.dF, ow[oe[box, 1]] @ L.nF.T - L.dF
    o_sharp = box[~np.any((s0 > tol) & (s1 > tol), axis=1)]
    o_edges = o_sharp[obj.edge_convex[o_sharp]]
    cbox = obj.corner_index.overlapping(lo, hi)
    o_corners = cbox[~np.any(ow[obj.corners[cbox]] @ L.nF.T - L.dF > tol, axis=1)]
    flat = _face_face(ctx, L, obj, tris, m, dm, D)
    _link_edge_on_face(ctx, L, obj, tris, m, dm, D)
    _object_edge_on_face(ctx, L, obj, o_edges)
    v_touch = _link_corner_on_face(ctx, L, obj, tris, m, D)
    w_touch = _object_corner_on_face(ctx, L, obj, o_corners)
    _edge_edge(ctx, L, obj, o_sharp, flat)
    _corner_drops(ctx, L, obj, o_edges, o_corners, v_touch, w_touch)


class _Placed:
    """A link mesh's features moved into the object frame."""

    def __init__(self, f: MeshFeatures, V, rot, trans):
        self.f, self.V = f, V
        self.nF = f.facet_normal @ rot.T
        self.dF = np.einsum("ij,ij->i", self.nF, V[f.facet_loop[:, 0]])
        self.side_n = f.facet_side_normal @ rot.T
        self.side_off = f.facet_side_offset + self.side_n @ trans
        self.E0, self.E1 = V[f.edges[:, 0]], V[f.edges[:, 1]]
        self.Ed = self.E1 - self.E0
        self.El = np.linalg.norm(self.Ed, axis=1)
        self.Eu = self.Ed / self.El[:, None]
        self.C = V[f.corners]


def _slab(n, d, tol):
    """The halfspaces -tol <= p . n - d <= tol: normals (..., 2, 3) and offsets (..., 2) for
    normals n (..., 3) and offsets d (...)."""
    n, d = np.asarray(n, dtype=float), np.asarray(d, dtype=float)
    return np.stack([n, -n], axis=-2), np.stack([d + tol, tol - d], axis=-1)


def _padded(values, index):
    """values[index] for an index array padded with -1, and the mask of real entries."""
    return values[np.maximum(index, 0)], index >= 0


def _face_face(ctx, L, obj, tris, m, dm, D):
    f = L.f
    near = (L.nF @ m.T) <= -_COS
    heights = D[f.facet_loop]  # (F, K, Tc)
    near &= (heights.min(1) <= ctx.tol) & (heights.max(1) >= -ctx.tol)
    groups = defaultdict(list)
    for i, j in zip(*np.nonzero(near)):
        t = tris[j]
        sn, so = _slab(m[j], dm[j], ctx.tol)
        poly = clip_polygon(
            L.V[f.facet_loop[i, : f.facet_loop_len[i]]],
            np.vstack([sn, obj.tri_side_normal[t]]),
            np.r_[so, obj.tri_side_offset[t]],
        )
        if len(poly):
            groups[(i, obj.tri_facet[t])].append(poly - np.outer(poly @ m[j] - dm[j], m[j]))
    flat = np.zeros((len(L.nF), len(obj.facet_normal)), bool)  # (link facet, object facet)
    for (i, facet), pieces in sorted(groups.items()):
        flat[i, facet] = True
        normal = -obj.facet_normal[facet]
        # convex facet: its overlap with the (convex) link face is one convex region
        comps = [pieces] if obj.facet_convex[facet] else _components(pieces, ctx.eps)
        for comp in comps:
            ctx.add_region(np.vstack(comp), normal)
            ctx.on_facet[id(ctx.patches[-1])] = int(facet)
    return flat


def _components(pieces, eps):
    """Groups of the convex pieces (each (k, 3)) of one region that share a vertex: the pieces of
    one link face clipped to the triangles of one (conforming) facet meet at the points where
    the face crosses the triangles' common edges."""
    owner = np.repeat(np.arange(len(pieces)), [len(p) for p in pieces])
    pts = np.vstack(pieces)
    diff = pts[:, None, :] - pts[None, :, :]
    a, b = np.nonzero(np.einsum("ijk,ijk->ij", diff, diff) <= (2 * eps) ** 2)
    parent = list(range(len(pieces)))

    def find(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for i, j in zip(owner[a], owner[b]):
        ri, rj = find(i), find(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    comps = defaultdict(list)
    for i, p in enumerate(pieces):
        comps[find(i)].append(p)
    return list(comps.values())


def _link_edge_on_face(ctx, L, obj, tris, m, dm, D):
    f = L.f
    par = np.abs(L.Eu @ m.T) <= _SIN  # (E, Tc)
    par &= ~np.any(L.nF[f.edge_facets] @ m.T <= -_COS, axis=1)
    d0, d1 = D[f.edges[:, 0]], D[f.edges[:, 1]]
    par &= (np.minimum(d0, d1) <= ctx.tol) & (np.maximum(d0, d1) >= -ctx.tol)
    groups = defaultdict(list)
    e, j = np.nonzero(par)
    if len(e):
        t = tris[j]
        sn, so = _slab(m[j], dm[j], ctx.tol)
        normals = np.concatenate([sn, obj.tri_side_normal[t]], axis=1)
        offsets = np.concatenate([so, obj.tri_side_offset[t]], axis=1)
        t0, t1, ok = clip_segments(L.E0[e], L.E1[e], normals, offsets)
        for k in np.flatnonzero(ok):
            groups[(int(e[k]), int(obj.tri_facet[t[k]]))].append((float(t0[k]), float(t1[k])))
    for (e, facet), spans in sorted(groups.items()):
        n, d = obj.facet_normal[facet], obj.facet_offset[facet]
        gap = ctx.eps / L.El[e]
        for t0, t1 in _merge_intervals(spans, gap):
            ends = L.E0[e] + np.outer([t0, t1], L.Ed[e])
            ends -= np.outer(ends @ n - d, n)
            if (t1 - t0) * L.El[e] <= ctx.eps:
                ctx.add(POINT, ends.mean(0, keepdims=True), -n)
            else:
                ctx.add(LINE, ends, -n)


def _merge_intervals(spans, gap):
    out = []
    for t0, t1 in sorted(spans):
        if out and t0 <= out[-1][1] + gap:
            out[-1][1] = max(out[-1][1], t1)
        else:
            out.append([t0, t1])
    return out


def _object_edge_on_face(ctx, L, obj, o_edges):
    if len(o_edges) == 0:
        return
    ow = obj.vertices
    P0, P1 = ow[obj.edges[o_edges, 0]], ow[obj.edges[o_edges, 1]]
    u = unit(P1 - P0)
    par = np.abs(u @ L.nF.T) <= _SIN  # (Eo, F)
    par &= ~np.any(obj.facet_normal[obj.edge_facets[o_edges]] @ L.nF.T <= -_COS, axis=1)
    s0, s1 = P0 @ L.nF.T - L.dF, P1 @ L.nF.T - L.dF
    par &= (np.minimum(s0, s1) <= ctx.tol) & (np.maximum(s0, s1) >= -ctx.tol)
    k, i = np.nonzero(par)
    if not len(k):
        return
    sn, so = _slab(L.nF[i], L.dF[i], ctx.tol)
    normals = np.concatenate([sn, L.side_n[i]], axis=1)
    offsets = np.concatenate([so, L.side_off[i]], axis=1)
    t0, t1, ok = clip_segments(P0[k], P1[k], normals, offsets)
    for r in np.flatnonzero(ok):
        ends = P0[k[r]] + np.outer([t0[r], t1[r]], P1[k[r]] - P0[k[r]])
        if np.linalg.norm(ends[1] - ends[0]) <= ctx.eps:
            ctx.add(POINT, ends.mean(0, keepdims=True), L.nF[i[r]])
        else:
            ctx.add(LINE, ends, L.nF[i[r]])


def _leaving(vertices, corners, far, normals):
    """(C, N) whether every sharp edge from each corner (C,) leaves the plane with each of
    `normals` (N, 3) on its positive side (within PARALLEL_ANGLE): a corner, not an edge
    draped over the plane's boundary, touches the plane."""
    d, real = _padded(vertices, far)
    d = unit(d - vertices[corners][:, None, :])  # (C, K, 3)
    return np.all((d @ normals.T >= -_SIN) | ~real[:, :, None], axis=1)


def _link_corner_on_face(ctx, L, obj, tris, m, D):
    """Link corners on object faces; returns (C,) whether each corner touches any face."""
    f = L.f
    h = D[f.corners]  # (C, Tc)
    side = np.einsum("ck,tsk->cts", L.C, obj.tri_side_normal[tris]) - obj.tri_side_offset[tris]
    touch = np.all(side <= ctx.eps, axis=2) & (np.abs(h) <= ctx.tol)
    touch &= _leaving(L.V, f.corners, f.corner_far, m)
    seen = set()
    for c, j in zip(*np.nonzero(touch)):
        facet = obj.tri_facet[tris[j]]
        if (c, facet) in seen:
            continue
        seen.add((c, facet))
        ctx.add(POINT, (L.C[c] - h[c, j] * m[j])[None], -obj.facet_normal[facet])
    return touch.any(1)


def _object_corner_on_face(ctx, L, obj, o_corners):
    """Object corners on link faces; returns (Cw,) whether each corner touches any link face."""
    if len(o_corners) == 0:
        return np.zeros(0, bool)
    W = obj.vertices[obj.corners[o_corners]]
    s = W @ L.nF.T - L.dF  # (Cw, F)
    side = np.einsum("ck,fsk->cfs", W, L.side_n) - L.side_off
    touch = np.all(side <= ctx.eps, axis=2) & (np.abs(s) <= ctx.tol)
    touch &= _leaving(obj.vertices, obj.corners[o_corners], obj.corner_far[o_corners], L.nF)
    for c, i in zip(*np.nonzero(touch)):
        ctx.add(POINT, W[c : c + 1], L.nF[i])
    return touch.any(1)


def _edge_edge(ctx, L, obj, o_edges, flat):
    """Link edges crossing object edges. Across a convex edge: a POINT with the cross-product
    normal; across a concave edge (the link edge lies in the valley): a POINT on each of its two
    faces, with the face's normal. Parallel edges touching along a convex edge: dropped.
    `flat` (F_link, F_object): facet pairs in face contact, whose edges' crossings it holds."""
    if len(o_edges) == 0:
        return
    f, tol, eps = L.f, ctx.tol, ctx.eps
    ow = obj.vertices
    P0 = ow[obj.edges[o_edges, 0]]
    d2 = ow[obj.edges[o_edges, 1]] - P0
    lo = np.linalg.norm(d2, axis=1)
    uo = d2 / lo[:, None]
    convex = obj.edge_convex[o_edges]
    d1, ll = L.Ed, L.El
    r = L.E0[:, None, :] - P0[None, :, :]  # (E, Eo, 3)
    a, e = (ll**2)[:, None], (lo**2)[None, :]
    b = d1 @ d2.T
    c = np.einsum("ik,ijk->ij", d1, r)
    g = np.einsum("jk,ijk->ij", d2, r)
    sin = np.sqrt(np.maximum(0.0, 1.0 - (L.Eu @ uo.T) ** 2))
    crossing = sin > _SIN
    den = np.where(crossing, a * e - b * b, 1.0)
    s = (b * g - c * e) / den
    t = (a * g - b * c) / den
    crossing &= (s * ll[:, None] > eps) & ((1 - s) * ll[:, None] > eps)
    crossing &= (t * lo[None, :] > eps) & ((1 - t) * lo[None, :] > eps)
    gap = r + s[:, :, None] * d1[:, None, :] - t[:, :, None] * d2[None, :, :]
    crossing &= np.einsum("ijk,ijk->ij", gap, gap) <= tol * tol
    if flat.any():  # a face contact's boundary
        ef, of = f.edge_facets, obj.edge_facets[o_edges]
        crossing &= ~np.any(flat[ef[:, :, None, None], of[None, None, :, :]], axis=(1, 3))
    mo = obj.facet_normal[obj.edge_facets[o_edges]]  # (Eo, 2, 3)
    nl = L.nF[f.edge_facets]  # (E, 2, 3)
    for i, j in zip(*np.nonzero(crossing)):
        point = (P0[j] + t[i, j] * d2[j])[None]
        if not convex[j]:
            for m in mo[j]:
                if gap[i, j] @ m >= -tol:  # not deeper than tol into the face
                    ctx.add(POINT, point, -m)
            continue
        n = unit(cross(L.Eu[i], uo[j]))
        if n @ (nl[i].sum(0) - mo[j].sum(0)) < 0:
            n = -n
        # outside a normal cone the edge lies over the next face: that face's normal
        n = -_into_cone(-_into_cone(n, nl[i]), mo[j])
        if gap[i, j] @ n <= tol:  # not deeper than tol
            ctx.add(POINT, point, n)
    # parallel edges: their overlap along a convex object edge, within tol of it
    i, j = np.nonzero((sin <= _SIN) & convex[None, :])
    if len(i) == 0:
        return
    ta = np.einsum("nk,nk->n", L.E0[i] - P0[j], uo[j]) / lo[j]
    tb = np.einsum("nk,nk->n", L.E1[i] - P0[j], uo[j]) / lo[j]
    t0, t1 = np.maximum(np.minimum(ta, tb), 0.0), np.minimum(np.maximum(ta, tb), 1.0)
    mid = P0[j] + (0.5 * (t0 + t1))[:, None] * d2[j]
    off = L.E0[i] - mid
    off -= np.einsum("nk,nk->n", off, L.Eu[i])[:, None] * L.Eu[i]
    for k in np.flatnonzero(((t1 - t0) * lo[j] > eps) & (np.linalg.norm(off, axis=1) <= tol)):
        ctx.drop(
            mid[k],
            "edge on a parallel edge: no tangent plane",
            P0[j[k]] + np.outer([t0[k], t1[k]], d2[j[k]]),
        )


def _into_cone(n, generators):
    """n (3,) if it lies in the cone of the two unit face normals `generators` (2, 3) of an edge,
    else the generator nearest to it."""
    a, b = generators
    ab = a @ b
    det = 1.0 - ab * ab
    if det > 1e-12:
        na, nb = n @ a, n @ b
        if (na - ab * nb) >= 0.0 and (nb - ab * na) >= 0.0:  # both coefficients >= 0
            return n
    return a if n @ a >= n @ b else b


def _corner_drops(ctx, L, obj, o_edges, o_corners, v_touch, w_touch):
    """Link corners on object edges or corners, object corners on link edges: dropped."""
    tol, eps = ctx.tol, ctx.eps
    ow = obj.vertices
    W = ow[obj.corners[o_corners]]
    w_edge = np.zeros(len(o_corners), bool)
    if len(o_corners):  # object corner on a link edge
        q, t = _on_segments(W, L.E0, L.Ed, L.El, eps)
        hit = (np.linalg.norm(q - W[:, None, :], axis=2) <= tol) & t
        w_edge = hit.any(1)
        for c in np.flatnonzero(w_edge & ~w_touch):
            ctx.drop(W[c], "object corner on a link edge: no tangent plane")
    v_edge = np.zeros(len(L.C), bool)
    if len(o_edges):  # link corner on an object edge
        P0 = ow[obj.edges[o_edges, 0]]
        d2 = ow[obj.edges[o_edges, 1]] - P0
        q, t = _on_segments(L.C, P0, d2, np.linalg.norm(d2, axis=1), eps)
        hit = (np.linalg.norm(q - L.C[:, None, :], axis=2) <= tol) & t
        v_edge = hit.any(1)
        for c in np.flatnonzero(v_edge & ~v_touch):
            k = np.argmin(np.where(hit[c], np.linalg.norm(q[c] - L.C[c], axis=1), np.inf))
            ctx.drop(q[c, k], "link corner on an object edge: no tangent plane")
    if len(o_corners):  # corner on corner
        dist = np.linalg.norm(L.C[:, None, :] - W[None, :, :], axis=2)
        free = ~(v_touch | v_edge)[:, None] & ~(w_touch | w_edge)[None, :]
        for k in np.nonzero((dist <= tol) & free)[1]:
            ctx.drop(W[k], "link corner on an object corner: no tangent plane")


def _on_segments(p, a, d, length, eps):
    """Closest points (n, m, 3) from points p (n, 3) to segments a + t d (m, 3), and whether
    they fall inside the segments, more than eps from the ends (n, m)."""
    t = np.einsum("nmk,mk->nm", p[:, None, :] - a[None], d) / (length**2)[None]
    interior = (t * length > eps) & ((1 - t) * length > eps)
    tc = np.clip(t, 0.0, 1.0)
    return a[None] + tc[:, :, None] * d[None], interior


__all__ = [
    "POINT",
    "LINE",
    "PLANE",
    "ContactPatch",
    "DroppedContact",
    "find_patches",
    "PARALLEL_ANGLE",
    "NARROW_PLANE_WIDTH",
    "NARROW_ASPECT",
]
