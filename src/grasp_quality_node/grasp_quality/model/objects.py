"""Objects to grasp: a closed triangle mesh plus a small YAML beside it.

    id: phone            # optional; defaults to the YAML file's stem; ^[A-Za-z0-9_-]+$
    mesh: phone.stl      # any format trimesh reads; relative to the YAML's directory
    material: plastic    # a material of the friction table
    mass: 0.5            # kg; and/or
    density: 1336.3      # kg/m^3 (uniform). Both given: they must agree with the mesh volume.
    scale: 1.0           # optional: metres per mesh unit (0.001 for a mesh in millimetres)
    description: ...     # optional, free text (also `source:`)

The object frame is the frame of the mesh (design.md). The centre of mass is computed from the
mesh at uniform density (trimesh); the shipped handset is modelled with its origin there.
`max_radius` is the largest distance from the centre of mass to a mesh vertex: the paper's
torque scale r (lambda = 1/r), GraspIt's `computeDefaultMaxRadius`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import trimesh
import yaml

from grasp_quality import validate
from grasp_quality.defaults import (
    DEFAULT_SMOOTH_ANGLE,
    MAX_OBJECT_FILE_TRIANGLES,
    MAX_OBJECT_TRIANGLES,
    STRAY_BODY_VOLUME_FRACTION,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.features import MeshFeatures, mesh_features, smooth_surface
from grasp_quality.geometry.polygons import winding_numbers
from grasp_quality.model.locations import confined
from grasp_quality.model.shapes import load_mesh
from grasp_quality.model.yaml_files import load_yaml
from grasp_quality.validate import ID_PATTERN, excerpt

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from grasp_quality.model.materials import FrictionTable

_KEYS = {"id", "mesh", "material", "mass", "density", "scale", "description", "source"}
#: relative tolerance between a given mass and density * volume
MASS_DENSITY_RTOL = 1e-3
#: an object larger than this (m) is most likely a mesh in millimetres without `scale`
MAX_EXTENT_M = 10.0
#: ... and one smaller than this (m) a mesh scaled twice (a file that declares millimetres,
#: given `scale: 0.001` as well): no hand grasps a grain under a millimetre
MIN_EXTENT_M = 1e-3
#: (kg/m^3) the densities an object may have, mass over the mesh's volume: outside, the mesh or
#: the mass is in the wrong unit (a mesh in mm is 1e9 times the volume). The lightest solids
#: (aerogel, a closed mesh of a balloon or an empty carton) are about 1, the densest (osmium)
#: 22,600
DENSITY_RANGE = (0.1, 1e5)


@dataclass(frozen=True, eq=False)
class GraspObject:
    """An object to grasp. Treat every field as read-only (the mesh is shared by caches).

    id: the object's id; mesh: closed, outward-wound trimesh in the object frame (m);
    material: friction table material; mass (kg); density (kg/m^3, uniform);
    center_of_mass: (3,) m, object frame; max_radius: m, from the centre of mass to the
    farthest vertex; source: the YAML file; features: the mesh's contact features
    (`geometry.features`), built once at load (with the default smooth regions), so that no
    evaluation pays for them.
    """

    id: str
    mesh: trimesh.Trimesh
    material: str
    mass: float
    density: float
    center_of_mass: np.ndarray
    max_radius: float
    source: Path
    features: MeshFeatures | None = field(default=None, repr=False)

    @property
    def volume(self) -> float:
        """Enclosed volume, m^3."""
        return float(self.mesh.volume)


def _number(data: dict, key: str, where: str) -> float | None:
    if key not in data or data[key] is None:
        return None
    return validate.number(data[key], f"{where}: '{key}'", positive=True)


def _load_mesh(path: Path, where: str, scale: float) -> trimesh.Trimesh:
    mesh = load_mesh(path, where, process=False)
    if len(mesh.faces) > MAX_OBJECT_FILE_TRIANGLES:
        raise GraspInputError(
            f"{where}: mesh file {path} has {len(mesh.faces)} triangles, more than "
            f"{MAX_OBJECT_FILE_TRIANGLES}: decimate it (trimesh: "
            "mesh.simplify_quadric_decimation(face_count=100000); MeshLab: Filters > Remeshing > "
            "Quadric Edge Collapse Decimation); contacts need no more than the curvature shows"
        )
    return checked_mesh(mesh.vertices, mesh.faces, f"{where}: mesh file {path}", scale=scale)


def open_mesh_report(mesh: trimesh.Trimesh) -> str:
    """What is open in a mesh and how to repair it, for error messages: boundary edges (used by
    one triangle), non-manifold edges (by three or more), the number of bodies."""
    edges = np.asarray(mesh.edges_sorted, dtype=np.int64).reshape(-1, 2)
    _, count = np.unique(edges, axis=0, return_counts=True)
    boundary, nonmanifold = int(np.sum(count == 1)), int(np.sum(count > 2))
    try:
        bodies = int(mesh.body_count)
    except (ValueError, RuntimeError, IndexError):  # informative only
        bodies = -1
    parts = [f"{boundary} boundary edge(s) (holes: edges of one triangle only)"]
    if nonmanifold:
        parts.append(f"{nonmanifold} edge(s) shared by three or more triangles")
    if bodies >= 0:
        parts.append(f"{bodies} connected bod{'y' if bodies == 1 else 'ies'}")
    need = "; a closed (watertight) surface is needed for the volume, centre of mass and contacts"
    if not boundary and nonmanifold:  # no hole: duplicate faces, or bodies joined at an edge
        return (
            ", ".join(parts) + need + ". Remove duplicate triangles and split bodies that share "
            "an edge, e.g. with trimesh (mesh.update_faces(mesh.unique_faces()), then "
            "mesh.export(...)) or MeshLab (Filters > Cleaning and Repairing > Remove Duplicate "
            "Faces, Repair non Manifold Edges), or export a closed mesh from the CAD or scanning "
            "tool"
        )
    return (
        ", ".join(parts) + need + ". Repair it, e.g. with trimesh (trimesh.repair.fill_holes("
        "mesh), trimesh.repair.fix_winding(mesh), then mesh.export(...)) or MeshLab (Filters > "
        "Cleaning and Repairing > Remove Duplicate Vertices, Close Holes), or export a closed "
        "mesh from the CAD or scanning tool"
    )


def checked_mesh(
    vertices: ArrayLike, faces: ArrayLike, where: str, *, scale: float = 1.0
) -> trimesh.Trimesh:
    """A closed, outward-wound, finite Trimesh of `vertices` (n, 3) (times `scale`, metres) and
    `faces` (m, 3) vertex indices, as every object needs (a file's or a registered one):
    zero-area triangles dropped when the mesh stays closed without them (a closed mesh is never
    opened); GraspInputError starting with `where` when it is not finite,
    indexes a missing vertex, is not watertight or consistently wound, encloses no volume, or
    is more than MAX_EXTENT_M or less than MIN_EXTENT_M across."""
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or not len(vertices):
        raise GraspInputError(f"{where}: vertices must be (n, 3), got shape {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3 or not len(faces):
        raise GraspInputError(f"{where}: holds no triangles (faces shape {faces.shape})")
    validate.finite_vertices(vertices, where)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise GraspInputError(
            f"{where}: a triangle names vertex {int(faces.max())} of {len(vertices)} vertices"
        )
    mesh = trimesh.Trimesh(
        vertices=vertices * scale,
        faces=faces.astype(np.int64),
        process=True,
        metadata={"where": where},
    )
    # zero-area triangles carry no surface. A closed file stays closed: they are dropped (with
    # any vertex left unused) only when the mesh stays closed without them, else kept (contact
    # location skips them). A file open only through them (a UV sphere's poles) closes when
    # they go. Anything else open is reported from the file's own mesh.
    keep = mesh.nondegenerate_faces()
    if not np.all(keep):
        trial = mesh.copy()
        trial.update_faces(keep)
        trial.remove_unreferenced_vertices()
        if trial.is_watertight:
            mesh = trial
    if not mesh.is_watertight:
        raise GraspInputError(f"{where} is not watertight (not closed): {open_mesh_report(mesh)}")
    if not mesh.is_winding_consistent:
        raise GraspInputError(f"{where}: triangle winding is not consistent")
    if not mesh.volume > 0:
        raise GraspInputError(
            f"{where} encloses volume {mesh.volume:g} m^3 "
            f"(faces wound inward, or flat); outward winding is needed"
        )
    _check_bodies(mesh, where)
    extent = float(np.max(mesh.extents))
    if extent > MAX_EXTENT_M:
        raise GraspInputError(
            f"{where} is {extent:g} m across: meshes are "
            f"in metres (set 'scale: 0.001' for millimetres)"
        )
    if extent < MIN_EXTENT_M:
        raise GraspInputError(
            f"{where} is {extent * 1e3:g} mm across, less than {MIN_EXTENT_M * 1e3:g} mm: "
            "meshes are in metres, and a unit the file declares (COLLADA's <unit>) is applied "
            "before 'scale' (drop 'scale: 0.001' if the file declares millimetres)"
        )
    return mesh


#: points sampled on each body's surface, moved just inside it, to find overlaps
#: (`_check_bodies`), and the most point-triangle pairs spent on them
OVERLAP_SAMPLES = 256
OVERLAP_BUDGET = 2_000_000
#: meshes of more bodies than this are not checked
OVERLAP_MAX_BODIES = 500


def _check_bodies(mesh: trimesh.Trimesh, where: str) -> None:
    """The closed bodies of a mesh of several: a part wound inside out (`_inverted_bodies`) and
    a stray speck (`_stray_bodies`) are refused, and so is an overlap: GraspInputError when
    closed bodies of the mesh overlap (solids concatenated without a
    union, as some CAD and scan exports do, a solid inside a solid): the volume and centre of
    mass would count the overlap twice. Points sampled on each outward-wound body, moved just
    inside it, must lie inside no other solid: the sum of the other bodies' winding numbers
    there (a cavity's inward shell counts -1, so a ball inside a cavity is fine) is 0. Bodies
    touching face to face, apart, or hollow are fine. Only bodies whose boxes overlap with
    volume are tested; a mesh of more than OVERLAP_MAX_BODIES bodies, or whose check would take
    more than OVERLAP_BUDGET point-triangle pairs (many bodies inside large ones), is not
    checked."""
    # bodies by shared edges (trimesh's body_count joins bodies that touch at a vertex): the
    # components mesh.split would find, counted before any submesh is made
    components = trimesh.graph.connected_components(
        mesh.face_adjacency, nodes=np.arange(len(mesh.faces))
    )
    if not 1 < len(components) <= OVERLAP_MAX_BODIES:
        return
    bodies = mesh.submesh(components, only_watertight=False)
    lo = np.array([b.bounds[0] for b in bodies])
    hi = np.array([b.bounds[1] for b in bodies])
    volumes = np.array([b.volume for b in bodies])
    outward = volumes > 0
    faces = np.array([len(b.faces) for b in bodies])
    _inverted_bodies(bodies, outward, lo, hi, where)
    _stray_bodies(volumes, lo, hi, where)
    # pairs (tester i outward, other j) whose boxes overlap with volume (touching boxes cannot)
    pairs = np.all(lo[:, None] < hi[None], axis=2) & np.all(hi[:, None] > lo[None], axis=2)
    np.fill_diagonal(pairs, False)
    pairs &= outward[:, None]
    if OVERLAP_SAMPLES * int((pairs * faces[None, :]).sum()) > OVERLAP_BUDGET:
        return
    step = 1e-6 * float(np.max(mesh.extents))
    samples = []
    for i in np.flatnonzero(pairs.any(axis=1)):
        bi = bodies[i]
        pts, face = trimesh.sample.sample_surface(bi, OVERLAP_SAMPLES, seed=int(i))
        pts = np.asarray(pts) - step * bi.face_normals[face]
        near = []
        for j in np.flatnonzero(pairs[i]):
            inbox = np.all((pts >= lo[j]) & (pts <= hi[j]), axis=1)
            if inbox.any():
                near.append((j, inbox))
        samples.append((i, pts, near))
    for i, pts, near in samples:
        total = np.zeros(len(pts))
        for j, inbox in near:
            total[inbox] += winding_numbers(pts[inbox], bodies[j].triangles)
        if np.any(total > 0.5):
            raise GraspInputError(
                f"{where}: body {i + 1} of {len(bodies)} overlaps another closed body (closed "
                "surfaces concatenated, not joined): the volume and centre of mass would count "
                "the overlap twice. Join them into one closed surface (a boolean union: "
                "trimesh.boolean.union, or MeshLab's Filters > Remeshing > Boolean Union), or "
                "wind an inner shell inward if it is a cavity"
            )


#: points sampled on an inward-wound body to tell a cavity from a part wound inside out
INVERTED_SAMPLES = 16


def _inverted_bodies(bodies, outward, lo, hi, where: str) -> None:
    """GraspInputError for a body wound inward (negative volume) that lies inside no
    outward-wound body: not a cavity but a part wound inside out (a mirrored CAD part), which
    the volume and centre of mass would count as a hole and contacts as inside-out."""
    for i in np.flatnonzero(~outward):
        pts, _ = trimesh.sample.sample_surface(bodies[i], INVERTED_SAMPLES, seed=int(i))
        pts = np.asarray(pts)
        total = np.zeros(len(pts))
        for j in np.flatnonzero(outward):
            if np.all(lo[i] >= lo[j]) and np.all(hi[i] <= hi[j]):  # only a box around it
                total += winding_numbers(pts, bodies[j].triangles)
        if not np.median(total) > 0.5:
            raise GraspInputError(
                f"{where}: body {i + 1} of {len(bodies)} is wound inward (its triangles face "
                "into it) but lies inside no other body, so it is no cavity: a part wound inside "
                "out (a mirrored CAD part?) would count as a hole in the volume and centre of "
                "mass. Fix its winding (trimesh.repair.fix_normals(mesh, multibody=True), or "
                "MeshLab's Filters > Normals > Re-Orient all faces coherently)"
            )


def _stray_bodies(volumes, lo, hi, where: str) -> None:
    """GraspInputError for an outward body of less than STRAY_BODY_VOLUME_FRACTION of the
    largest one's volume whose box meets no other body's: a scan's speck, which would move the
    torque radius r (the farthest vertex from the centre of mass) and so every epsilon."""
    largest = float(volumes.max())
    for i in np.flatnonzero((volumes > 0) & (volumes < STRAY_BODY_VOLUME_FRACTION * largest)):
        others = np.arange(len(volumes)) != i
        gap = np.maximum(lo[others] - hi[i], lo[i] - hi[others]).max(axis=1)
        if np.all(gap > 0):
            raise GraspInputError(
                f"{where}: body {i + 1} of {len(volumes)} is {100 * volumes[i] / largest:.2g} % "
                f"of the largest body's volume and {1e3 * float(gap.min()):.3g} mm from every "
                "other body: a stray piece (scan debris?), which would move the centre of mass "
                "and the torque radius r. Remove it (trimesh: keep max(mesh.split(), "
                "key=lambda b: b.volume); MeshLab: Filters > Cleaning and Repairing > Remove "
                "Isolated pieces)"
            )


def _finish(oid, mesh, material, mass, density, source, where) -> GraspObject:
    lo, hi = DENSITY_RANGE
    if not lo <= density <= hi:
        volume, extent = float(mesh.volume), float(np.max(mesh.extents))
        cause = (
            "lighter than any solid: is the mesh in millimetres (set 'scale: 0.001'), or the "
            "mass not in kilograms?"
            if density < lo
            else "denser than any material: is the mesh scaled twice (a unit the file declares "
            "is applied before 'scale'), or the mass not in kilograms?"
        )
        raise GraspInputError(
            f"{where}: mass {mass:.4g} kg in a mesh of {volume:.4g} m^3 ({extent:.4g} m across) "
            f"is a density of {density:.3g} kg/m^3, outside {lo:g} to {hi:g}: {cause}"
        )
    mesh.density = density
    com = np.array(mesh.center_mass, dtype=float)
    com.setflags(write=False)
    max_radius = float(np.max(np.linalg.norm(mesh.vertices - com, axis=1)))
    features = mesh_features(mesh)  # built once, here: no evaluation pays for them
    smooth_surface(mesh, DEFAULT_SMOOTH_ANGLE)
    return GraspObject(
        oid, mesh, material, float(mass), float(density), com, max_radius, source, features
    )


def object_from_mesh(
    object_id: str,
    vertices: ArrayLike,
    faces: ArrayLike,
    material: str,
    mass: float,
    *,
    friction_table: FrictionTable | Iterable[str] | None = None,
    max_triangles: int = MAX_OBJECT_TRIANGLES,
    where: str = "object",
) -> GraspObject:
    """A GraspObject from a mesh in memory (e.g. sent by a perception stack), checked as an
    object file is: `vertices` (n, 3) metres in the object frame, `faces` (m, 3) indices, at
    most `max_triangles`; `material` of `friction_table` (when given); `mass` kg > 0.
    GraspInputError naming `where` and the field."""
    oid = object_id
    if not isinstance(oid, str) or not ID_PATTERN.fullmatch(oid):
        raise GraspInputError(f"{where}: id must match {ID_PATTERN.pattern}, got {oid!r}")
    if not isinstance(material, str) or not material.strip():
        raise GraspInputError(f"{where}: material: missing or empty")
    material = material.strip()
    if friction_table is not None and material not in friction_table.materials:
        raise GraspInputError(
            f"{where}: unknown material '{material}'; known: {', '.join(friction_table.materials)}"
        )
    mass = _number({"mass": mass}, "mass", where)
    if mass is None:
        raise GraspInputError(f"{where}: 'mass' (kg) missing")
    n_faces = int(np.shape(faces)[0]) if np.ndim(faces) else 0
    if n_faces > max_triangles:
        raise GraspInputError(
            f"{where}: mesh of {n_faces} triangles is more than {max_triangles} (decimate it)"
        )
    if np.ndim(vertices) and np.shape(vertices)[0] > 3 * max_triangles:
        raise GraspInputError(f"{where}: {np.shape(vertices)[0]} vertices for {n_faces} triangles")
    mesh = checked_mesh(vertices, faces, f"{where}: mesh")
    return _finish(oid, mesh, material, mass, mass / float(mesh.volume), Path(f"<{where}>"), where)


#: solid primitives an object can be registered as (centred at the origin)
PRIMITIVES = ("box", "sphere", "cylinder")


def primitive_mesh(kind: str, dimensions: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a primitive centred at the origin: 'box' (x, y, z sizes, m),
    'sphere' (radius), 'cylinder' (height, radius; axis along z), as shape_msgs/SolidPrimitive
    lays out its dimensions. GraspInputError for another kind or bad dimensions."""
    want = {"box": 3, "sphere": 1, "cylinder": 2}
    if kind not in want:
        raise GraspInputError(f"primitive: type {kind!r} must be one of {', '.join(PRIMITIVES)}")
    d = np.asarray(dimensions, dtype=float).reshape(-1)
    if d.shape != (want[kind],) or not np.all(np.isfinite(d)) or not np.all(d > 0):
        raise GraspInputError(
            f"primitive: a {kind} needs {want[kind]} positive dimension(s), got {d.tolist()}"
        )
    if np.max(d) > MAX_EXTENT_M:
        raise GraspInputError(f"primitive: {d.tolist()} m is more than {MAX_EXTENT_M} m across")
    if kind == "box":
        m = trimesh.creation.box(extents=d)
    elif kind == "sphere":
        m = trimesh.creation.icosphere(subdivisions=3, radius=d[0])
    else:
        m = trimesh.creation.cylinder(radius=d[1], height=d[0], sections=48)
    return np.asarray(m.vertices), np.asarray(m.faces)


def load_object(
    yaml_path: str | Path, friction_table: FrictionTable | Iterable[str] | None = None
) -> GraspObject:
    """Load an object from its YAML (see the module docstring).

    friction_table: a `FrictionTable`; when given, the material must be one of its materials.
    Raises GraspInputError naming the file (and key) at fault.
    """
    yaml_path = Path(yaml_path)
    where = str(yaml_path)
    if not yaml_path.is_file():
        raise GraspInputError(f"object file {yaml_path} does not exist")
    try:
        data = load_yaml(yaml_path)
    except (OSError, yaml.YAMLError) as e:
        raise GraspInputError(f"{where}: cannot read object YAML: {e}") from e
    if not isinstance(data, dict):
        raise GraspInputError(f"{where}: an object file must be a YAML mapping")
    unknown = sorted(str(k) for k in data if k not in _KEYS)
    if unknown:
        raise GraspInputError(
            f"{where}: unknown key(s) {excerpt(', '.join(unknown))}; known keys: "
            f"{', '.join(sorted(_KEYS))}"
        )

    oid = data.get("id", yaml_path.stem)
    if not isinstance(oid, str) or not ID_PATTERN.fullmatch(oid):
        raise GraspInputError(f"{where}: 'id' must match {ID_PATTERN.pattern}, got {excerpt(oid)}")
    for key in ("mesh", "material"):
        if not isinstance(data.get(key), str) or not data[key].strip():
            raise GraspInputError(f"{where}: missing or empty '{key}' (a string)")
    material = data["material"].strip()
    if friction_table is not None and material not in friction_table.materials:
        raise GraspInputError(
            f"{where}: unknown material {excerpt(material)}; known: "
            f"{', '.join(friction_table.materials)}"
        )
    scale = _number(data, "scale", where) or 1.0
    mass = _number(data, "mass", where)
    density = _number(data, "density", where)
    if mass is None and density is None:
        raise GraspInputError(f"{where}: missing 'mass' (kg) or 'density' (kg/m^3)")

    mesh_file = Path(data["mesh"])
    if not mesh_file.is_absolute():
        mesh_file = yaml_path.parent / mesh_file
    mesh = _load_mesh(confined(mesh_file, yaml_path, f"{where}: mesh"), where, scale)

    volume = float(mesh.volume)
    if mass is None:
        mass = density * volume
    elif density is None:
        density = mass / volume
    elif abs(mass - density * volume) > MASS_DENSITY_RTOL * mass:
        raise GraspInputError(
            f"{where}: mass {mass:g} kg and density {density:g} kg/m^3 disagree: the mesh "
            f"volume is {volume:g} m^3, so density * volume = {density * volume:g} kg "
            f"(give one of them)"
        )
    return _finish(oid, mesh, material, mass, density, yaml_path, where)
