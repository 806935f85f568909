"""Link-object distances and the penetration pre-check, with python-fcl.

A `CollisionScene` is built once per (hand, object): one fcl object per link shape (a BVH mesh for
mesh shapes, `fcl.Sphere` for spheres) and one BVH for the object mesh (in the object frame, so
its transform stays the identity). Queries only set transforms; nothing is rebuilt.

fcl's BVH distance is a surface query: two meshes that intersect give 0, but a link lying wholly
inside the object (or the object wholly inside a link) gives a positive distance. The pre-check
(`penetrating_links`) therefore adds point-containment tests (generalised winding numbers).
Closing never needs them: it starts from a pre-checked open hand and moves links in steps that
cannot carry them through a surface (see closing.py).

Hand links do not collide with each other in this model (no self-collision): only link-object
pairs are queried.

Far queries on fine meshes. fcl's distance to a mesh of many triangles is slow when the link is
far (its bounding volumes prune poorly when all of a curved surface is about as far): 0.8 ms
against a 20k-triangle sphere at 30 mm, 30 us at 0.1 mm. An object of at least
`PROXY_MIN_TRIANGLES` triangles therefore also gets half-space bounds: along `PROXY_DIRECTIONS`
fixed unit directions u, h_u = max over the object's vertices of u . v, so the object lies in
every half-space u . x <= h_u. A shape whose points all have u . x >= h_u + d for some u is at
least d from the object: max over u of (min over the shape of u . x - h_u) is a lower bound of
its distance (numpy, microseconds; min over a mesh shape's vertices, centre less radius for a
sphere). Not fcl's GJK against the convex polytope of those half-spaces: its tolerance
overestimates distances by up to 0.25 mm near a cylinder's rim, so it is no bound. A query that
only needs to know whether the distance exceeds some `far` (the pre-check, the engine's "is
this link touching") takes the bound when it is above `far`, and the exact distance otherwise;
an answer at or below `far` is always exact. Closing uses the bound (`link_lower_bound`) to
leave out exact queries of links that cannot limit the step or touch, and lets a link farther
than `closing.BOUND_STEP_DISTANCE` step by its bound: conservative steps, a finger stops
somewhere else in the tolerance band than without the bounds, and the contacts do not depend on
where (regions.py places a collapsed region at the link's nearest point of the surface).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import fcl
import numpy as np
import trimesh

from grasp_quality.defaults import DEFAULT_CONTACT_TOLERANCE
from grasp_quality.geometry.polygons import winding_numbers
from grasp_quality.model.hand import Hand
from grasp_quality.model.shapes import SPHERE, Shape

#: fcl reports touching/intersecting pairs as 0 (sometimes a denormal); below this is 0
ZERO_DISTANCE = 1e-12
#: contacts asked of fcl for a penetration depth (pre-check only)
MAX_CONTACTS = 64
#: objects with at least this many triangles get half-space bounds (see the module doc)
PROXY_MIN_TRIANGLES = 2000
#: directions of the half-space bounds (a Fibonacci sphere, plus the six axes)
PROXY_DIRECTIONS = 128


def _bvh(vertices: np.ndarray, faces: np.ndarray) -> fcl.BVHModel:
    m = fcl.BVHModel()
    m.beginModel(len(vertices), len(faces))
    m.addSubModel(
        np.ascontiguousarray(vertices, dtype=np.float64),
        np.ascontiguousarray(faces, dtype=np.int32),
    )
    m.endModel()
    return m


def _fcl_geometry(shape: Shape):
    """fcl.Sphere for spheres, fcl.Convex for convex meshes (boxes, cylinders: GJK, about twice
    as fast as a BVH against the object), a BVH otherwise."""
    if shape.kind == SPHERE:
        return fcl.Sphere(float(shape.radius))
    v = np.ascontiguousarray(shape.mesh.vertices, dtype=np.float64)
    f = np.asarray(shape.mesh.faces)
    if shape.mesh.is_convex:
        faces = np.hstack([np.full((len(f), 1), 3), f]).astype(np.int64).ravel()
        return fcl.Convex(v, len(f), faces)
    return _bvh(v, f)


@dataclass(eq=False)
class _ShapeObj:
    shape: Shape
    obj: fcl.CollisionObject
    ref_point: np.ndarray  # (3,) a point of the shape, in the link frame (containment test)
    solid: bool  # fcl treats it as a solid (sphere, convex): GJK sees containment
    triangles: np.ndarray | None = None  # (F, 3, 3) shape frame, non-convex meshes only
    bounds: np.ndarray | None = None  # (2, 3) shape-frame AABB of a non-convex mesh
    points: np.ndarray | None = None  # (k, 3) shape-frame vertices of a mesh (half-space bound)


@dataclass(eq=False)
class CollisionScene:
    hand: Hand
    object_mesh: trimesh.Trimesh
    object_obj: fcl.CollisionObject
    object_triangles: np.ndarray  # (F, 3, 3) object frame
    object_bounds: np.ndarray  # (2, 3) object-frame AABB
    links: dict[str, list[_ShapeObj]]  # only links with shapes
    request: fcl.DistanceRequest = field(default_factory=fcl.DistanceRequest)
    queries: int = 0  # fcl distance calls so far (statistics)
    proxy: HalfSpaces | None = None  # half-space bounds of the object (fine meshes only)
    proxy_queries: int = 0  # lower bounds computed from them (statistics)
    box: HalfSpaces | None = None  # the object's AABB as the six axis half-spaces
    batch: ShapeBatch | None = None  # the link shapes as one point set (the pre-check's bounds)


def _directions(n: int) -> np.ndarray:
    """(n + 6, 3) unit vectors: a Fibonacci sphere of n points and the six axis directions."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    r = np.sqrt(1.0 - z * z)
    return np.vstack([np.stack([r * np.cos(phi), r * np.sin(phi), z], 1), np.eye(3), -np.eye(3)])


@dataclass(frozen=True, eq=False)
class HalfSpaces:
    """The object lies in every half-space u . x <= h: normals (k, 3) unit, offsets (k,) (m)."""

    normals: np.ndarray
    offsets: np.ndarray

    def separation(self, points: np.ndarray, radius: float = 0.0) -> float:
        """A lower bound (m, may be negative: no separation shown) of the distance from the
        object to the convex hull of points (n, 3) grown by `radius`."""
        return float(np.max((self.normals @ points.T).min(axis=1) - self.offsets)) - radius

    def separations(self, batch: ShapeBatch, frames: np.ndarray) -> np.ndarray:
        """`separation` of every shape of `batch` at once: (E,) lower bounds (m, may be
        negative) for its shape frames `frames` (E, 4, 4) in the object frame (a mesh shape's
        vertices, a sphere's centre less its radius; NaN for a NaN frame)."""
        owner = batch.owner
        world = np.einsum("pij,pj->pi", frames[owner, :3, :3], batch.points)
        world += frames[owner, :3, 3]
        lowest = np.minimum.reduceat(world @ self.normals.T, batch.starts, axis=0)
        return (lowest - self.offsets).max(axis=1) - batch.radii


@dataclass(frozen=True, eq=False)
class ShapeBatch:
    """Every link shape of a scene as one point set, for the half-space bounds of all at once
    (`HalfSpaces.separations`): E shapes in `CollisionScene.links` order, P points."""

    links: tuple[str, ...]  # (E,) the link of each shape
    first: Mapping[str, int]  # link -> index of its first shape (read-only)
    origins: np.ndarray  # (E, 4, 4) each shape's frame in its link's frame, metres
    points: np.ndarray  # (P, 3) shape-frame points, metres: a mesh's vertices, a sphere's centre
    owner: np.ndarray  # (P,) the shape of each point
    starts: np.ndarray  # (E,) each shape's first point
    radii: np.ndarray  # (E,) a sphere's radius, 0 for a mesh, metres


def shape_batch(links: Mapping[str, list]) -> ShapeBatch:
    """The ShapeBatch of a scene's `links` (link -> its _ShapeObj entries)."""
    names, first, origins, points, radii = [], {}, [], [], []
    for name, entries in links.items():
        first[name] = len(names)
        for e in entries:
            names.append(name)
            origins.append(e.shape.origin)
            sphere = e.shape.kind == SPHERE
            if sphere:
                points.append(np.zeros((1, 3)))
            elif len(e.points):
                points.append(e.points)
            else:  # no vertices, no bound: a NaN point, never apart (fcl decides)
                points.append(np.full((1, 3), np.nan))
            radii.append(float(e.shape.radius) if sphere else 0.0)
    counts = [len(p) for p in points]
    arrays = (
        np.array(origins, dtype=float).reshape(-1, 4, 4),
        np.concatenate(points).astype(float) if points else np.zeros((0, 3)),
        np.repeat(np.arange(len(counts)), counts),
        np.cumsum([0] + counts[:-1]).astype(np.intp) if counts else np.zeros(0, np.intp),
        np.array(radii, dtype=float),
    )
    for a in arrays:
        a.setflags(write=False)
    return ShapeBatch(tuple(names), MappingProxyType(first), *arrays)


def half_spaces(vertices: np.ndarray, directions: int = PROXY_DIRECTIONS) -> HalfSpaces:
    """The object's half-space bounds along fixed unit directions, from its vertices (n, 3)."""
    u = _directions(directions)
    h = (np.asarray(vertices, dtype=float) @ u.T).max(axis=0)
    for a in (u, h):
        a.setflags(write=False)
    return HalfSpaces(u, h)


def build_scene(hand: Hand, object_mesh: trimesh.Trimesh) -> CollisionScene:
    """fcl objects for every link shape of `hand` and for `object_mesh` (object frame)."""
    verts = np.asarray(object_mesh.vertices, dtype=float)
    faces = np.asarray(object_mesh.faces)
    obj = fcl.CollisionObject(_bvh(verts, faces), fcl.Transform())
    links: dict[str, list[_ShapeObj]] = {}
    for name, link in hand.links.items():
        if not link.shapes:
            continue
        entries = []
        for s in link.shapes:
            ref = s.origin[:3, 3].copy() if s.kind == SPHERE else s.points_in_link()[0]
            geom = _fcl_geometry(s)
            entry = _ShapeObj(
                s,
                fcl.CollisionObject(geom, fcl.Transform()),
                ref,
                solid=not isinstance(geom, fcl.BVHModel),
            )
            if s.kind != SPHERE:
                entry.points = np.asarray(s.mesh.vertices, dtype=float)
            if not entry.solid:
                entry.triangles = np.asarray(s.mesh.vertices)[np.asarray(s.mesh.faces)]
                entry.bounds = np.asarray(s.mesh.bounds, dtype=float)
            entries.append(entry)
        links[name] = entries
    return CollisionScene(
        hand,
        object_mesh,
        obj,
        verts[faces],
        np.array([verts.min(axis=0), verts.max(axis=0)]),
        links,
        proxy=half_spaces(verts) if len(faces) >= PROXY_MIN_TRIANGLES else None,
        box=half_spaces(verts, directions=0),
        batch=shape_batch(links),
    )


def _bound(scene: CollisionScene, e: _ShapeObj, T: np.ndarray) -> float:
    """The half-space lower bound of shape `e`'s distance to the object, its frame at T (4, 4)
    in the object frame."""
    scene.proxy_queries += 1
    if e.shape.kind == SPHERE:
        return scene.proxy.separation(T[:3, 3][None], float(e.shape.radius))
    return scene.proxy.separation(e.points @ T[:3, :3].T + T[:3, 3])


#: the frame of a link left out of the poses: its NaN separations compare False (not apart)
_NO_POSE = np.full((4, 4), np.nan)
_NO_POSE.setflags(write=False)


def _all_apart(
    scene: CollisionScene, poses_in_object: Mapping[str, np.ndarray]
) -> np.ndarray | None:
    """(E,) bool in `scene.batch` order, or None without bounds: whether each link shape and
    the object's convex hull are disjoint by the object's half-space bounds (its AABB; the
    finer bounds of a fine mesh), its link at `poses_in_object` (a link left out: False). A
    cheap, exact test that the shape neither touches, nor lies inside, nor contains it."""
    spaces = scene.proxy if scene.proxy is not None else scene.box
    if spaces is None or scene.batch is None:  # a scene built by hand, a test's reference
        return None
    batch = scene.batch
    if not batch.links:
        return np.zeros(0, dtype=bool)
    frames = np.stack([poses_in_object.get(n, _NO_POSE) for n in batch.links]) @ batch.origins
    return spaces.separations(batch, frames) > 0.0


def _shape_distance(scene: CollisionScene, e: _ShapeObj, T: np.ndarray, far: float | None):
    """Distance of shape `e` (its frame at T, fcl transform set) to the object; with `far`, the
    half-space lower bound when that is above `far`."""
    if far is not None and scene.proxy is not None:
        b = _bound(scene, e, T)
        if b > far:
            return b
    scene.queries += 1
    return float(fcl.distance(e.obj, scene.object_obj, scene.request, fcl.DistanceResult()))


def link_lower_bound(scene: CollisionScene, link: str, pose_in_object: np.ndarray) -> float:
    """A lower bound (m) of `link`'s distance to the object from its half-space bounds (cheap);
    0.0 when the scene has none or they show no separation; inf without geometry."""
    entries = scene.links.get(link)
    if not entries:
        return float("inf")
    if scene.proxy is None:
        return 0.0
    best = float("inf")
    for e in entries:
        best = min(best, max(_bound(scene, e, pose_in_object @ e.shape.origin), 0.0))
        if best <= 0.0:
            return 0.0
    return best


def link_distance(
    scene: CollisionScene, link: str, pose_in_object: np.ndarray, far: float | None = None
) -> float:
    """Minimum distance between `link` (its frame at `pose_in_object`) and the object: min over
    the link's shapes; 0.0 when they touch or intersect; inf for a link without geometry.

    With `far` (m), a value above `far` may be a lower bound of the distance (the object's
    half-space bounds, see the module doc); a value at or below `far` is always exact."""
    entries = scene.links.get(link)
    if not entries:
        return float("inf")
    best = float("inf")
    for e in entries:
        T = pose_in_object @ e.shape.origin
        e.obj.setRotation(T[:3, :3])
        e.obj.setTranslation(T[:3, 3])
        d = _shape_distance(scene, e, T, far)
        if d < best:
            best = d
        if best <= ZERO_DISTANCE:
            return 0.0
    return float(best)


def _inside_object(scene: CollisionScene, points: np.ndarray) -> np.ndarray:
    return winding_numbers(points, scene.object_triangles) > 0.5


def _penetration_depth(scene: CollisionScene, e: _ShapeObj) -> float:
    """How deep shape `e` (transform already set) and the object interpenetrate: the largest
    per-triangle penetration depth fcl reports (0 for surfaces that merely touch). It covers
    edge-through-edge crossings that no vertex test sees."""
    req = fcl.CollisionRequest(num_max_contacts=MAX_CONTACTS, enable_contact=True)
    res = fcl.CollisionResult()
    fcl.collide(e.obj, scene.object_obj, req, res)
    return max((abs(float(c.penetration_depth)) for c in res.contacts), default=0.0)


def penetrating_links(
    scene: CollisionScene,
    poses_in_object: Mapping[str, np.ndarray],
    *,
    tolerance: float = DEFAULT_CONTACT_TOLERANCE,
) -> list[str]:
    """Links that penetrate the object (the pre-check of the paper's grid search).

    A link penetrates when a shape intersects the object deeper than `tolerance` (a shape
    touching the surface, e.g. a palm laid flat on a face, does not), or lies wholly inside the
    object, or wholly contains it. Depth: fcl's per-triangle penetration depths (contacts of a
    collision query), so edge-through-edge crossings count too.
    """
    out = []
    obj_ref = np.asarray(scene.object_mesh.vertices[0], dtype=float)
    apart = _all_apart(scene, poses_in_object)  # the usual case of a search grid's far links
    for name, entries in scene.links.items():
        pose = poses_in_object.get(name)
        if pose is None:
            continue
        hit = False
        first = scene.batch.first[name] if apart is not None else 0
        for k, e in enumerate(entries):
            if apart is not None and apart[first + k]:
                continue
            T = pose @ e.shape.origin
            e.obj.setRotation(T[:3, :3])
            e.obj.setTranslation(T[:3, 3])
            # not apart: the half-space bound (the same separation) is <= 0, so exact at once
            d = _shape_distance(scene, e, T, None)
            if d <= ZERO_DISTANCE:
                if _penetration_depth(scene, e) > tolerance:
                    hit = True
                    break
                continue
            # separated surfaces: the shape wholly inside the object (the object is a surface
            # to fcl), or the object wholly inside a non-convex shape (GJK sees it for solids)?
            ref = pose[:3, :3] @ e.ref_point + pose[:3, 3]
            lo, hi = scene.object_bounds
            if np.all(ref >= lo) and np.all(ref <= hi) and _inside_object(scene, ref[None, :])[0]:
                hit = True
                break
            if not e.solid:
                p = T[:3, :3].T @ (obj_ref - T[:3, 3])
                if (
                    np.all(p >= e.bounds[0])
                    and np.all(p <= e.bounds[1])
                    and winding_numbers(p[None, :], e.triangles)[0] > 0.5
                ):
                    hit = True
                    break
        if hit:
            out.append(name)
    return out
