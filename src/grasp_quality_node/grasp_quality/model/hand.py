"""Hand descriptions: a URDF (parsed with yourdfpy) plus a grasp profile (YAML) beside it.

The URDF gives links with collision geometry (box, cylinder, sphere, mesh), joints with origins,
axes, limits and `<mimic joint= multiplier= offset=>` couplings (value = multiplier * leader +
offset; a follower's limits are its declared ones widened to the values its coupling gives
over its leader's, or those alone when it declares none). The grasp profile names what a URDF
cannot:

    id: myhand                 # optional; defaults to the profile's directory name
    urdf: ../../myhand_description/urdf/myhand.urdf   # optional, relative to the profile's
                               # directory (default: <id>.urdf beside it, else <id>.urdf.xacro;
                               # inside the model root); a .xacro file is expanded at load
    xacro_args: {prefix: ""}   # optional: the xacro file's arguments (xacro_files.py)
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
        closes_with: {f1_distal: 0.5}   # optional: joints of the finger that follow the
                               # closing joint at these rates (a coupling the URDF lacks:
                               # value = open value + rate * (closing - its open value),
                               # within the joint's limits); they become mimic joints
        closes_toward: upper   # optional: the limit the closing joint moves toward (upper,
                               # the default, or lower: a vendor gripper closed at q = lower);
                               # the hand is open at the other limit
        color: [0.85, 0.3, 0.3]   # optional: the finger's colour in drawings (its links light,
                                  # its tip link dark; default: a palette by finger)
    materials: {palm: rubber, f1_proximal: rubber}
    colors: {palm: [0.95, 0.85, 0.25]}   # optional: link -> [r, g, b] in [0, 1], over the
                                          # fingers' colours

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

from grasp_quality import validate
from grasp_quality.defaults import DEFAULT_LINK_COLOR
from grasp_quality.errors import GraspInputError
from grasp_quality.model.shapes import Shape

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")
SUPPORTED_TYPES = MOVABLE_TYPES + ("fixed",)
#: values of a finger's `closes_toward` (the limit its closing joint moves toward)
CLOSES_TOWARD = ("upper", "lower")


@dataclass(frozen=True, eq=False)
class Link:
    name: str
    shapes: tuple[Shape, ...]
    material: str
    color: tuple[float, float, float] = DEFAULT_LINK_COLOR  # RGB in [0, 1], for drawings


@dataclass(frozen=True, eq=False)
class Joint:
    name: str
    type: str  # 'revolute' | 'continuous' | 'prismatic' | 'fixed'
    parent: str
    child: str
    origin: np.ndarray  # (4, 4) child frame at zero joint value, in the parent frame
    axis: np.ndarray  # (3,) unit, in the joint (child) frame
    lower: float
    upper: float
    mimic: tuple[str, float, float] | None = None  # (leader, multiplier, offset)

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE_TYPES

    @cached_property
    def _terms(self) -> np.ndarray:
        """(3, 16): origin @ motion(q) = [1, f(q), g(q)] @ terms (flattened 4x4), with
        Rodrigues for revolute joints (f = sin q, g = 1 - cos q) and f = q, g = 0 for prismatic
        ones; precomputed for fast kinematics."""
        Q0 = np.array(self.origin, dtype=float)
        Q1 = np.zeros((4, 4))
        Q2 = np.zeros((4, 4))
        if self.type in ("revolute", "continuous"):
            x, y, z = self.axis
            K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            Q1[:3, :3] = Q0[:3, :3] @ K
            Q2[:3, :3] = Q0[:3, :3] @ (K @ K)
        elif self.type == "prismatic":
            Q1[:3, 3] = Q0[:3, :3] @ self.axis
        return np.stack([Q0.ravel(), Q1.ravel(), Q2.ravel()])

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
    joints: tuple[str, ...]  # base to tip, as in the profile
    closing_joint: str
    breakaway: bool
    links: tuple[str, ...]  # links moved by the closing joint (mimic followers included, in any
    # finger), base to tip
    closes_toward: str = "upper"  # 'upper' | 'lower': the limit closing moves the joint toward

    @property
    def direction(self) -> float:
        """+1.0 when closing increases the closing joint, -1.0 when it decreases it."""
        return 1.0 if self.closes_toward == "upper" else -1.0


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
    #: the other files the description was made of (a xacro file's includes): a change to one
    #: reloads the hand, as a change to the URDF or the profile does (registry)
    sources: tuple[Path, ...] = ()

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

    def caller_joints(self, as_given: bool = False) -> tuple[str, ...]:
        """The joints a caller may set: the settable ones; evaluating a configuration as given
        (no closing), every movable joint (closing and coupled joints too)."""
        return self.movable_joints if as_given else self.settable_joints

    def coupled_joint(self, finger: Finger) -> str | None:
        """The breakaway joint of `finger`: the first joint after its closing joint that mimics
        it (None when there is none)."""
        follow = set(self.followers(finger.closing_joint))
        after = finger.joints[finger.joints.index(finger.closing_joint) + 1 :]
        return next((jn for jn in after if jn in follow), None)

    def moved_links(self, joint_name: str) -> tuple[str, ...]:
        """The links a joint moves: its own subtree and those of its mimic followers."""
        links = list(self.subtree_links(joint_name))
        for f in self.followers(joint_name):
            links += [ln for ln in self.subtree_links(f) if ln not in links]
        return tuple(links)

    @cached_property
    def finger_by_name(self) -> Mapping[str, Finger]:
        return MappingProxyType({f.name: f for f in self.fingers})

    def subtree_links(self, joint_name: str) -> tuple[str, ...]:
        """The links moved by a joint's own motion (its child and below), base to tip."""
        return _subtree(self.joints, self.joints[joint_name].child)

    def followers(self, joint_name: str) -> tuple[str, ...]:
        """Mimic joints whose value depends (transitively) on `joint_name`: each after the
        joint it mimics (a chain C mimics B mimics A gives B before C wherever the joints sit
        in the tree), otherwise in joint order."""
        follow = _followers(self.joints, joint_name)
        placed, order = {joint_name}, []
        pending = [n for n in self.movable_joints if n in follow]
        while pending:  # no cycles: the loader refuses them
            ready = [n for n in pending if self.joints[n].mimic[0] in placed]
            order += ready
            placed.update(ready)
            pending = [n for n in pending if n not in placed]
        return tuple(order)

    @cached_property
    def finger_of_joint(self) -> Mapping[str, Finger]:
        """closing joint -> its finger."""
        return MappingProxyType({f.closing_joint: f for f in self.fingers})

    def open_value(self, closing_joint: str) -> float:
        """The open value of a closing joint: the limit away from its finger's closing
        direction (the lower limit unless the profile says `closes_toward: lower`)."""
        j = self.joints[closing_joint]
        return j.lower if self.finger_of_joint[closing_joint].direction > 0 else j.upper

    def closed_limit(self, closing_joint: str) -> float:
        """The limit a closing joint moves toward."""
        j = self.joints[closing_joint]
        return j.upper if self.finger_of_joint[closing_joint].direction > 0 else j.lower

    def open_values(self) -> dict[str, float]:
        """Each closing joint at its open value (the open hand)."""
        return {n: self.open_value(n) for n in self.closing_joints}


# ----------------------------------------------------------------------------------------------
# kinematics


def full_joint_values(hand: Hand, values: Mapping[str, float] | None = None) -> dict[str, float]:
    """A value for every movable joint, in `hand.movable_joints` order.

    Joints named in `values` take that value (a mimic joint named there overrides its
    coupling: breakaway sets distal joints this way). Closing joints not named take their open
    value (`Hand.open_value`: the open hand), other active joints 0 clipped to their limits;
    mimic joints not named follow their leader: multiplier * leader + offset (within their
    limits, `follower_value`).
    """
    values = {} if values is None else values
    for name, v in values.items():
        j = hand.joints.get(name)
        if j is None or not j.movable:
            raise GraspInputError(
                f"joint '{name}' is not a movable joint of hand '{hand.id}' ({hand.urdf}); "
                f"movable joints: {', '.join(hand.movable_joints)}"
            )
        validate.number(v, f"joint '{name}' of hand '{hand.id}': value")
    out: dict[str, float] = {}
    closing = set(hand.closing_joints)

    def value(name: str, depth: int = 0) -> float:
        if name in out:
            return out[name]
        j = hand.joints[name]
        if name in values:
            v = float(values[name])
        elif j.mimic is not None:
            v = follower_value(j, value(j.mimic[0], depth + 1))
        elif name in closing:
            v = hand.open_value(name)
        else:
            v = min(max(0.0, j.lower), j.upper)
        out[name] = v
        return v

    for n in hand.movable_joints:
        value(n)
    return out


def follower_value(joint: Joint, lead_value: float) -> float:
    """A mimic joint's value for its leader's: multiplier * leader + offset, within the joint's
    limits (a URDF follower's limits take in every value its coupling gives, so only a profile
    coupling, `closes_with`, stops at a limit while its leader moves on)."""
    _, mult, off = joint.mimic
    return min(max(mult * lead_value + off, joint.lower), joint.upper)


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
# joint graph


def _subtree(joints: Mapping[str, Joint], root_link: str) -> tuple[str, ...]:
    children: dict[str, list[str]] = {}
    for j in joints.values():
        children.setdefault(j.parent, []).append(j.child)
    out, frontier = [], [root_link]
    while frontier:
        out.extend(frontier)
        frontier = [c for link in frontier for c in children.get(link, ())]
    return tuple(out)


def _followers(joints: Mapping[str, Joint], lead: str) -> set[str]:
    out, frontier = set(), {lead}
    while frontier:
        nxt = {
            j.name
            for j in joints.values()
            if j.mimic is not None and j.mimic[0] in frontier and j.name not in out
        }
        out |= nxt
        frontier = nxt
    return out
