"""`evaluate_grasp`: call a running evaluate_grasp service and print the answer as YAML.

The stand-in, on machines without the ros2 CLI, for

    ros2 service call /evaluate_grasp grasp_quality_msgs/srv/EvaluateGrasp "{hand: barrett, ...}"

It takes the same request text (YAML, usually flow style, the .srv field names) and prints the
response as YAML on stdout (progress goes to stderr):

    evaluate_grasp "{hand: barrett, object: phone, hand_pose: {position: {z: 0.05},
                     orientation: {x: 0.7071068, y: 0.7071068, z: 0.0, w: 0.0}},
                     joints: {name: [spread], position: [0.0]}}"
    evaluate_grasp --service /server1/evaluate_grasp --timeout 5 --brief "{}"
    evaluate_grasp /evaluate_grasp grasp_quality_msgs/srv/EvaluateGrasp "{...}"   (ros2's order)

Fields left out keep their defaults (an empty request evaluates the default hand and object at the
identity pose). Unknown fields, and values of the wrong type, are refused, naming them.
Exit status: 0 answered with success true, 1 answered with success false, 2 bad request text,
3 no service within --timeout or no answer within --timeout. A request without an answer after
5 s is sent again (a lost response: `grasp_quality_node.clients`).
"""

from __future__ import annotations

import argparse
import array
import importlib
import os
import sys

import numpy as np
import yaml

from grasp_quality.model.yaml_files import parse_yaml
from grasp_quality.validate import excerpt
from grasp_quality_node.clients import call_service, settle

SERVICE = "evaluate_grasp"
TYPE = "grasp_quality_msgs/srv/EvaluateGrasp"

#: integer types and their ranges (Jazzy's generated setters do not check by default)
_INTS = {
    "byte": (0, 255),
    "octet": (0, 255),
    "char": (0, 255),
    "uint8": (0, 255),
    "int8": (-(2**7), 2**7 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
_FLOATS = {"float", "double", "float32", "float64", "long double"}


class RequestError(ValueError):
    """The request text does not fit the request type; the message names the fields."""


def parse_request(text: str, request_type: type) -> object:
    """A request of `request_type` filled from YAML `text` (empty text: all defaults)."""
    try:
        data = parse_yaml(text) if text and text.strip() else {}
    except yaml.YAMLError as exc:
        raise RequestError(f"request is not valid YAML: {exc}") from None
    if data is None:
        data = {}
    request = request_type()
    errors = []
    set_fields(request, data, "", errors)
    if errors:
        raise RequestError("; ".join(errors))
    return request


def set_fields(msg: object, data: object, path: str, errors: list[str]) -> None:
    """Fill message `msg` from mapping `data`; problems are appended to `errors`, each naming
    its field by its dotted path (unknown fields, wrong types, values out of range)."""
    if not isinstance(data, dict):
        errors.append(f"{path or 'request'}: expected a mapping of fields, got {excerpt(data)}")
        return
    fields = msg.get_fields_and_field_types()
    slots = dict(zip(fields, msg.SLOT_TYPES))
    unknown = [str(k) for k in data if k not in fields]
    if unknown:
        names = ", ".join(path + k for k in unknown)
        errors.append(
            f"unknown field(s) {names} (fields of {_type_name(msg)}: {', '.join(fields)})"
        )
    for name, value in data.items():
        if name not in fields:
            continue
        where = path + name
        try:
            setattr(
                msg,
                name,
                _value(getattr(msg, name), fields[name], slots[name], value, where, errors),
            )
        except _Skip:
            pass
        except (AssertionError, TypeError, ValueError, OverflowError) as exc:
            errors.append(f"{where}: {excerpt(value)} does not fit {fields[name]} ({exc})")


class _Skip(Exception):
    pass


def _value(current, type_text, slot, value, where, errors):
    if hasattr(current, "get_fields_and_field_types"):
        if value is None:
            return current
        before = len(errors)
        set_fields(current, value, where + ".", errors)
        if len(errors) > before:
            raise _Skip
        return current
    element = getattr(slot, "value_type", None)
    if element is not None:  # sequence or array
        if not isinstance(value, (list, tuple)):
            errors.append(f"{where}: expected a list ({type_text}), got {excerpt(value)}")
            raise _Skip
        cls = _message_class(element)
        out = []
        for i, item in enumerate(value):
            if cls is not None:
                out.append(_value(cls(), "", None, item, f"{where}[{i}]", errors))
            else:
                out.append(_primitive(_primitive_name(element), item, f"{where}[{i}]", errors))
        return out
    return _primitive(_primitive_name(slot), value, where, errors)


def _primitive(kind, value, where, errors):
    if kind == "boolean":
        if isinstance(value, bool):
            return value
    elif kind in _INTS:
        if isinstance(value, int) and not isinstance(value, bool):
            lo, hi = _INTS[kind]
            if lo <= value <= hi:
                return value
            errors.append(f"{where}: {excerpt(value)} is out of the range of {kind} [{lo}, {hi}]")
            raise _Skip
    elif kind in _FLOATS:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif kind in ("string", "wstring"):
        if isinstance(value, str):
            return value
    else:
        return value
    errors.append(f"{where}: expected a {kind}, got {excerpt(value)}")
    raise _Skip


def _primitive_name(slot):
    name = getattr(slot, "typename", None)
    if name is None:  # BoundedString, UnboundedString, ...
        name = "wstring" if "WString" in type(slot).__name__ else "string"
    return name


def _message_class(slot):
    names = getattr(slot, "namespaces", None)
    if not names:
        return None
    return getattr(importlib.import_module(".".join(names)), slot.name)


def _type_name(msg):
    module = type(msg).__module__.split(".")
    return f"{module[0]}/{module[1]}/{type(msg).__name__}"


def to_plain(msg: object) -> object:
    """A message as plain Python data (dicts, lists, numbers, strings) for YAML output."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (array.array, np.ndarray)):
        return [to_plain(v) for v in msg.tolist()]
    if isinstance(msg, (list, tuple)):
        return [to_plain(v) for v in msg]
    if isinstance(msg, np.generic):
        return msg.item()
    if isinstance(msg, bytes):
        return list(msg)
    return msg


def to_yaml(msg: object, flow: bool = False) -> str:
    """YAML text of a message: block style (as `ros2 topic echo`), or one flow-style line."""
    return yaml.safe_dump(
        to_plain(msg), sort_keys=False, default_flow_style=flow, width=10**9 if flow else 100
    )


def main(argv: list[str] | None = None) -> int:
    import rclpy
    from rclpy.utilities import remove_ros_args

    from grasp_quality_msgs.srv import EvaluateGrasp

    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(
        prog="evaluate_grasp",
        description="Call an evaluate_grasp service "
        "(grasp_quality_msgs/srv/EvaluateGrasp) with a YAML request and print the response as "
        "YAML, like `ros2 service call`.",
    )
    parser.add_argument(
        "values",
        nargs="*",
        default=[],
        help='the request as YAML, e.g. "{hand: barrett, object: phone, '
        'hand_pose: {position: {x: 0.1}}}" (default: {}); or, as in ros2 '
        "service call, SERVICE TYPE VALUES",
    )
    parser.add_argument("--service", default=None, help=f"service name (default: {SERVICE})")
    parser.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        help="seconds to wait for the service, and then for the answer (10)",
    )
    parser.add_argument(
        "--brief",
        action="store_true",
        help="print success, message, epsilon, volume and force_closure only",
    )
    args = parser.parse_args(remove_ros_args(argv)[1:])
    service, text = args.service or SERVICE, "{}"
    if len(args.values) == 1:
        text = args.values[0]
    elif len(args.values) in (2, 3):  # ros2 service call SERVICE TYPE [VALUES]
        service = args.values[0]
        if args.values[1] not in (TYPE, TYPE.replace("/srv/", "/")):
            parser.error(f"service type {args.values[1]!r}: this command calls {TYPE} only")
        if args.service and args.service != service:
            parser.error(f"two service names: {service} and --service {args.service}")
        text = args.values[2] if len(args.values) == 3 else "{}"
    elif args.values:
        parser.error("expected VALUES, or SERVICE TYPE [VALUES]")

    try:
        request = parse_request(text, EvaluateGrasp.Request)
    except RequestError as exc:
        print(f"evaluate_grasp: bad request: {exc}", file=sys.stderr)
        return 2

    rclpy.init(args=argv)
    node = rclpy.create_node(f"evaluate_grasp_cli_{os.getpid()}")
    try:
        client = node.create_client(EvaluateGrasp, service)
        print(f"waiting for service {client.srv_name} to become available...", file=sys.stderr)
        if not client.wait_for_service(timeout_sec=args.timeout):
            print(
                f"evaluate_grasp: service {client.srv_name} not available after {args.timeout:g} s",
                file=sys.stderr,
            )
            return 3
        print("requester: making request: " + to_yaml(request, flow=True).strip(), file=sys.stderr)

        def spin_once(timeout_s: float) -> None:
            rclpy.spin_once(node, timeout_sec=timeout_s)

        settle(spin_once)
        response = call_service(client, request, args.timeout, spin_once)
        if response is None:
            print(
                f"evaluate_grasp: no answer from {client.srv_name} within {args.timeout:g} s",
                file=sys.stderr,
            )
            return 3
        if args.brief:
            out = {
                k: to_plain(getattr(response, k))
                for k in ("success", "message", "epsilon", "volume", "force_closure")
            }
            sys.stdout.write(yaml.safe_dump(out, sort_keys=False, width=100))
        else:
            sys.stdout.write(to_yaml(response))
        sys.stdout.flush()
        return 0 if response.success else 1
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
