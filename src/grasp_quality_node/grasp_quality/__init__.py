"""grasp_quality: the ROS-free core of the grasp quality suite (Miller & Allen, ICRA 1999).

Plain functions and frozen dataclasses over numpy arrays; SI units, radians, named frames.
See docs/design.md for the modules and the contracts between them.
"""

from grasp_quality.contact.closing import FingerClosing, close_fingers
from grasp_quality.contact.collision import (
    CollisionScene,
    build_scene,
    link_distance,
    penetrating_links,
)
from grasp_quality.contact.friction import friction_cone_edges
from grasp_quality.contact.patches import (
    LINE,
    PLANE,
    POINT,
    ContactPatch,
    DroppedContact,
    find_patches,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.model.configuration import (
    HandConfiguration,
    joints_from_lists,
    make_configuration,
)
from grasp_quality.model.hand import Finger, Hand, Joint, Link, full_joint_values, link_poses
from grasp_quality.model.hand_loader import load_hand
from grasp_quality.model.materials import FrictionTable, load_friction_table
from grasp_quality.model.objects import GraspObject, load_object
from grasp_quality.model.registry import (
    hand_ids,
    hand_paths,
    load_hand_by_id,
    load_object_by_id,
    materials_path,
    object_ids,
    object_path,
)
from grasp_quality.model.shapes import Shape, box_shape, cylinder_shape, mesh_shape, sphere_shape
from grasp_quality.wrench_space.quality import QualityResult, evaluate_contacts, evaluate_wrenches
from grasp_quality.wrench_space.slices import Slice, slice_hull, standard_slices
from grasp_quality.wrench_space.wrenches import contact_wrenches

__all__ = [
    "GraspInputError",
    "friction_cone_edges",
    "contact_wrenches",
    "QualityResult",
    "evaluate_contacts",
    "evaluate_wrenches",
    "Slice",
    "slice_hull",
    "standard_slices",
    "Shape",
    "box_shape",
    "cylinder_shape",
    "mesh_shape",
    "sphere_shape",
    "Finger",
    "Hand",
    "Joint",
    "Link",
    "full_joint_values",
    "link_poses",
    "load_hand",
    "FrictionTable",
    "load_friction_table",
    "GraspObject",
    "load_object",
    "hand_ids",
    "hand_paths",
    "load_hand_by_id",
    "load_object_by_id",
    "materials_path",
    "object_ids",
    "object_path",
    "HandConfiguration",
    "joints_from_lists",
    "make_configuration",
    "POINT",
    "LINE",
    "PLANE",
    "ContactPatch",
    "DroppedContact",
    "find_patches",
    "CollisionScene",
    "build_scene",
    "link_distance",
    "penetrating_links",
    "FingerClosing",
    "close_fingers",
]
