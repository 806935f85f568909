"""Late joiners: the analyzer's outputs are latched (transient local, depth 1), so a subscriber
that comes after an evaluation (RViz started late) still gets its result, and the markers of an
evaluation nobody was watching are drawn when the first marker subscriber comes."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_node import params

pytestmark = pytest.mark.ros


def test_a_subscriber_after_the_evaluation_gets_its_result(launch_node, ros, barrett_grasp):
    proc = launch_node("grasp_analyzer", namespace="/late", params={"max_rate": 20.0})
    pose_pub = ros.publisher(PoseStamped, proc.name_of("hand_pose"))
    joints_pub = ros.publisher(JointState, proc.name_of("joint_states"))
    ros.wait_for_subscribers(pose_pub, timeout=30)
    ros.wait_for_subscribers(joints_pub)
    # a volatile subscriber only to learn that the evaluation happened
    first = ros.subscribe(GraspQuality, proc.name_of("grasp_quality"))
    ros.spin_until(lambda: ros.node.count_publishers(proc.name_of("grasp_quality")), 10)
    p, q = barrett_grasp["position"], barrett_grasp["quaternion"]
    joints = JointState(name=list(barrett_grasp["joints"]), position=[0.0])

    def send(attempt):  # every attempt a new stamp in second 42, or it is not evaluated again
        pose = PoseStamped()
        pose.header.frame_id = "object"
        pose.header.stamp.sec, pose.header.stamp.nanosec = 42, attempt
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = map(float, p)
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = map(float, q)
        pose_pub.publish(pose)
        joints_pub.publish(joints)

    assert ros.send_until(send, lambda: first, 30), proc.output()
    seen = 0
    while seen != len(first):  # the evaluations are over (a resent pair's too): nothing more comes
        seen = len(first)
        ros.spin_for(0.5)
    # now the late joiners, with the QoS the analyzer offers
    late_q = ros.subscribe(GraspQuality, proc.name_of("grasp_quality"), qos=params.LATCHED_QOS)
    late_j = ros.subscribe(JointState, proc.name_of("closed_joint_states"), qos=params.LATCHED_QOS)
    late_m = ros.subscribe(MarkerArray, proc.name_of("grasp_markers"), qos=params.LATCHED_QOS)
    assert ros.spin_until(lambda: late_q and late_j and late_m, 15), proc.output()
    got = late_q[-1]
    assert got.header.stamp.sec == 42 and got.epsilon == first[-1].epsilon and got.force_closure
    assert got.status_code == GraspQuality.OK
    assert late_j[-1].header.stamp.sec == 42 and "f1_proximal" in late_j[-1].name
    assert any(m.header.stamp.sec == 42 for m in late_m[-1].markers)
    assert len(late_q) == 1  # depth 1: the last result only


def test_the_installed_rviz_config_shows_the_latched_markers_in_the_object_frame():
    import yaml

    (config,) = (_find_share() / "rviz").glob("*.rviz")
    view = yaml.safe_load(config.read_text())["Visualization Manager"]
    assert view["Global Options"]["Fixed Frame"] == "object"
    (markers,) = [d for d in view["Displays"] if d["Class"].endswith("/MarkerArray")]
    assert markers["Topic"]["Value"] == "/grasp_markers"
    assert markers["Topic"]["Durability Policy"] == "Transient Local"  # as the analyzer offers


def _find_share():
    import os
    import pathlib

    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        share = pathlib.Path(prefix, "share", "grasp_quality_node")
        if prefix and (share / "package.xml").is_file():
            return share
    pytest.fail("grasp_quality_node not installed (run `bash tools/setup.sh`)")


def test_bags_record_the_offered_qos(tmp_path):
    """A latched topic's connection carries transient local durability and depth 1, so a
    replay (`ros2 bag play`) offers it latched again; a topic given no QoS records none."""
    from rosbags.highlevel import AnyReader
    from rosbags.interfaces import QosDurability

    from grasp_quality_msgs.msg import SearchProgress
    from grasp_quality_node import bags

    path = tmp_path / "qos"
    with bags.BagWriter(path, qos={"/search_progress": params.LATCHED_QOS}) as bag:
        bag.write("/search_progress", SearchProgress(total=3), 1)
        bag.write("/other", SearchProgress(total=4), 2)
    with AnyReader([path], default_typestore=bags.typestore()) as reader:
        offered = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    (latched,) = offered["/search_progress"]
    assert latched.durability == QosDurability.TRANSIENT_LOCAL and latched.depth == 1
    assert offered["/other"] == []
