"""The grasp_analyzer's limits on the topic path and its parameters (issue 11): oversized
joint_states refused with one bounded warning; a pose in another frame drops the stale pose;
rate limiting on the steady clock under use_sim_time; object_frame empty or oversized refused."""

import itertools
import os
import pathlib
import time

import pytest
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from grasp_quality.defaults import (
    MAX_FRAME_ID_LENGTH,
    MAX_JOINTS,
    MAX_MESSAGE_LENGTH,
    MAX_TOPIC_MESSAGE_BYTES,
)
from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp

pytestmark = pytest.mark.ros

CONFIG = pathlib.Path(__file__).resolve().parents[2] / "config"
LOG_LINE_BOUND = MAX_MESSAGE_LENGTH + 200


class Topics:
    """hand_pose / joint_states publishers and grasp_quality / grasp_markers subscriptions of
    one analyzer."""

    def __init__(self, ros, proc):
        self.ros, self.proc = ros, proc
        self.stamps = itertools.count(1)
        self.pose_pub = ros.publisher(PoseStamped, proc.name_of("hand_pose"))
        self.joints_pub = ros.publisher(JointState, proc.name_of("joint_states"))
        self.quality = ros.subscribe(GraspQuality, proc.name_of("grasp_quality"))
        self.markers = ros.subscribe(MarkerArray, proc.name_of("grasp_markers"))
        ros.wait_for_subscribers(self.pose_pub)
        ros.wait_for_subscribers(self.joints_pub)
        ros.spin_until(
            lambda: all(
                ros.node.count_publishers(proc.name_of(t))
                for t in ("grasp_quality", "grasp_markers")
            ),
            10,
        )

    def pose(self, grasp, frame="object", stamp=None):
        msg = PoseStamped()
        msg.header.frame_id = frame
        msg.header.stamp.sec = next(self.stamps) if stamp is None else stamp
        p, q = grasp["position"], grasp["quaternion"]
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = map(float, p)
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = map(float, q)
        self.pose_pub.publish(msg)

    def joints(self, names, positions, stamp=None):
        msg = JointState()
        msg.header.stamp.sec = next(self.stamps) if stamp is None else stamp
        msg.name, msg.position = list(names), [float(v) for v in positions]
        self.joints_pub.publish(msg)

    def good(self, grasp):
        """A good pair; waits for its evaluation and its markers."""
        before, markers = len(self.quality), len(self.markers)
        self.joints(list(grasp["joints"]), list(grasp["joints"].values()))
        self.pose(grasp)
        assert self.ros.spin_until(
            lambda: len(self.quality) > before and len(self.markers) > markers, 10
        ), self.proc.output()[-2000:]
        assert self.quality[-1].force_closure

    def settle(self, quiet=0.3, timeout=10.0):
        """(outputs, markers) once none has arrived for `quiet` seconds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            counts = len(self.quality), len(self.markers)
            self.ros.spin_for(quiet)
            if counts == (len(self.quality), len(self.markers)):
                return counts
        raise AssertionError(f"outputs still arriving after {timeout} s")

    def quiet(self, seconds=0.4):
        """(outputs, markers) after `seconds` of spinning."""
        self.ros.spin_for(seconds)
        return len(self.quality), len(self.markers)


def _warnings(proc, start):
    return [line for line in proc.output().splitlines()[start:] if "WARN" in line]


def _set(ros, proc, name, value):
    client = ros.wait_for_service(
        SetParameters, proc.name_of("grasp_analyzer/set_parameters"), proc=proc
    )
    if isinstance(value, bool):
        v = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    else:
        v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    request = SetParameters.Request(parameters=[Parameter(name=name, value=v)])
    return ros.call(client, request).results[0]


@pytest.fixture(scope="module")
def limited(module_launcher, ros):
    proc = module_launcher(
        "grasp_analyzer", namespace="/limits", params_file=CONFIG / "analyzer.yaml"
    )
    ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    return proc, Topics(ros, proc)


def _deleted(array):
    return bool(array.markers) and all(m.action == Marker.DELETE for m in array.markers)


def test_oversized_joint_states_are_refused_with_one_bounded_warning(limited, barrett_grasp):
    proc, topics = limited
    topics.good(barrett_grasp)
    start = len(proc.output().splitlines())
    outputs, markers = topics.settle()
    n = MAX_JOINTS + 1
    names = [f"arm_joint_{k}" for k in range(n - 1)] + ["spread"]
    for _ in range(3):
        topics.joints(names, [0.0] * n)
        topics.ros.spin_for(0.15)
    topics.pose(barrett_grasp)  # a new pose alone: the refused joint state dropped the last one
    assert topics.quiet() == (outputs, markers + 1)  # nothing evaluated, markers deleted once
    assert _deleted(topics.markers[-1])
    warnings = _warnings(proc, start)
    assert len(warnings) == 1, warnings
    assert f"{n} names" in warnings[0] and str(MAX_JOINTS) in warnings[0]
    assert len(warnings[0]) <= LOG_LINE_BOUND and "arm_joint_" not in warnings[0]
    topics.good(barrett_grasp)  # a good joint state again: evaluated


def test_pose_in_another_frame_drops_the_stale_pose(limited, barrett_grasp):
    proc, topics = limited
    topics.good(barrett_grasp)
    start = len(proc.output().splitlines())
    outputs, markers = topics.settle()
    topics.pose(barrett_grasp, frame="world" + "d" * 10**5)  # another frame, and a long id
    topics.ros.spin_for(0.2)
    topics.joints(["spread"], [0.0])  # a new joint state must not re-evaluate the last pose
    assert topics.quiet() == (outputs, markers + 1)
    assert _deleted(topics.markers[-1])
    warnings = _warnings(proc, start)
    assert len(warnings) == 1 and "hand_pose in frame 'worldd" in warnings[0], warnings
    assert len(warnings[0]) <= LOG_LINE_BOUND and "100005 characters" in warnings[0]
    topics.good(barrett_grasp)


def test_use_sim_time_keeps_rate_limited_evaluations(launch_node, ros, barrett_grasp):
    proc = launch_node("grasp_analyzer", namespace="/simtime", params_file=CONFIG / "analyzer.yaml")
    ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    result = _set(ros, proc, "use_sim_time", True)  # no /clock is published
    assert result.successful, result.reason
    topics = Topics(ros, proc)
    before = len(topics.quality)
    start = time.monotonic()
    while time.monotonic() - start < 1.0:  # 50 Hz for one second, new stamps each
        topics.joints(list(barrett_grasp["joints"]), list(barrett_grasp["joints"].values()))
        topics.pose(barrett_grasp)
        ros.spin_for(0.02)
    ros.spin_for(0.3)
    evaluated = len(topics.quality) - before
    assert 3 <= evaluated <= 13, evaluated  # max_rate 10 Hz on the steady clock


def test_object_frame_empty_or_oversized_is_refused_at_runtime(limited, ros):
    proc, _ = limited
    for value, word in (("", "empty"), ("f" * 10**5, "100000 characters")):
        result = _set(ros, proc, "object_frame", value)
        assert not result.successful
        assert "object_frame" in result.reason and word in result.reason, result.reason[:300]
        assert len(result.reason) < 500
    get = ros.wait_for_service(GetParameters, proc.name_of("grasp_analyzer/get_parameters"))
    (kept,) = ros.call(get, GetParameters.Request(names=["object_frame"])).values
    assert kept.string_value == "object"
    ok = _set(ros, proc, "object_frame", "f" * MAX_FRAME_ID_LENGTH)
    assert ok.successful, ok.reason
    assert _set(ros, proc, "object_frame", "object").successful


@pytest.mark.parametrize("value", ["", "f" * (MAX_FRAME_ID_LENGTH + 1)])
def test_object_frame_empty_or_oversized_is_refused_at_start(launch_node, value):
    proc = launch_node(
        "grasp_analyzer",
        namespace="/badframe",
        params_file=CONFIG / "analyzer.yaml",
        params={"object_frame": value},
    )
    assert proc.wait(30) == 1
    out = proc.output()
    assert "cannot start" in out and "object_frame" in out, out[-2000:]


def test_the_analyzer_uses_its_fast_dds_profile_unless_one_is_configured():
    from xml.etree import ElementTree

    from grasp_quality_node.startup import use_bounded_dds_memory

    env = {"AMENT_PREFIX_PATH": os.environ.get("AMENT_PREFIX_PATH", "")}
    profile = use_bounded_dds_memory(env)
    assert profile is not None and profile.is_file()
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(profile)
    assert env["RMW_FASTRTPS_USE_QOS_FROM_XML"] == "1"
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ElementTree.parse(profile).getroot()
    policies = [e.text for e in root.iterfind(".//f:historyMemoryPolicy", ns)]
    assert policies == ["DYNAMIC"] * 3  # default writer, service replies, default reader
    modes = {
        w.get("profile_name"): w.find(".//f:publishMode/f:kind", ns).text
        for w in root.iterfind("f:data_writer", ns)
    }
    # rmw_fastrtps's own defaults: synchronous topics, asynchronous service replies
    assert sorted(modes.values()) == ["ASYNCHRONOUS", "SYNCHRONOUS"]
    assert modes["service"] == "ASYNCHRONOUS"
    for theirs in (
        {"FASTRTPS_DEFAULT_PROFILES_FILE": "/mine.xml"},
        {"RMW_FASTRTPS_USE_QOS_FROM_XML": "0"},
        {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"},
    ):
        env = dict(theirs)
        assert use_bounded_dds_memory(env) is None and env == theirs  # left as configured


def test_the_analyzer_logs_its_fast_dds_profile(limited):
    proc, _ = limited
    assert "Fast DDS profile" in proc.output() and "fastdds.xml" in proc.output()


def test_a_topic_message_over_the_byte_cap_is_refused_unread(limited, barrett_grasp):
    proc, topics = limited
    topics.good(barrett_grasp)
    start = len(proc.output().splitlines())
    outputs, markers = topics.settle()
    names = ["n" * 200] * 3000  # few enough bytes per name, too many bytes in all
    topics.joints(names, [0.0] * 3000)
    topics.ros.spin_for(0.2)
    topics.pose(barrett_grasp)  # the refused joint state dropped the last one
    assert topics.quiet() == (outputs, markers + 1)
    warnings = _warnings(proc, start)
    assert len(warnings) == 1 and "refused unread" in warnings[0], warnings
    assert str(MAX_TOPIC_MESSAGE_BYTES) in warnings[0] and len(warnings[0]) <= LOG_LINE_BOUND
    topics.good(barrett_grasp)


def test_a_model_paths_entry_that_is_no_directory_stops_the_start(tmp_path):
    """A misspelt root would show only later, as an unknown hand or object id."""
    from grasp_quality_node import params

    missing = str(tmp_path / "my_modles")
    try:
        params.make_engine(hand="barrett", object_id="phone", model_paths=[missing])
    except params.ConfigError as exc:
        assert str(exc) == f"parameter model_paths: {missing}: no such directory"
    else:
        raise AssertionError("no ConfigError")
