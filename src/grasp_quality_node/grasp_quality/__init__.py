"""grasp_quality: the ROS-free core of the grasp quality suite (Miller & Allen, ICRA 1999).

Plain functions and frozen dataclasses over numpy arrays; SI units, radians, named frames.
See docs/design.md for the modules and the contracts between them.

The names below load on first use (PEP 562): importing one module of the core, e.g.
`grasp_quality.defaults` or `grasp_quality.validate`, does not import the others (trimesh,
scipy and fcl take about a second), so a command-line client starts at once.
"""

from __future__ import annotations

import importlib

#: public name -> the module that defines it
_EXPORTS = {
    "GraspInputError": "grasp_quality.errors",
    "friction_cone_edges": "grasp_quality.contact.friction",
    "contact_wrenches": "grasp_quality.wrench_space.wrenches",
    "QualityResult": "grasp_quality.wrench_space.quality",
    "evaluate_contacts": "grasp_quality.wrench_space.quality",
    "evaluate_wrenches": "grasp_quality.wrench_space.quality",
    "Slice": "grasp_quality.wrench_space.slices",
    "slice_hull": "grasp_quality.wrench_space.slices",
    "standard_slices": "grasp_quality.wrench_space.slices",
    "Shape": "grasp_quality.model.shapes",
    "box_shape": "grasp_quality.model.shapes",
    "cylinder_shape": "grasp_quality.model.shapes",
    "mesh_shape": "grasp_quality.model.shapes",
    "sphere_shape": "grasp_quality.model.shapes",
    "Finger": "grasp_quality.model.hand",
    "Hand": "grasp_quality.model.hand",
    "Joint": "grasp_quality.model.hand",
    "Link": "grasp_quality.model.hand",
    "full_joint_values": "grasp_quality.model.hand",
    "link_poses": "grasp_quality.model.hand",
    "load_hand": "grasp_quality.model.hand_loader",
    "FrictionTable": "grasp_quality.model.materials",
    "load_friction_table": "grasp_quality.model.materials",
    "GraspObject": "grasp_quality.model.objects",
    "load_object": "grasp_quality.model.objects",
    "hand_ids": "grasp_quality.model.registry",
    "hand_paths": "grasp_quality.model.registry",
    "load_hand_by_id": "grasp_quality.model.registry",
    "load_object_by_id": "grasp_quality.model.registry",
    "materials_path": "grasp_quality.model.registry",
    "object_ids": "grasp_quality.model.registry",
    "object_path": "grasp_quality.model.registry",
    "HandConfiguration": "grasp_quality.model.configuration",
    "joints_from_lists": "grasp_quality.model.configuration",
    "make_configuration": "grasp_quality.model.configuration",
    "POINT": "grasp_quality.contact.patches",
    "LINE": "grasp_quality.contact.patches",
    "PLANE": "grasp_quality.contact.patches",
    "ContactPatch": "grasp_quality.contact.patches",
    "DroppedContact": "grasp_quality.contact.patches",
    "find_patches": "grasp_quality.contact.patches",
    "CollisionScene": "grasp_quality.contact.collision",
    "build_scene": "grasp_quality.contact.collision",
    "link_distance": "grasp_quality.contact.collision",
    "penetrating_links": "grasp_quality.contact.collision",
    "FingerClosing": "grasp_quality.contact.closing",
    "close_fingers": "grasp_quality.contact.closing",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> object:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'grasp_quality' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # found once: later lookups are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
