"""ROS 2 bags of the suite's messages, written and read with rosbags (MCAP storage).

The custom types are registered from the interface package's own .msg/.srv files (installed in
share/grasp_quality_msgs, or the source tree before a build), so the bags carry the same
definitions and RIHS01 hashes that rosidl generates: `ros2 bag`, Foxglove and any MCAP reader
open them.
"""

import array
import functools
import importlib
import pathlib
import re
import struct

import numpy as np
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from grasp_quality.installed import installed

PACKAGE = "grasp_quality_msgs"
_SOURCE = pathlib.Path(__file__).resolve().parents[2] / PACKAGE


def interface_dir() -> pathlib.Path:
    """Directory holding msg/ and srv/ of grasp_quality_msgs (installed share, else source)."""
    msg = installed("share", PACKAGE, "msg", kind="dir")
    if msg is not None:
        return msg.parent
    if (_SOURCE / "msg").is_dir():
        return _SOURCE
    raise FileNotFoundError(f"{PACKAGE} interface files not found (source {PACKAGE} or build it)")


@functools.lru_cache(maxsize=1)
def typestore() -> Typestore:
    """A rosbags typestore for ROS 2 Jazzy plus every grasp_quality_msgs message and service."""
    store = get_typestore(Stores.ROS2_JAZZY)
    root = interface_dir()
    types = {}
    for path in sorted((root / "msg").glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"{PACKAGE}/msg/{path.stem}"))
    own = "|".join(sorted(path.stem for path in (root / "msg").glob("*.msg")))
    for path in sorted((root / "srv").glob("*.srv")):
        # qualify our own message types: inside a .srv they would resolve to pkg/srv/msg/Name
        text = re.sub(rf"^({own})\b", rf"{PACKAGE}/\1", path.read_text(), flags=re.M)
        request, response = text.split("\n---\n", 1)
        for part, text in (("Request", request), ("Response", response)):
            name = f"{PACKAGE}/srv/{path.stem}_{part}"
            # get_types_from_msg files a srv type under pkg/srv/msg/Name: put it at pkg/srv/Name
            for key, value in get_types_from_msg(text, name).items():
                types[key.replace("/srv/msg/", "/srv/")] = value
    store.register(types)
    return store


def ros_type_name(msg: object) -> str:
    """'pkg/msg/Name' (or pkg/srv/Name_Request) of an rclpy message instance."""
    module = type(msg).__module__.split(".")
    return f"{module[0]}/{module[1]}/{type(msg).__name__}"


def to_rosbags(msg: object, store: Typestore | None = None) -> object:
    """Convert an rclpy message to the equivalent rosbags message (field by field)."""
    store = store or typestore()
    cls = store.types[ros_type_name(msg)]
    values = {}
    for field in msg.get_fields_and_field_types():
        values[field] = _convert(getattr(msg, field), store)
    return cls(**values)


def _convert(value, store):
    if hasattr(value, "get_fields_and_field_types"):
        return to_rosbags(value, store)
    if isinstance(value, array.array):
        return np.array(value, dtype=np.dtype(value.typecode))
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, (list, tuple)):
        return [_convert(v, store) for v in value]
    return value


def serialize(msg: object, store: Typestore | None = None) -> bytes:
    """CDR bytes of an rclpy message, exact in length (via rosbags).

    rosbags' serializers read the fields by attribute, so the rclpy message goes in as it is;
    only its primitive sequences (array.array in rclpy) are handed over as numpy views
    (`_as_rosbags`). The same bytes as serializing `to_rosbags(msg)`, a few times faster.
    """
    store = store or typestore()
    return bytes(store.serialize_cdr(_as_rosbags(msg), ros_type_name(msg)))


class _View:
    """Fields of an rclpy message as rosbags' serializers read them (attributes)."""

    def __init__(self, fields: dict) -> None:
        self.__dict__.update(fields)


@functools.cache
def _plan(cls: type) -> tuple:
    """(name, nested) of the fields of rclpy message class `cls` that may need converting:
    messages and sequences of them whose type holds such a field somewhere (nested True; a
    Contact's points and vectors are passed over), primitive sequences and arrays (False)."""
    plan = []
    for name, kind in cls._fields_and_field_types.items():
        element = kind
        if kind.startswith("sequence<"):  # sequence<pkg/Name> or sequence<double, 3>
            element = kind[len("sequence<") : -1].split(",")[0]
        element = element.split("[")[0]  # pkg/Name[3], double[36]
        if "/" in element:
            nested = _message_class(element)
            if nested is None or _plan(nested):
                plan.append((name, True))
        elif element != kind:
            plan.append((name, False))
    return tuple(plan)


@functools.cache
def _message_class(name: str) -> type | None:
    """The rclpy class of message type 'pkg/Name', None when it cannot be imported (its fields
    are then walked, as any nested message's may need converting)."""
    package, _, message = name.partition("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), message)
    except (ImportError, AttributeError):
        return None


def _as_rosbags(msg):
    """`msg` itself when rosbags can serialize it as it is, else a _View of converted fields."""
    changed = {}
    for name, nested in _plan(type(msg)):
        value = getattr(msg, name)
        if nested:
            if isinstance(value, list):
                new = [_as_rosbags(v) for v in value]
                if any(a is not b for a, b in zip(new, value)):
                    changed[name] = new
            else:
                new = _as_rosbags(value)
                if new is not value:
                    changed[name] = new
        elif isinstance(value, array.array):
            changed[name] = np.frombuffer(value, dtype=np.dtype(value.typecode))
    if not changed:
        return msg
    fields = {name: getattr(msg, name) for name in msg._fields_and_field_types}
    fields.update(changed)
    return _View(fields)


def rosbags_qos(profile: object) -> Qos:
    """The rosbags Qos of an rclpy QoSProfile (what the bag records as offered_qos_profiles, so
    that a replay offers the same durability: a latched topic stays latched)."""

    def enum(cls, value):
        name = getattr(value, "name", str(value)).upper()
        return cls[name] if name in cls.__members__ else cls.UNKNOWN

    def span(duration):
        ns = int(getattr(duration, "nanoseconds", 0))
        return QosTime(ns // 10**9, ns % 10**9)

    return Qos(
        history=enum(QosHistory, profile.history),
        depth=int(profile.depth),
        reliability=enum(QosReliability, profile.reliability),
        durability=enum(QosDurability, profile.durability),
        deadline=span(profile.deadline),
        lifespan=span(profile.lifespan),
        liveliness=enum(QosLiveliness, profile.liveliness),
        liveliness_lease_duration=span(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


class BagWriter:
    """Append rclpy messages to an MCAP bag, one connection per topic.

    Each write reaches the file at once: rosbags' MCAP writer otherwise keeps up to 1 MiB in
    memory and writes the summary and metadata.yaml only on close, so a killed process would
    leave an empty file. After a kill the file holds every message written (no footer, no
    metadata.yaml): `recover_bag` makes a complete bag of it. One chunk per message.

    qos : {topic: rclpy QoSProfile} offered by the publisher of each topic; recorded as the
    connection's offered_qos_profiles (`ros2 bag play` offers them again).

    >>> with BagWriter("bags/run") as bag:
    ...     bag.write("/grasp_quality", msg, stamp_ns)
    """

    def __init__(self, path: str | pathlib.Path, qos: dict | None = None) -> None:
        self.path = pathlib.Path(path)
        self.qos = dict(qos or {})
        self.store = typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._connections = {}

    def __enter__(self):
        self._writer.open()
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def write(self, topic: str, msg: object, stamp_ns: int) -> None:
        """Write one rclpy message at `stamp_ns` (int nanoseconds) on `topic`."""
        name = ros_type_name(msg)
        if topic not in self._connections:
            offered = [rosbags_qos(self.qos[topic])] if topic in self.qos else []
            self._connections[topic] = self._writer.add_connection(
                topic, name, typestore=self.store, offered_qos_profiles=offered
            )
        self._writer.write(self._connections[topic], int(stamp_ns), serialize(msg, self.store))
        # put the message on disk now (rosbags 0.11 MCAP storage: close the chunk, flush);
        # test/ros/test_search.py kills a search and checks that its records survive
        storage = self._writer.storage
        storage.close_chunk()
        storage.bio.flush()


def read_unfinished_mcap(path: str | pathlib.Path) -> tuple[dict, list]:
    """Channels and messages of an MCAP file, also one whose writer was killed (no footer).

    Reads the records up to the first torn one with the mcap library's stream reader.
    Returns (channels {id: (topic, type name)}, messages [(channel id, log time ns, bytes)]).
    Raises FileNotFoundError, or ValueError when the file holds no readable record.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    schemas, channels, messages = {}, {}, []
    with open(path, "rb") as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
                elif isinstance(record, Message):
                    messages.append((record.channel_id, record.log_time, bytes(record.data)))
        except (McapError, EOFError, ValueError, struct.error):
            pass  # the torn tail of a killed writer
    if not channels:
        raise ValueError(f"{path}: no readable MCAP records")
    return channels, messages


class RecoverError(ValueError):
    """A bag that cannot be recovered: the message is one line naming the path and why."""


def recover_bag(
    src: str | pathlib.Path, dst: str | pathlib.Path | None = None
) -> tuple[pathlib.Path, int]:
    """Rebuild a complete bag from the MCAP file of a bag whose writer was killed.

    src : the bag directory (or its .mcap file); dst : the new bag directory (default
    <src>_recovered, which must not exist). Schemas, channels and messages are copied byte for
    byte. Returns (dst, number of messages). RecoverError (one line: the path and the problem)
    for a missing source, a directory without .mcap, a file without readable records, an
    existing or unwritable output.
    """
    src = pathlib.Path(src)
    if not src.exists():
        raise RecoverError(f"{src}: no such bag directory or file")
    try:
        files = [src] if src.is_file() else sorted(src.glob("*.mcap"))
    except OSError as exc:
        raise RecoverError(f"{src}: cannot read: {exc.strerror or exc}") from None
    if not files:
        raise RecoverError(f"{src}: no .mcap file in it")
    try:
        channels, messages = read_unfinished_mcap(files[0])
    except OSError as exc:
        raise RecoverError(f"{files[0]}: cannot read: {exc.strerror or exc}") from None
    except ValueError:
        raise RecoverError(f"{files[0]}: no readable MCAP records (not an MCAP bag?)") from None
    dst = (
        pathlib.Path(dst) if dst else files[0].parent.with_name(files[0].parent.name + "_recovered")
    )
    if dst.exists():
        raise RecoverError(f"{dst}: exists (not overwriting; remove it or name another output)")
    store = typestore()
    try:
        with Writer(dst, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            conns = {
                cid: writer.add_connection(topic, msgtype, typestore=store)
                for cid, (topic, msgtype) in channels.items()
            }
            for cid, stamp, data in messages:
                writer.write(conns[cid], stamp, data)
    except (OSError, WriterError) as exc:
        cause = exc.__cause__ if exc.__cause__ is not None else exc
        raise RecoverError(
            f"{dst}: cannot write: {getattr(cause, 'strerror', None) or cause}"
        ) from None
    except KeyError as exc:
        raise RecoverError(f"{files[0]}: unknown message type {exc} in the bag") from None
    return dst, len(messages)
