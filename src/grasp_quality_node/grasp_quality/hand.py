"""Hand descriptions: a URDF (parsed with yourdfpy) plus a grasp profile (YAML) beside it.

The URDF gives links with collision geometry (box, cylinder, sphere, mesh), joints with origins,
axes, limits and `<mimic joint= multiplier= offset=>` couplings (value = multiplier * leader +
offset). The grasp profile names what a URDF cannot:

    id: myhand                 # optional; defaults to the profile's directory name
    base_link: palm            # the link whose pose in the object frame is the hand pose
    palm_link: palm            # the palm (a contact link like the others; informative)
    default_material: rubber   # optional; for links not listed under `materials`
    fingers:                   # each finger: its joints base to tip
      - name: f1
        joints: [spread, f1_proximal, f1_distal]
        closing_joint: f1_proximal   # the joint closing moves (the others are set by callers
                                     # or follow it as mimic joints)
        breakaway: true        # the joint after the closing joint that mimics it keeps
                               # closing alone when the links before it are stopped
    materials: {palm: rubber, f1_proximal: rubber}

Forward kinematics (`link_poses`) is our own: a product of the joints' fixed origins and their
motion (rotation about the axis for revolute/continuous, translation along it for prismatic), in
the base link's frame. Every error names the file and the element at fault.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType

import numpy as np
import trimesh
import yaml

from .errors import GraspInputError
from .shapes import Shape, box_shape, cylinder_shape, load_mesh, mesh_shape, sphere_shape

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
SUPPORTED_TYPES = MOVABLE_TYPES + ("fixed",)


@dataclass(frozen=True, eq=False)
class Link:
    name: str
    shapes: tuple[Shape, ...]
    material: str


@dataclass(frozen=True, eq=False)
class Joint:
    name: str
    type: str                 # 'revolute' | 'continuous' | 'prismatic' | 'fixed'
    parent: str
    child: str
    origin: np.ndarray        # (4, 4) child frame at zero joint value, in the parent frame
    axis: np.ndarray          # (3,) unit, in the joint (child) frame
    lower: float
    upper: float
    mimic: tuple[str, float, float] | None = None   # (leader, multiplier, offset)

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES

    @cached_property
    def _terms(self) -> np.ndarray:
        """(3, 16): origin @ motion(q) = [1, f(q), g(q)] @ terms (flattened 4x4), with
        Rodrigues for revolute joints (f = sin q, g = 1 - cos q) and f = q, g = 0 for prismatic
        ones; precomputed for fast kinematics."""
        O = np.array(self.origin, dtype=float)
        Q1 = np.zeros((4, 4))
        Q2 = np.zeros((4, 4))
        if self.type in ("revolute", "continuous"):
            x, y, z = self.axis
            K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            Q1[:3, :3] = O[:3, :3] @ K
            Q2[:3, :3] = O[:3, :3] @ (K @ K)
        elif self.type == "prismatic":
            Q1[:3, 3] = O[:3, :3] @ self.axis
        return np.stack([O.ravel(), Q1.ravel(), Q2.ravel()])

    def transform(self, q: float) -> np.ndarray:
        """origin @ motion(q): the child frame in the parent frame."""
        if self.type in ("revolute", "continuous"):
            c = (1.0, math.sin(q), 1.0 - math.cos(q))
        elif self.type == "prismatic":
            c = (1.0, q, 0.0)
        else:
            return self.origin
        return (np.array(c) @ self._terms).reshape(4, 4)


@dataclass(frozen=True, eq=False)
class Finger:
    name: str
    joints: tuple[str, ...]   # base to tip, as in the profile
    closing_joint: str
    breakaway: bool
    links: tuple[str, ...]    # links moved by the closing joint, base to tip


@dataclass(frozen=True, eq=False)
class Hand:
    id: str
    base_link: str
    palm_link: str
    links: Mapping[str, Link]
    joints: Mapping[str, Joint]
    fingers: tuple[Finger, ...]
    urdf: Path
    profile: Path

    # ---- derived, cached (frozen dataclass without slots: cached_property works) ----
    @cached_property
    def joint_order(self) -> tuple[str, ...]:
        """Every joint, parents before children (breadth first from the base link)."""
        children: dict[str, list[str]] = {}
        for j in self.joints.values():
            children.setdefault(j.parent, []).append(j.name)
        order, frontier = [], [self.base_link]
        while frontier:
            nxt = []
            for link in frontier:
                for jn in children.get(link, ()):
                    order.append(jn)
                    nxt.append(self.joints[jn].child)
            frontier = nxt
        return tuple(order)

    @cached_property
    def parent_joint(self) -> Mapping[str, str]:
        """link -> the joint whose child it is (the base link has none)."""
        return MappingProxyType({j.child: j.name for j in self.joints.values()})

    @cached_property
    def movable_joints(self) -> tuple[str, ...]:
        return tuple(n for n in self.joint_order if self.joints[n].movable)

    @cached_property
    def active_joints(self) -> tuple[str, ...]:
        """Movable joints that are not mimic joints."""
        return tuple(n for n in self.movable_joints if self.joints[n].mimic is None)

    @cached_property
    def closing_joints(self) -> tuple[str, ...]:
        return tuple(f.closing_joint for f in self.fingers)

    @cached_property
    def settable_joints(self) -> tuple[str, ...]:
        """Active joints that are not closing joints: the ones a caller sets."""
        closing = set(self.closing_joints)
        return tuple(n for n in self.active_joints if n not in closing)

    @cached_property
    def finger_by_name(self) -> Mapping[str, Finger]:
        return MappingProxyType({f.name: f for f in self.fingers})

    def subtree_links(self, joint_name: str) -> tuple[str, ...]:
        """The links moved by a joint's own motion (its child and below), base to tip."""
        return _subtree(self.joints, self.joints[joint_name].child)

    def followers(self, joint_name: str) -> tuple[str, ...]:
        """Mimic joints whose value depends (transitively) on `joint_name`, in joint order."""
        follow = _followers(self.joints, joint_name)
        return tuple(n for n in self.movable_joints if n in follow)

    def open_values(self) -> dict[str, float]:
        """Each closing joint at its lower limit (the open hand)."""
        return {n: self.joints[n].lower for n in self.closing_joints}


# ----------------------------------------------------------------------------------------------
# kinematics

def full_joint_values(hand: Hand, values: Mapping[str, float] | None = None) -> dict[str, float]:
    """A value for every movable joint, in `hand.movable_joints` order.

    Joints named in `values` take that value (a mimic joint named there overrides its
    coupling: breakaway sets distal joints this way). Closing joints not named take their lower
    limit (the open hand), other active joints 0 clipped to their limits; mimic joints not named
    follow their leader: multiplier * leader + offset.
    """
    values = {} if values is None else values
    for name, v in values.items():
        j = hand.joints.get(name)
        if j is None or not j.movable:
            raise GraspInputError(
                f"joint '{name}' is not a movable joint of hand '{hand.id}' ({hand.urdf}); "
                f"movable joints: {', '.join(hand.movable_joints)}")
        if not math.isfinite(float(v)):
            raise GraspInputError(f"joint '{name}' of hand '{hand.id}': value {v} is not finite")
    out: dict[str, float] = {}
    closing = set(hand.closing_joints)

    def value(name: str, depth: int = 0) -> float:
        if name in out:
            return out[name]
        j = hand.joints[name]
        if name in values:
            v = float(values[name])
        elif j.mimic is not None:
            lead, mult, off = j.mimic
            v = mult * value(lead, depth + 1) + off
        elif name in closing:
            v = j.lower
        else:
            v = min(max(0.0, j.lower), j.upper)
        out[name] = v
        return v

    for n in hand.movable_joints:
        value(n)
    return out


def link_poses(hand: Hand, joint_values: Mapping[str, float]) -> dict[str, np.ndarray]:
    """link -> (4, 4) pose in the base link frame. `joint_values` must hold every movable joint
    (see `full_joint_values`); missing ones are completed by it."""
    if any(n not in joint_values for n in hand.movable_joints):
        joint_values = full_joint_values(hand, joint_values)
    poses = {hand.base_link: np.eye(4)}
    for n in hand.joint_order:
        j = hand.joints[n]
        poses[j.child] = poses[j.parent] @ j.transform(joint_values.get(n, 0.0))
    return poses


# ----------------------------------------------------------------------------------------------
# loading

def _subtree(joints: Mapping[str, Joint], root_link: str) -> tuple[str, ...]:
    children: dict[str, list[str]] = {}
    for j in joints.values():
        children.setdefault(j.parent, []).append(j.child)
    out, frontier = [], [root_link]
    while frontier:
        out.extend(frontier)
        frontier = [c for link in frontier for c in children.get(link, ())]
    return tuple(out)


def _resolve_mesh_path(filename: str, urdf_path: Path) -> Path:
    """package://pkg/rel, file://abs, absolute or relative to the URDF's directory."""
    if filename.startswith("file://"):
        return Path(filename[len("file://"):])
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        pkg, _, rel = rest.partition("/")
        # the package directory: an ancestor of the URDF named `pkg` (source or share layout)
        for parent in urdf_path.resolve().parents:
            if parent.name == pkg:
                return parent / rel
        try:  # an installed ROS package, when ament_index is around
            from ament_index_python.packages import get_package_share_directory
            return Path(get_package_share_directory(pkg)) / rel
        except Exception:
            return Path(rel)
    p = Path(filename)
    return p if p.is_absolute() else urdf_path.parent / p


def _link_shapes(ylink, urdf_path: Path) -> tuple[Shape, ...]:
    shapes = []
    for k, col in enumerate(ylink.collisions):
        origin = np.eye(4) if col.origin is None else np.asarray(col.origin, dtype=float)
        g = col.geometry
        where = f"{urdf_path}: link '{ylink.name}': collision {k}"
        try:
            if g is None:
                raise GraspInputError(f"{where}: no geometry")
            if g.box is not None:
                shapes.append(box_shape(g.box.size, origin))
            elif g.cylinder is not None:
                shapes.append(cylinder_shape(g.cylinder.radius, g.cylinder.length, origin))
            elif g.sphere is not None:
                shapes.append(sphere_shape(g.sphere.radius, origin))
            elif g.mesh is not None:
                if not g.mesh.filename:
                    raise GraspInputError(f"{where}: <mesh> without filename")
                m = load_mesh(_resolve_mesh_path(g.mesh.filename, urdf_path),
                              f"{urdf_path}: link '{ylink.name}': collision mesh "
                              f"'{g.mesh.filename}'", process=True)
                shapes.append(mesh_shape(m, origin, g.mesh.scale))
            else:
                raise GraspInputError(f"{where}: empty <geometry>")
        except GraspInputError:
            raise
        except (ValueError, TypeError) as e:
            raise GraspInputError(f"{where}: {e}") from e
    return tuple(shapes)


def _known_materials(friction_table) -> set[str] | None:
    """Material names of a FrictionTable (or of a collection of names); None: no check."""
    if friction_table is None:
        return None
    return {str(m) for m in getattr(friction_table, "materials", friction_table)}


def _check_material(material: str, known, where: str):
    if known is not None and material not in known:
        raise GraspInputError(f"{where}: unknown material '{material}'; known: "
                              f"{', '.join(sorted(known))}")


def load_hand(urdf_path, profile_path, friction_table=None) -> Hand:
    """Load a hand from its URDF and grasp profile.

    `friction_table`: a `FrictionTable` (or any collection of material names); when given, every
    link's material must be known to it.
    """
    import yourdfpy  # local: keeps `import grasp_quality` light

    urdf_path, profile_path = Path(urdf_path), Path(profile_path)
    if not urdf_path.is_file():
        raise GraspInputError(f"hand URDF {urdf_path} does not exist")
    if not profile_path.is_file():
        raise GraspInputError(f"grasp profile {profile_path} does not exist")

    try:  # yourdfpy recovers from malformed XML silently: refuse it first
        from lxml import etree
        etree.parse(str(urdf_path))
    except Exception as e:  # noqa: BLE001
        raise GraspInputError(f"{urdf_path}: not well-formed XML: {e}") from e
    try:
        model = yourdfpy.URDF.load(str(urdf_path), build_scene_graph=False, load_meshes=False,
                                   build_collision_scene_graph=False,
                                   load_collision_meshes=False)
    except Exception as e:  # noqa: BLE001 - lxml / yourdfpy parse errors
        raise GraspInputError(f"{urdf_path}: cannot parse URDF: {e}") from e
    robot = model.robot

    try:
        with open(profile_path) as fh:
            prof = yaml.safe_load(fh)
    except Exception as e:  # noqa: BLE001
        raise GraspInputError(f"{profile_path}: cannot read grasp profile YAML: {e}") from e
    if not isinstance(prof, dict):
        raise GraspInputError(f"{profile_path}: the grasp profile must be a YAML mapping")

    # ---- URDF links and joints ----
    ylinks = {}
    for yl in robot.links:
        if yl.name in ylinks:
            raise GraspInputError(f"{urdf_path}: link '{yl.name}' defined twice")
        ylinks[yl.name] = yl
    joints: dict[str, Joint] = {}
    for yj in robot.joints:
        where = f"{urdf_path}: joint '{yj.name}'"
        if yj.name in joints:
            raise GraspInputError(f"{where}: defined twice")
        if yj.type not in SUPPORTED_TYPES:
            raise GraspInputError(f"{where}: type '{yj.type}' not supported "
                                  f"(use one of {', '.join(SUPPORTED_TYPES)})")
        for role, ln in (("parent", yj.parent), ("child", yj.child)):
            if not ln:
                raise GraspInputError(f"{where}: <{role}> has no link")
            if ln not in ylinks:
                raise GraspInputError(f"{where}: {role} link '{ln}' is not a link of the URDF")
        axis = np.asarray(yj.axis if yj.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        if yj.type in MOVABLE_TYPES:
            nrm = float(np.linalg.norm(axis))
            if not nrm > 0 or not math.isfinite(nrm):
                raise GraspInputError(f"{where}: <axis> must be a non-zero vector")
            axis = axis / nrm
        lim = yj.limit
        if yj.type in ("revolute", "prismatic"):
            if lim is None or lim.upper is None:
                raise GraspInputError(f"{where}: a {yj.type} joint needs <limit lower= upper=>")
            lower = 0.0 if lim.lower is None else float(lim.lower)   # URDF: lower defaults to 0
            upper = float(lim.upper)
            if not (math.isfinite(lower) and math.isfinite(upper)) or lower > upper:
                raise GraspInputError(f"{where}: bad limits lower={lower} upper={upper}")
        elif yj.type == "continuous":
            lower, upper = -math.inf, math.inf
        else:
            lower = upper = 0.0
        mimic = None
        if yj.mimic is not None:
            if yj.type not in MOVABLE_TYPES:
                raise GraspInputError(f"{where}: a {yj.type} joint cannot <mimic>")
            if not yj.mimic.joint:
                raise GraspInputError(f"{where}: <mimic> without joint=")
            mult = 1.0 if yj.mimic.multiplier is None else float(yj.mimic.multiplier)
            off = 0.0 if yj.mimic.offset is None else float(yj.mimic.offset)
            mimic = (str(yj.mimic.joint), mult, off)
        origin = np.eye(4) if yj.origin is None else np.asarray(yj.origin, dtype=float)
        origin = origin.copy()
        origin.setflags(write=False)
        axis.setflags(write=False)
        joints[yj.name] = Joint(yj.name, yj.type, yj.parent, yj.child, origin, axis,
                                float(lower), float(upper), mimic)
    for j in joints.values():
        if j.mimic is not None:
            lead = joints.get(j.mimic[0])
            if lead is None or not lead.movable:
                raise GraspInputError(f"{urdf_path}: joint '{j.name}': <mimic joint="
                                      f"'{j.mimic[0]}'> is not a movable joint of the URDF")
            seen, cur = {j.name}, lead
            while cur.mimic is not None:
                if cur.name in seen:
                    raise GraspInputError(f"{urdf_path}: joint '{j.name}': mimic cycle")
                seen.add(cur.name)
                cur = joints[cur.mimic[0]]
    child_of = {}
    for j in joints.values():
        if j.child in child_of:
            raise GraspInputError(f"{urdf_path}: link '{j.child}' is the child of two joints "
                                  f"('{child_of[j.child]}', '{j.name}')")
        child_of[j.child] = j.name

    # ---- profile: base and palm ----
    def prof_link(key: str, required: bool = True):
        ln = prof.get(key)
        if ln is None:
            if required:
                raise GraspInputError(f"{profile_path}: missing '{key}'")
            return None
        if ln not in ylinks:
            raise GraspInputError(f"{profile_path}: {key} '{ln}' is not a link of {urdf_path}")
        return str(ln)

    base_link = prof_link("base_link")
    palm_link = prof_link("palm_link", required=False) or base_link
    below = set(_subtree(joints, base_link))
    outside = [ln for ln in ylinks if ln not in below]
    if outside:
        raise GraspInputError(f"{profile_path}: base_link '{base_link}': links "
                              f"{', '.join(outside)} of {urdf_path} are not below it")

    # ---- materials ----
    known = _known_materials(friction_table)
    mats = prof.get("materials") or {}
    if not isinstance(mats, dict):
        raise GraspInputError(f"{profile_path}: 'materials' must be a mapping link -> material")
    default_mat = prof.get("default_material")
    for ln in mats:
        if ln not in ylinks:
            raise GraspInputError(f"{profile_path}: materials: link '{ln}' is not a link of "
                                  f"{urdf_path}")
    links: dict[str, Link] = {}
    for name, yl in ylinks.items():
        shapes = _link_shapes(yl, urdf_path)
        mat = mats.get(name, default_mat)
        if mat is None:
            if shapes:
                raise GraspInputError(f"{profile_path}: materials: link '{name}' has collision "
                                      f"geometry but no material (and no default_material)")
            mat = ""
        else:
            mat = str(mat)
            _check_material(mat, known, f"{profile_path}: materials: link '{name}'")
        links[name] = Link(name, shapes, mat)

    # ---- fingers ----
    fsrc = prof.get("fingers")
    if not isinstance(fsrc, list) or not fsrc:
        raise GraspInputError(f"{profile_path}: 'fingers' must be a non-empty list")
    fingers = []
    names_seen = set()
    for k, fd in enumerate(fsrc):
        if not isinstance(fd, dict):
            raise GraspInputError(f"{profile_path}: fingers[{k}] must be a mapping")
        fname = str(fd.get("name", f"finger{k}"))
        where = f"{profile_path}: finger '{fname}'"
        if fname in names_seen:
            raise GraspInputError(f"{where}: name used twice")
        names_seen.add(fname)
        fj = fd.get("joints")
        if not isinstance(fj, list) or not fj:
            raise GraspInputError(f"{where}: 'joints' must be a non-empty list")
        fj = [str(x) for x in fj]
        for jn in fj:
            if jn not in joints:
                raise GraspInputError(f"{where}: joint '{jn}' is not a joint of {urdf_path}")
        for a, b in zip(fj, fj[1:]):
            if joints[b].parent not in _subtree(joints, joints[a].child):
                raise GraspInputError(f"{where}: joints '{a}' and '{b}' are not a chain "
                                      f"(base to tip) in {urdf_path}")
        cj = fd.get("closing_joint")
        if cj is None:
            raise GraspInputError(f"{where}: missing 'closing_joint'")
        cj = str(cj)
        if cj not in fj:
            raise GraspInputError(f"{where}: closing_joint '{cj}' is not in its joints "
                                  f"[{', '.join(fj)}]")
        cjoint = joints[cj]
        if not cjoint.movable or cjoint.mimic is not None:
            raise GraspInputError(f"{where}: closing_joint '{cj}' must be a movable, "
                                  f"non-mimic joint")
        if not (math.isfinite(cjoint.lower) and math.isfinite(cjoint.upper)):
            raise GraspInputError(f"{where}: closing_joint '{cj}' needs finite limits")
        breakaway = fd.get("breakaway", False)
        if not isinstance(breakaway, bool):
            raise GraspInputError(f"{where}: 'breakaway' must be true or false")
        # links moved by the closing joint: its subtree plus subtrees of its mimic followers
        # within the finger's chain
        moved = list(_subtree(joints, cjoint.child))
        follow = _followers(joints, cj)
        for jn in fj:
            if jn in follow:
                for ln in _subtree(joints, joints[jn].child):
                    if ln not in moved:
                        moved.append(ln)
        if breakaway:
            after = fj[fj.index(cj) + 1:]
            if not any(jn in follow for jn in after):
                raise GraspInputError(f"{where}: breakaway needs a joint after closing_joint "
                                      f"'{cj}' that mimics it")
        fingers.append(Finger(fname, tuple(fj), cj, breakaway, tuple(moved)))
    closing = [f.closing_joint for f in fingers]
    dup = {c for c in closing if closing.count(c) > 1}
    if dup:
        raise GraspInputError(f"{profile_path}: closing joint(s) {', '.join(sorted(dup))} "
                              f"shared by two fingers")

    hid = str(prof.get("id") or profile_path.resolve().parent.name)
    return Hand(hid, base_link, palm_link, MappingProxyType(links), MappingProxyType(joints),
                tuple(fingers), urdf_path, profile_path)


def _followers(joints: Mapping[str, Joint], lead: str) -> set[str]:
    out, frontier = set(), {lead}
    while frontier:
        nxt = {j.name for j in joints.values()
               if j.mimic is not None and j.mimic[0] in frontier and j.name not in out}
        out |= nxt
        frontier = nxt
    return out
