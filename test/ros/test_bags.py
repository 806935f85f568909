"""Every custom message round-trips through an MCAP bag: rclpy -> rosbags writer -> rosbags
reader -> CDR -> rclpy deserialize, with the types registered from the package's .msg files."""

import rclpy.serialization as rclpy_serialization
from geometry_msgs.msg import Point, Vector3
from rosbags.highlevel import AnyReader

from grasp_quality_msgs.msg import (
    Contact,
    GraspQuality,
    GraspRequest,
    SearchProgress,
    SearchRecord,
)
from grasp_quality_node import bags


def _contact():
    c = Contact(link="f1_distal", type=Contact.LINE, friction=1.0, edges_per_vertex=2)
    c.vertices = [Point(x=0.01, y=0.02, z=-0.03), Point(x=0.011, y=0.05, z=-0.03)]
    c.position = Point(x=0.0105, y=0.035, z=-0.03)
    c.normal = Vector3(x=0.0, y=0.0, z=1.0)
    c.cone_edges = [Vector3(x=1.0, y=0.0, z=1.0), Vector3(x=-1.0, y=0.0, z=1.0)] * 2
    return c


def _quality():
    q = GraspQuality(
        hand="barrett",
        object="phone",
        status="ok",
        force_closure=True,
        epsilon=0.25,
        volume=0.8,
        max_radius=0.105,
        cone_edges=8,
        compute_time=0.012,
        reason="",
        dropped=["f2_distal: vertex on edge"],
    )
    q.header.frame_id = "phone"
    q.header.stamp.sec = 12
    q.hand_pose.position.x = 0.1
    q.hand_pose.orientation.w = 1.0
    q.joint_state.name = ["spread", "f1_proximal"]
    q.joint_state.position = [0.0, 1.2]
    q.contacts = [_contact(), _contact()]
    q.worst_wrench.force.z = -0.1
    q.worst_wrench.torque.x = 0.2
    return q


def _messages():
    record = SearchRecord(
        index=7,
        coordinates=["y", "z"],
        values=[0.015, -0.03],
        status="evaluated",
        server="/evaluate_grasp",
        quality=_quality(),
    )
    record.hand_pose.orientation.w = 1.0
    record.request = GraspRequest(hand="barrett", object="phone", as_given=False, cone_edges=8)
    record.request.joints.name = ["spread"]
    record.request.joints.position = [0.3]
    record.request.hand_pose = record.hand_pose
    progress = SearchProgress(total=82, done=10, collisions=2, force_closure=5, best_epsilon=0.2)
    return {
        "/contact": _contact(),
        "/quality": _quality(),
        "/record": record,
        "/request": record.request,
        "/progress": progress,
    }


def _assert_same(a, b, path="msg"):
    assert type(a) is type(b), path
    for field in a.get_fields_and_field_types():
        va, vb = getattr(a, field), getattr(b, field)
        if hasattr(va, "get_fields_and_field_types"):
            _assert_same(va, vb, f"{path}.{field}")
        elif isinstance(va, (list, tuple)) and va and hasattr(va[0], "get_fields_and_field_types"):
            assert len(va) == len(vb), f"{path}.{field}"
            for i, (x, y) in enumerate(zip(va, vb)):
                _assert_same(x, y, f"{path}.{field}[{i}]")
        else:
            assert (
                list(va) == list(vb)
                if isinstance(va, (list, tuple)) or hasattr(va, "tolist")
                else va == vb
            ), f"{path}.{field}: {va!r} != {vb!r}"


def test_every_custom_message_round_trips_through_mcap(tmp_path):
    messages = _messages()
    path = tmp_path / "roundtrip"
    with bags.BagWriter(path) as bag:
        for i, (topic, msg) in enumerate(messages.items()):
            bag.write(topic, msg, 1_000 + i)
    assert list(path.glob("*.mcap")), "no MCAP file written"

    seen = {}
    with AnyReader([path], default_typestore=bags.typestore()) as reader:
        for connection, _stamp, raw in reader.messages():
            decoded = reader.deserialize(raw, connection.msgtype)  # rosbags can read it ...
            cdr = bags.typestore().serialize_cdr(decoded, connection.msgtype)
            cls = type(messages[connection.topic])
            seen[connection.topic] = rclpy_serialization.deserialize_message(bytes(cdr), cls)
    assert set(seen) == set(messages)
    for topic, msg in messages.items():
        _assert_same(msg, seen[topic], topic)


def test_serialize_gives_the_bytes_of_the_field_by_field_conversion():
    """bags.serialize hands rclpy messages to rosbags as they are (primitive sequences as numpy
    views): the same CDR bytes as the full conversion to rosbags messages, and rclpy decodes
    them to the message written (sequences of numbers, strings and messages, fixed arrays,
    nested messages; empty and filled)."""
    store = bags.typestore()
    messages = {**_messages(), "/empty_record": SearchRecord(), "/empty_quality": GraspQuality()}
    for topic, msg in messages.items():
        name = bags.ros_type_name(msg)
        fast = bags.serialize(msg, store)
        assert fast == bytes(store.serialize_cdr(bags.to_rosbags(msg, store), name)), topic
        _assert_same(msg, rclpy_serialization.deserialize_message(fast, type(msg)), topic)


def test_registered_types_match_rosidl_hashes():
    """The bags carry the RIHS01 hashes that rosidl generated for the built interfaces."""
    import json

    store = bags.typestore()
    root = bags.interface_dir()
    files = sorted(root.glob("msg/*.json")) + sorted(root.glob("srv/*.json"))
    assert len(files) >= 5
    checked = 0
    for path in files:
        for entry in json.loads(path.read_text())["type_hashes"]:
            name = entry["type_name"]
            if name.startswith("grasp_quality_msgs/") and name in store.types:
                assert store.hash_rihs01(name) == entry["hash_string"], name
                checked += 1
    assert checked >= 6


def test_bags_open_in_an_independent_mcap_reader(tmp_path):
    """Not only rosbags: the MCAP library of the format's authors reads the file, with our
    schemas (ros2msg encoding) and one channel per topic."""
    from mcap.reader import make_reader

    messages = _messages()
    path = tmp_path / "plain_mcap"
    with bags.BagWriter(path) as bag:
        for i, (topic, msg) in enumerate(messages.items()):
            for k in range(3):
                bag.write(topic, msg, 10 * i + k)
    (mcap_file,) = path.glob("*.mcap")
    with open(mcap_file, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        topics = {
            c.topic: schemas_by_id
            for c in summary.channels.values()
            for schemas_by_id in [summary.schemas[c.schema_id].name]
        }
        counts = {}
        for _schema, channel, _message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert topics["/quality"] == "grasp_quality_msgs/msg/GraspQuality"
    assert topics["/record"] == "grasp_quality_msgs/msg/SearchRecord"
    assert schemas["grasp_quality_msgs/msg/GraspQuality"].encoding == "ros2msg"
    assert b"float64 epsilon" in schemas["grasp_quality_msgs/msg/GraspQuality"].data
    assert counts == {topic: 3 for topic in messages}


def test_the_shipped_bags_hold_the_current_message_definitions():
    """A bag under bags/ (make demo's paper grid, the replay bag) must be re-recorded when a
    message definition changes: its connections' type hashes are the interfaces' as built now,
    and rclpy (what `ros2 bag play` hands to subscribers) reads every message of it."""
    import importlib
    import pathlib
    import subprocess

    top = pathlib.Path(__file__).resolve().parents[2]
    root = top / "bags"
    # the bags in git (a developer's own runs under bags/ are not shipped)
    listed = subprocess.run(
        ["git", "ls-files", "--", "bags/*metadata.yaml"],
        cwd=top,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    found = sorted((top / name).parent for name in listed)
    assert len(found) >= 2, found
    store = bags.typestore()
    for path in found:
        with AnyReader([path], default_typestore=store) as reader:
            for c in reader.connections:
                assert c.digest == store.hash_rihs01(c.msgtype), (
                    f"{path.relative_to(root)}: {c.topic} was recorded with another {c.msgtype} "
                    "(regenerate the bag: make demo, or tools/make_replay_bag.py)"
                )
            for c, _, raw in reader.messages():
                pkg, kind, name = c.msgtype.split("/")
                cls = getattr(importlib.import_module(f"{pkg}.{kind}"), name)
                rclpy_serialization.deserialize_message(bytes(raw), cls)
