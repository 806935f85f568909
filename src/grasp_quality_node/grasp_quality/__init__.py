"""grasp_quality: the ROS-free core of the grasp quality suite (Miller & Allen, ICRA 1999).

Plain functions and frozen dataclasses over numpy arrays; SI units, radians, named frames.
See docs/design.md for the modules and the contracts between them.
"""
from .errors import GraspInputError

__all__ = ["GraspInputError"]
