"""A hand configuration: the hand base pose in the object frame and the caller-set joint values.

The caller sets the hand's *settable* joints (active joints that closing does not move: the
Barrett spread, the DLR base joints). Closing joints are found by closing (section 3.2 of the
paper); they may be given only to evaluate a configuration as given (`allow_closing=True`).
Mimic (coupled) joints always follow their leader and cannot be set.

Validation (every failure is a GraspInputError naming the field or joint):
- position (3,) and quaternion (x, y, z, w) must be finite, each |position coordinate| at most
  MAX_POSITION (100 m);
- at most MAX_JOINTS joints, names of at most MAX_JOINT_NAME_LENGTH characters (checked before
  anything is built from the lists; messages quote at most an excerpt of any input);
- the quaternion must be unit length within 1e-6 (then it is normalised), else it is rejected;
- joint names must be joints of the hand, movable, not mimic, not closing (both allowed when
  evaluating as given);
- joint values must be finite and within [lower, upper] (slack 1e-9, then clipped to the limits).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from grasp_quality import validate
from grasp_quality.defaults import JOINT_LIMIT_SLACK, MAX_JOINTS
from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.transforms import matrix_to_quaternion, pose_matrix
from grasp_quality.validate import excerpt

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from grasp_quality.model.hand import Hand


@dataclass(frozen=True, eq=False)
class HandConfiguration:
    """pose: (4, 4) read-only, the hand base link's pose in the object frame (m);
    joints: read-only mapping joint name -> value (rad or m) of the joints the caller set
    (unnamed active joints take their defaults downstream, see `hand.full_joint_values`)."""

    pose: np.ndarray
    joints: Mapping[str, float]

    @property
    def position(self) -> np.ndarray:
        """(3,) the base link origin in the object frame, m."""
        return self.pose[:3, 3].copy()

    @property
    def quaternion(self) -> np.ndarray:
        """(4,) the base link orientation in the object frame, unit (x, y, z, w), w >= 0."""
        return matrix_to_quaternion(self.pose[:3, :3])


def joints_from_lists(names: Sequence[str], positions: Sequence[float]) -> dict[str, float]:
    """{name: value} from parallel lists (as in sensor_msgs/JointState); GraspInputError when
    there are more than MAX_JOINTS (checked first), the lengths differ, a name is repeated,
    empty, too long or not a string."""
    if len(names) > MAX_JOINTS or len(positions) > MAX_JOINTS:
        raise GraspInputError(
            f"{len(names)} joint names and {len(positions)} joint positions: at most "
            f"{MAX_JOINTS} joints are accepted"
        )
    names, positions = list(names), list(positions)
    if len(names) != len(positions):
        raise GraspInputError(
            f"joint names ({len(names)}) and joint positions ({len(positions)}) differ in length"
        )
    out: dict[str, float] = {}
    for n, v in zip(names, positions):
        validate.joint_name(n)
        if n in out:
            raise GraspInputError(f"joint {excerpt(n)} given twice")
        out[n] = v
    return out


def make_configuration(
    hand: Hand,
    position: ArrayLike,
    quaternion: ArrayLike,
    joints: Mapping[str, float] | None = None,
    *,
    allow_closing: bool = False,
) -> HandConfiguration:
    """Validate and build a configuration of `hand` (a `grasp_quality.model.hand.Hand`).

    position: (3,) m, the hand base link origin in the object frame.
    quaternion: (4,) (x, y, z, w), the base link orientation in the object frame; unit within
        1e-6 (normalised), else rejected.
    joints: joint name -> value (rad for revolute, m for prismatic) of settable joints.
    allow_closing: also accept values for the closing joints and the coupled (mimic) joints
        (evaluating a grasp as given, without closing: a distal joint that broke away no longer
        follows the coupling rule).
    """
    hid = hand.id
    if joints is not None and len(joints) > MAX_JOINTS:
        raise GraspInputError(f"{len(joints)} joints: at most {MAX_JOINTS} are accepted")
    pose = pose_matrix(validate.position(position), quaternion)
    pose.setflags(write=False)

    closing = set(hand.closing_joints)
    values: dict[str, float] = {}
    for name, value in (joints or {}).items():
        settable = ", ".join(hand.caller_joints(as_given=allow_closing)) or "(none)"
        j = hand.joints.get(name) if isinstance(name, str) else None
        if j is None:
            raise GraspInputError(
                f"hand '{hid}' has no joint {excerpt(name)}; settable joints: {settable}"
            )
        if not j.movable:
            raise GraspInputError(
                f"joint '{name}' of hand '{hid}' is a {j.type} joint and "
                f"cannot be set; settable joints: {settable}"
            )
        if j.mimic is not None and not allow_closing:
            raise GraspInputError(
                f"joint '{name}' of hand '{hid}' is coupled to "
                f"'{j.mimic[0]}' (a URDF <mimic> or the profile's closes_with) and follows "
                f"it; settable joints: {settable}"
            )
        if name in closing and not allow_closing:
            raise GraspInputError(
                f"joint '{name}' of hand '{hid}' is a closing joint, set by "
                f"closing the fingers; give it only when evaluating the "
                f"configuration as given (no closing); settable joints: "
                f"{settable}"
            )
        v = validate.number(value, f"joint '{name}' of hand '{hid}': value")
        lo, hi = float(j.lower), float(j.upper)
        if v < lo - JOINT_LIMIT_SLACK or v > hi + JOINT_LIMIT_SLACK:
            raise GraspInputError(
                f"joint '{name}' of hand '{hid}': value {v:.9g} is outside "
                f"its limits [{lo:.9g}, {hi:.9g}]"
            )
        values[name] = min(max(v, lo), hi)
    return HandConfiguration(pose, MappingProxyType(values))
