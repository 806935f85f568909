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

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
import yaml

from grasp_quality.defaults import DEFAULT_SMOOTH_ANGLE
from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.features import MeshFeatures, mesh_features, smooth_surface
from grasp_quality.model.shapes import load_mesh
from grasp_quality.validate import ID_PATTERN

_KEYS = {"id", "mesh", "material", "mass", "density", "scale", "description", "source"}
#: relative tolerance between a given mass and density * volume
MASS_DENSITY_RTOL = 1e-3
#: an object larger than this (m) is most likely a mesh in millimetres without `scale`
MAX_EXTENT_M = 10.0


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
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise GraspInputError(f"{where}: '{key}' must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v) or v <= 0:
        raise GraspInputError(f"{where}: '{key}' must be a finite positive number, got {v!r}")
    return v


def _load_mesh(path: Path, where: str, scale: float) -> trimesh.Trimesh:
    mesh = load_mesh(path, where, process=False)
    vertices = np.asarray(mesh.vertices, dtype=float)
    if not np.all(np.isfinite(vertices)):
        bad = int(np.count_nonzero(~np.all(np.isfinite(vertices), axis=1)))
        raise GraspInputError(
            f"{where}: mesh file {path} has {bad} vertices with NaN or infinite coordinates"
        )
    mesh = trimesh.Trimesh(
        vertices=vertices * scale,
        faces=np.asarray(mesh.faces),
        process=True,
        metadata={"file_path": str(path)},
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
        raise GraspInputError(
            f"{where}: mesh file {path} is not watertight (not closed): {open_mesh_report(mesh)}"
        )
    if not mesh.is_winding_consistent:
        raise GraspInputError(f"{where}: mesh file {path}: triangle winding is not consistent")
    if not mesh.volume > 0:
        raise GraspInputError(
            f"{where}: mesh file {path} encloses volume {mesh.volume:g} m^3 "
            f"(faces wound inward, or flat); outward winding is needed"
        )
    extent = float(np.max(mesh.extents))
    if extent > MAX_EXTENT_M:
        raise GraspInputError(
            f"{where}: mesh file {path} is {extent:g} m across: meshes are "
            f"in metres (set 'scale: 0.001' for millimetres)"
        )
    return mesh


def open_mesh_report(mesh: trimesh.Trimesh) -> str:
    """What is open in a mesh and how to repair it, for error messages: boundary edges (used by
    one triangle), non-manifold edges (by three or more), the number of bodies."""
    edges = np.asarray(mesh.edges_sorted, dtype=np.int64).reshape(-1, 2)
    _, count = np.unique(edges, axis=0, return_counts=True)
    boundary, nonmanifold = int(np.sum(count == 1)), int(np.sum(count > 2))
    try:
        bodies = int(mesh.body_count)
    except Exception:  # noqa: BLE001 - informative only
        bodies = -1
    parts = [f"{boundary} boundary edge(s) (holes: edges of one triangle only)"]
    if nonmanifold:
        parts.append(f"{nonmanifold} edge(s) shared by three or more triangles")
    if bodies >= 0:
        parts.append(f"{bodies} connected bod{'y' if bodies == 1 else 'ies'}")
    return (
        ", ".join(parts)
        + "; a closed (watertight) surface is needed for the volume, centre of mass and "
        "contacts. Repair it, e.g. with trimesh (trimesh.repair.fill_holes(mesh), "
        "trimesh.repair.fix_winding(mesh), then mesh.export(...)) or MeshLab (Filters > "
        "Cleaning and Repairing > Remove Duplicate Vertices, Close Holes), or export a closed "
        "mesh from the CAD or scanning tool"
    )


def load_object(yaml_path, friction_table=None) -> GraspObject:
    """Load an object from its YAML (see the module docstring).

    friction_table: a `FrictionTable`; when given, the material must be one of its materials.
    Raises GraspInputError naming the file (and key) at fault.
    """
    yaml_path = Path(yaml_path)
    where = str(yaml_path)
    if not yaml_path.is_file():
        raise GraspInputError(f"object file {yaml_path} does not exist")
    try:
        with open(yaml_path) as fh:
            data = yaml.safe_load(fh)
    except (OSError, yaml.YAMLError) as e:
        raise GraspInputError(f"{where}: cannot read object YAML: {e}") from e
    if not isinstance(data, dict):
        raise GraspInputError(f"{where}: an object file must be a YAML mapping")
    unknown = sorted(str(k) for k in data if k not in _KEYS)
    if unknown:
        raise GraspInputError(
            f"{where}: unknown key(s) {', '.join(unknown)}; known keys: {', '.join(sorted(_KEYS))}"
        )

    oid = data.get("id", yaml_path.stem)
    if not isinstance(oid, str) or not ID_PATTERN.fullmatch(oid):
        raise GraspInputError(f"{where}: 'id' must match {ID_PATTERN.pattern}, got {oid!r}")
    for key in ("mesh", "material"):
        if not isinstance(data.get(key), str) or not data[key].strip():
            raise GraspInputError(f"{where}: missing or empty '{key}' (a string)")
    material = data["material"].strip()
    if friction_table is not None and material not in friction_table.materials:
        raise GraspInputError(
            f"{where}: unknown material '{material}'; known: {', '.join(friction_table.materials)}"
        )
    scale = _number(data, "scale", where) or 1.0
    mass = _number(data, "mass", where)
    density = _number(data, "density", where)
    if mass is None and density is None:
        raise GraspInputError(f"{where}: missing 'mass' (kg) or 'density' (kg/m^3)")

    mesh_file = Path(data["mesh"])
    if not mesh_file.is_absolute():
        mesh_file = yaml_path.parent / mesh_file
    mesh = _load_mesh(mesh_file, where, scale)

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
    mesh.density = density

    com = np.array(mesh.center_mass, dtype=float)
    com.setflags(write=False)
    max_radius = float(np.max(np.linalg.norm(mesh.vertices - com, axis=1)))
    features = mesh_features(mesh)
    smooth_surface(mesh, DEFAULT_SMOOTH_ANGLE)
    return GraspObject(
        oid, mesh, material, float(mass), float(density), com, max_radius, yaml_path, features
    )
