"""Collision geometry of a hand link or an object: a triangle mesh or an analytic sphere.

A `Shape` lives in its own frame (`mesh` vertices are in the shape frame); `origin` places the
shape frame in the owning link's frame. URDF boxes and cylinders become meshes (trimesh
primitives, centred on the shape frame as URDF defines them: a cylinder's axis is its z axis);
spheres stay analytic (`kind='sphere'`, centred on the shape frame origin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from numpy.typing import ArrayLike

from grasp_quality import validate
from grasp_quality.errors import GraspInputError

MESH, SPHERE = "mesh", "sphere"

#: facets of the cylinder meshes built from URDF cylinders
CYLINDER_SECTIONS = 24
#: a mesh scale component of smaller magnitude (or larger than its inverse) is refused
MIN_MESH_SCALE = 1e-6
#: the mesh formats named in an error about an unreadable one (trimesh reads more)
MESH_FORMATS = ("stl", "obj", "dae", "ply", "off", "glb", "gltf", "3mf")


@dataclass(frozen=True, eq=False)
class Shape:
    kind: str  # 'mesh' | 'sphere'
    origin: np.ndarray  # (4, 4) shape frame in the owning link's frame
    mesh: trimesh.Trimesh | None  # in the shape frame; None for spheres
    radius: float = 0.0  # spheres only

    def __post_init__(self):
        if self.kind not in (MESH, SPHERE):
            raise ValueError(f"Shape.kind must be 'mesh' or 'sphere', not {self.kind!r}")
        origin = np.asarray(self.origin, dtype=float)
        if origin.shape != (4, 4):
            raise ValueError("Shape.origin must be a 4x4 homogeneous transform")
        if not np.all(np.isfinite(origin)):
            raise ValueError("origin must be a finite 4x4 transform (NaN or infinite xyz or rpy)")
        origin = origin.copy()
        origin.setflags(write=False)
        object.__setattr__(self, "origin", origin)
        if self.kind == MESH and self.mesh is None:
            raise ValueError("a mesh Shape needs a mesh")
        if self.kind == SPHERE and not (0 < self.radius < math.inf):
            raise ValueError(f"a sphere Shape needs a positive, finite radius, got {self.radius}")

    def points_in_link(self) -> np.ndarray:
        """(k, 3) points in the link frame whose hull, grown by `pad`, bounds the shape."""
        if self.kind == SPHERE:
            return self.origin[:3, 3][None, :].copy()
        v = np.asarray(self.mesh.vertices, dtype=float)
        return v @ self.origin[:3, :3].T + self.origin[:3, 3]

    @property
    def pad(self) -> float:
        """Radius to add around `points_in_link` to cover the shape (the sphere radius)."""
        return float(self.radius) if self.kind == SPHERE else 0.0

    def mesh_in_link(self) -> trimesh.Trimesh | None:
        """The mesh transformed into the link frame (a copy), None for spheres."""
        if self.mesh is None:
            return None
        m = self.mesh.copy()
        m.apply_transform(self.origin)
        return m


def _origin(origin) -> np.ndarray:
    return np.eye(4) if origin is None else np.asarray(origin, dtype=float)


def box_shape(extents: ArrayLike, origin: ArrayLike | None = None) -> Shape:
    """A box of full side lengths `extents` (x, y, z), centred on the shape frame."""
    ext = np.asarray(extents, dtype=float).reshape(3)
    if not np.all((ext > 0) & np.isfinite(ext)):
        raise ValueError(f"box extents must be positive and finite, got {ext.tolist()}")
    return Shape(MESH, _origin(origin), trimesh.creation.box(extents=ext))


def cylinder_shape(
    radius: float,
    length: float,
    origin: ArrayLike | None = None,
    sections: int = CYLINDER_SECTIONS,
) -> Shape:
    """A cylinder along the shape frame's z axis, centred on the origin (URDF convention)."""
    if not (0 < radius < math.inf and 0 < length < math.inf):
        raise ValueError(
            f"cylinder radius and length must be positive and finite, got {radius}, {length}"
        )
    return Shape(
        MESH,
        _origin(origin),
        trimesh.creation.cylinder(radius=float(radius), height=float(length), sections=sections),
    )


def sphere_shape(radius: float, origin: ArrayLike | None = None) -> Shape:
    """An analytic sphere of `radius` centred on the shape frame origin."""
    return Shape(SPHERE, _origin(origin), None, float(radius))


def mesh_shape(
    mesh: trimesh.Trimesh, origin: ArrayLike | None = None, scale: ArrayLike | None = None
) -> Shape:
    """A triangle mesh (copied; scaled by `scale`, a scalar or (3,), when given)."""
    m = mesh.copy()
    if scale is not None:
        s = np.broadcast_to(np.asarray(scale, dtype=float), (3,))
        if not np.all((np.abs(s) >= MIN_MESH_SCALE) & (np.abs(s) <= 1.0 / MIN_MESH_SCALE)):
            raise ValueError(
                f"mesh scale must be finite and non-zero (each |component| in "
                f"[{MIN_MESH_SCALE:g}, {1.0 / MIN_MESH_SCALE:g}]), got {s.tolist()}"
            )
        m.apply_transform(np.diag([s[0], s[1], s[2], 1.0]))
    return Shape(MESH, _origin(origin), m)


def shape_to_mesh(shape: Shape, sphere_subdivisions: int = 2) -> trimesh.Trimesh:
    """The shape as a mesh in the link frame (spheres as icospheres), e.g. for figures."""
    if shape.kind == SPHERE:
        m = trimesh.creation.icosphere(subdivisions=sphere_subdivisions, radius=shape.radius)
        m.apply_transform(shape.origin)
        return m
    return shape.mesh_in_link()


def load_mesh(path: str | Path, where: str, *, process: bool) -> trimesh.Trimesh:
    """Read a mesh file (any format trimesh reads) as one Trimesh with at least one triangle, in
    metres.

    where : what the mesh is, for error messages (file and element); process : trimesh's vertex
    merging after the checks. A file that declares its length unit (COLLADA's ``<unit
    meter="0.001"/>``, 3MF) is converted to metres (as RViz and Gazebo read it); a file without
    one (STL, OBJ, PLY) is taken as metres. Raises GraspInputError naming `where` and the file:
    unreadable, no triangles, NaN or infinite vertices (never dropped silently), an unknown unit.
    """
    path = Path(path)
    if not path.is_file():
        raise GraspInputError(f"{where}: mesh file {path} does not exist")
    suffix = path.suffix.lower().lstrip(".")
    readable = trimesh.available_formats()
    if suffix not in readable:
        raise GraspInputError(
            f"{where}: mesh file {path}: format {suffix or '(no extension)'!r} is not one "
            f"trimesh reads ({', '.join(sorted(f for f in readable if f in MESH_FORMATS))}, ...)"
        )
    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as e:  # any reader failure is bad input
        raise GraspInputError(f"{where}: cannot read mesh file {path}: {e}") from e
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise GraspInputError(f"{where}: mesh file {path} holds no triangles")
    validate.finite_vertices(np.asarray(mesh.vertices), f"{where}: mesh file {path}")
    units = mesh.units
    if units and str(units).strip().lower() not in ("m", "meter", "meters", "metre", "metres"):
        try:
            factor = float(trimesh.units.unit_conversion(str(units), "meters"))
        except (ValueError, KeyError, TypeError):  # trimesh: unknown or malformed unit
            raise GraspInputError(
                f"{where}: mesh file {path} declares the unit {units!r}, not a length unit "
                "trimesh knows"
            ) from None
        if not (np.isfinite(factor) and factor > 0):
            raise GraspInputError(f"{where}: mesh file {path} declares the unit {units!r}")
        mesh.apply_scale(factor)
        mesh.units = "meters"
    if process:
        mesh.process()
    return mesh
