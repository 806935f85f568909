"""Parameter plumbing shared by the nodes: declaring them from a table, reading them typed, and
making the node's `grasp_quality.engine.Engine` from them.

A node lists its parameters in a table ``PARAMETERS``: name -> (default, read_only, description)
or (default, read_only, description, (lowest, highest)): the range goes into the descriptor
(IntegerRange for an int default, FloatingPointRange for a float one; inclusive), so `ros2
param describe` shows it and rclpy refuses values outside it.
The default gives the type; a default of None declares a string array without a default (unset
reads as []). Floats and float lists are declared with dynamic typing, so that a params file may
write ``5`` for ``5.0``; `get` turns them back into floats (and refuses anything else)::

    declare(node, PARAMETERS)               # ConfigError naming a parameter of the wrong type
    get(node, PARAMETERS, "max_rate")       # -> 10.0
    engine = make_engine(hand=..., object_id=..., materials_file=..., model_paths=...,
                         tolerance=..., cone_edges=...)

`ENGINE_PARAMETERS` are the entries both nodes declare for their engine (friction table,
contact tolerance, extra model roots).
"""

from __future__ import annotations

import array
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterUninitializedException,
)
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from grasp_quality import validate
from grasp_quality.defaults import (
    CONTACT_TOLERANCE_RANGE,
    DEFAULT_CONTACT_TOLERANCE,
    DEFAULT_SMOOTH_ANGLE,
    MAX_CONE_EDGES,
    MAX_SMOOTH_ANGLE,
    MIN_CONE_EDGES,
)
from grasp_quality.engine import Engine
from grasp_quality.errors import GraspInputError
from grasp_quality.model import registry

if TYPE_CHECKING:
    from rclpy.node import Node

#: The engine's parameters, the same in every node: name -> (default, read_only, description).
ENGINE_PARAMETERS = {
    "materials_file": ("", True, "friction table YAML; empty: the installed config/materials.yaml"),
    "contact_tolerance": (
        DEFAULT_CONTACT_TOLERANCE,
        True,
        "contact distance tolerance, metres: a link this close "
        "to the object is in contact, one penetrating it deeper "
        "is in collision (the pre-check)",
        CONTACT_TOLERANCE_RANGE,
    ),
    "contact_smooth_angle": (
        DEFAULT_SMOOTH_ANGLE,
        True,
        "contact regions, radians: object edges with a dihedral angle at most this are "
        "smooth, and one link's contacts on one smooth part of the object form one region "
        "(0: every facet its own contact)",
        (0.0, MAX_SMOOTH_ANGLE),
    ),
    "model_paths": (
        None,
        True,
        "extra model roots (each with hands/<id>/, objects/<id>/), "
        "searched before the installed ones (set at start, for the "
        "whole process)",
    ),
}


class ConfigError(Exception):
    """A parameter the node cannot start with (the message names it)."""


def _is_float(default):
    return isinstance(default, float)


def _is_float_list(default):
    return isinstance(default, list) and bool(default) and isinstance(default[0], float)


_is_number = validate.is_number


#: the default of a double-array parameter that is unset unless given (read as [])
DOUBLE_ARRAY = ()


def declare(node: Node, table: Mapping[str, tuple]) -> None:
    """Declare every parameter of `table` on `node` (overrides from the command line and params
    files applied); ConfigError when an override has the wrong type."""
    for name, entry in table.items():
        default, read_only, text = entry[:3]
        bounds = entry[3] if len(entry) > 3 else None
        try:
            if default is None:
                descriptor = ParameterDescriptor(
                    description=text, read_only=read_only, type=ParameterType.PARAMETER_STRING_ARRAY
                )
                node.declare_parameter(name, Parameter.Type.STRING_ARRAY, descriptor)
            elif default == DOUBLE_ARRAY:
                descriptor = ParameterDescriptor(
                    description=text, read_only=read_only, type=ParameterType.PARAMETER_DOUBLE_ARRAY
                )
                node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY, descriptor)
            else:
                descriptor = ParameterDescriptor(
                    description=text,
                    read_only=read_only,
                    dynamic_typing=_is_float(default) or _is_float_list(default),
                )
                if bounds is not None and _is_float(default):
                    lo, hi = map(float, bounds)
                    descriptor.floating_point_range = [
                        FloatingPointRange(from_value=lo, to_value=hi, step=0.0)
                    ]
                elif bounds is not None:
                    lo, hi = map(int, bounds)
                    descriptor.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
                node.declare_parameter(name, default, descriptor)
        except InvalidParameterValueException:
            if bounds is not None:
                raise ConfigError(
                    f"parameter {name}: {_override(node, name)} is out of range "
                    f"[{bounds[0]:g}, {bounds[1]:g}]"
                ) from None
            raise ConfigError(f"parameter {name}: invalid value {_override(node, name)}") from None
        except InvalidParameterTypeException as exc:
            kind = "string array" if default is None else type(default).__name__
            raise ConfigError(f"parameter {name}: expected a {kind} ({exc})") from None


def _override(node: Node, name: str) -> str:
    """The value a params file or -p gave parameter `name` (for messages), or '?'."""
    value = node._parameter_overrides.get(name)
    return "?" if value is None else repr(value.value)


def get(node: Node, table: Mapping[str, tuple], name: str) -> object:
    """The current value of parameter `name` of `table`: floats (and float lists) as floats,
    lists as lists, an unset string array as []. ConfigError for a value of the wrong type
    (a float parameter is dynamically typed)."""
    try:
        value = node.get_parameter(name).value
    except ParameterUninitializedException:
        return []
    return coerce(table, name, value)


def coerce(table: Mapping[str, tuple], name: str, value: object) -> object:
    """`value` of parameter `name` of `table` as `get` gives it: floats (and float lists) as
    floats, lists as lists. A double array set at runtime arrives as an array.array. ConfigError
    for a value of the wrong type."""
    default = table[name][0]
    if default == DOUBLE_ARRAY:
        return [float(v) for v in value]
    if _is_float(default):
        if not _is_number(value):
            raise ConfigError(f"parameter {name}: expected a number, got {validate.excerpt(value)}")
        return float(value)
    if _is_float_list(default):
        sequence = isinstance(value, (list, tuple, array.array))
        if not sequence or not all(_is_number(v) for v in value):
            raise ConfigError(f"parameter {name}: expected numbers, got {validate.excerpt(value)}")
        return [float(v) for v in value]
    return list(value) if isinstance(default, list) else value


def add_model_paths(paths: Iterable[str]) -> None:
    """Put the model roots `paths` in front of GRASP_QUALITY_MODEL_PATH
    (grasp_quality.model.registry).

    The variable is process-wide: every engine of this process (and any process it starts)
    sees the roots. Nodes call this once, at start, from their `model_paths` parameter; it is
    not changed later.
    """
    roots = [str(p) for p in paths if p]
    if roots:
        old = os.environ.get(registry.MODEL_PATH_ENV, "")
        os.environ[registry.MODEL_PATH_ENV] = os.pathsep.join(roots + ([old] if old else []))


def make_engine(
    *,
    hand: str,
    object_id: str,
    materials_file: str = "",
    model_paths: Iterable[str] = (),
    tolerance: float = DEFAULT_CONTACT_TOLERANCE,
    cone_edges: int | None = None,
    smooth_angle: float = DEFAULT_SMOOTH_ANGLE,
) -> Engine:
    """The node's Engine, with the models `hand` and `object_id` loaded now (a bad id fails at
    start and the first evaluation is fast).

    materials_file : the friction table ("" : the installed one); the Engine passes it to the
      model loader itself, so no environment variable is set for it.
    model_paths : extra model roots, see `add_model_paths` (process-wide).
    tolerance : contact tolerance, metres (> 0); cone_edges : the engine's default pyramid
      sides (None: the Engine's default); smooth_angle : contact regions' smooth angle,
      radians (parameter contact_smooth_angle).
    ConfigError names the parameter at fault.
    """
    try:
        validate.tolerance(tolerance)
    except GraspInputError:
        raise ConfigError(
            f"parameter contact_tolerance: {tolerance} must be > 0 (metres)"
        ) from None
    if cone_edges is not None:
        try:
            validate.cone_edges(cone_edges, capped=True)
        except GraspInputError:
            raise ConfigError(
                f"parameter cone_edges: {cone_edges} is not in "
                f"{MIN_CONE_EDGES}..{MAX_CONE_EDGES} (a pyramid needs "
                f"{MIN_CONE_EDGES} sides; more than the limit wedges the server)"
            ) from None
    try:
        validate.smooth_angle(smooth_angle)
    except GraspInputError as exc:
        raise ConfigError(f"parameter contact_smooth_angle: {exc}") from None
    missing = [str(p) for p in model_paths if p and not os.path.isdir(p)]
    if missing:  # a misspelt root would show only as an unknown model id later
        raise ConfigError(f"parameter model_paths: {', '.join(missing)}: no such directory")
    add_model_paths(model_paths)
    if materials_file and not os.path.isfile(materials_file):
        raise ConfigError(f"parameter materials_file: {materials_file}: no such file")
    options = {"tolerance": float(tolerance), "smooth_angle": float(smooth_angle)}
    if cone_edges is not None:
        options["cone_edges"] = cone_edges
    try:
        engine = Engine(materials_file or None, **options)
        engine.load(hand, object_id)
    except GraspInputError as exc:
        raise ConfigError(f"parameters hand/object/materials_file/model_paths: {exc}") from None
    return engine


#: QoS of outputs whose latest message stays available to a late subscriber (RViz started
#: after the evaluation, a search's progress): reliable, transient local, depth 1.
LATCHED_QOS = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: Requests the service queues: with the default depth of 10, requests beyond the 10th in flight
#: are dropped unanswered (a search sends many at once). Clients sending that many need the same
#: depth on their side for the responses: use `service_qos()` for both.
SERVICE_QUEUE_DEPTH = 1000


def service_qos() -> QoSProfile:
    """QoS of evaluate_grasp (server and clients): reliable, volatile, SERVICE_QUEUE_DEPTH deep."""
    return QoSProfile(
        depth=SERVICE_QUEUE_DEPTH,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def help_text(argv: Sequence[str] | None, doc: str, table: Mapping[str, tuple]) -> str | None:
    """The node's --help text when `argv` (sys.argv by default) asks for it outside its ROS
    arguments (-h, --help; rclpy's remove_ros_args decides which those are: before --ros-args,
    or after the `--` that ends them), else None: the module docstring `doc`'s first two
    paragraphs (what the node is, how it is run) and every parameter of `table` with its
    default and description. Malformed ROS arguments give None: rclpy.init reports them."""
    try:
        own = remove_ros_args(None if argv is None else list(argv))
    except RuntimeError:  # rclpy's RCLInvalidROSArgsError
        return None
    if not any(a in ("-h", "--help") for a in own):
        return None
    paragraphs = doc.strip().split("\n\n")
    lines = ["\n\n".join(paragraphs[:2]), "", "Parameters (-p name:=value, or --params-file):"]
    for name, entry in table.items():
        default, read_only, text = entry[:3]
        shown = "(unset)" if default is None or default == DOUBLE_ARRAY else repr(default)
        lines.append(f"  {name} = {shown}{' (read-only)' if read_only else ''}: {text}")
    return "\n".join(lines)
