"""The grasp_analyzer node in its own process: the topic path (hand_pose + joint_states in,
grasp_quality, closed_joint_states and grasp_markers out), its parameters, bad topic input and a
clean shutdown."""
import itertools
import math
import time

import pytest
from geometry_msgs.msg import PoseStamped
from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp
from rcl_interfaces.srv import GetParameters, ListParameters
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from grasp_quality_node.analyzer import PARAMETERS
from grasp_quality_node.markers import NS_POINTS, NS_PYRAMIDS, NS_WORST_FORCE, SLICE_NAMESPACES

pytestmark = pytest.mark.ros


class Stream:
    """Publishes hand_pose and joint_states into one analyzer; collects its three outputs."""

    def __init__(self, ros, proc, frame="object"):
        self.ros, self.proc, self.frame = ros, proc, frame
        self._stamps = itertools.count(1)
        self.pose_pub = ros.publisher(PoseStamped, proc.name_of("hand_pose"))
        self.joints_pub = ros.publisher(JointState, proc.name_of("joint_states"))
        self.quality = ros.subscribe(GraspQuality, proc.name_of("grasp_quality"))
        self.closed = ros.subscribe(JointState, proc.name_of("closed_joint_states"))
        self.markers = ros.subscribe(MarkerArray, proc.name_of("grasp_markers"))
        ros.wait_for_subscribers(self.pose_pub)
        ros.wait_for_subscribers(self.joints_pub)
        # the analyzer's publishers must see our subscriptions too, or a message can be missed
        ros.spin_until(lambda: all(ros.node.count_publishers(proc.name_of(t)) for t in
                                   ("grasp_quality", "closed_joint_states", "grasp_markers")), 10)

    def send(self, grasp, position=None, quaternion=None, joints=None, frame=None, stamp=None):
        """Publish one pose and joint state; stamp (sec, nanosec) defaults to a new one."""
        pose = PoseStamped()
        pose.header.frame_id = self.frame if frame is None else frame
        pose.header.stamp.sec, pose.header.stamp.nanosec = stamp or (next(self._stamps), 0)
        p = grasp["position"] if position is None else position
        q = grasp["quaternion"] if quaternion is None else quaternion
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = map(float, p)
        (pose.pose.orientation.x, pose.pose.orientation.y, pose.pose.orientation.z,
         pose.pose.orientation.w) = map(float, q)
        js = JointState()
        joints = grasp["joints"] if joints is None else joints
        js.name, js.position = list(joints), [float(v) for v in joints.values()]
        self.pose_pub.publish(pose)
        self.joints_pub.publish(js)

    def settle(self, quiet=0.3, timeout=10.0):
        """Spin until no output has arrived for `quiet` seconds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            counts = len(self.quality), len(self.closed), len(self.markers)
            self.ros.spin_for(quiet)
            if counts == (len(self.quality), len(self.closed), len(self.markers)):
                return counts
        raise AssertionError(f"outputs still arriving after {timeout} s")

    def wait(self, count=1, timeout=10.0):
        ok = self.ros.spin_until(lambda: len(self.quality) >= count and len(self.closed) >= count
                                 and len(self.markers) >= count, timeout)
        assert ok, (f"outputs {len(self.quality)}, {len(self.closed)}, {len(self.markers)} "
                    f"(want {count}) after {timeout} s:\n{self.proc.output()}")


@pytest.fixture(scope="module")
def stream(ros, analyzer):
    return Stream(ros, analyzer)


def test_streamed_pose_and_joints_give_quality_closed_joints_and_markers(stream, barrett_grasp):
    stream.send(barrett_grasp, stamp=(7, 0))
    stream.wait()
    q = stream.quality[-1]
    assert (q.hand, q.object, q.status, q.header.frame_id) == ("barrett", "phone", "ok", "object")
    assert (q.header.stamp.sec, q.header.stamp.nanosec) == (7, 0)     # the input's time
    assert q.force_closure and q.epsilon > 0 and q.volume > 0 and q.contacts

    closed = stream.closed[-1]
    values = dict(zip(closed.name, closed.position))
    for joint in ("spread", "f2_spread", "f1_proximal", "f1_distal", "f2_proximal",
                  "f2_distal", "f3_proximal", "f3_distal"):      # every movable joint
        assert joint in values and math.isfinite(values[joint])
    assert values["f1_proximal"] > 0.1
    assert list(closed.name) == list(q.joint_state.name)

    array = stream.markers[-1]
    assert array.markers[0].action == Marker.DELETEALL or len(stream.markers) > 1
    spaces = {m.ns for m in array.markers if m.action == Marker.ADD}
    for ns in (NS_POINTS, NS_PYRAMIDS, NS_WORST_FORCE, *SLICE_NAMESPACES):
        assert ns in spaces, f"{ns} not in {sorted(spaces)}"
    meshes = [m for m in array.markers if m.ns in SLICE_NAMESPACES and m.type == Marker.TRIANGLE_LIST]
    assert len(meshes) >= 2 and all(len(m.points) % 3 == 0 and m.points for m in meshes)
    assert all(m.header.frame_id == "object" for m in array.markers)


def test_unchanged_input_is_not_evaluated_again(stream, barrett_grasp):
    stream.send(barrett_grasp, stamp=(1000, 0))
    stream.wait(len(stream.quality) + 1)
    before = stream.settle()[0]
    stream.send(barrett_grasp, stamp=(1000, 0))       # the same pair again
    stream.ros.spin_for(0.3)
    assert len(stream.quality) == before
    stream.send(barrett_grasp, stamp=(1001, 0))       # a new measurement of the same pose
    stream.wait(before + 1)


def test_stream_faster_than_max_rate_is_evaluated_at_most_max_rate(stream, barrett_grasp):
    before = len(stream.quality)
    start = time.monotonic()
    while time.monotonic() - start < 1.0:             # 50 Hz for one second
        stream.send(barrett_grasp)
        stream.ros.spin_for(0.02)
    stream.ros.spin_for(0.2)
    evaluated = len(stream.quality) - before
    assert 3 <= evaluated <= 13, evaluated            # max_rate 10 Hz (timer jitter allowed)


BAD_TOPIC_INPUT = {
    "NaN in the pose": (dict(position=(0.0, float("nan"), 0.0344)), "NaN"),
    "zero quaternion": (dict(quaternion=(0.0, 0.0, 0.0, 0.0)), "quaternion"),
    "unknown joint": (dict(joints={"thumb_roll": 0.2}), "thumb_roll"),
    "joint value out of limits": (dict(joints={"spread": 7.0}), "limits"),
    "pose in collision": (dict(position=(0.0, 0.0, 0.0)), "collision"),
    "pose in another frame": (dict(frame="world"), "world"),
}


@pytest.mark.parametrize("case", list(BAD_TOPIC_INPUT))
def test_bad_topic_input_warns_once_publishes_nothing_and_the_next_is_evaluated(
        stream, analyzer, barrett_grasp, case):
    fields, word = BAD_TOPIC_INPUT[case]
    stream.send(barrett_grasp)                       # a good pair first: the latest state is good
    stream.wait(len(stream.quality) + 1)
    before = stream.settle()
    log_before = analyzer.output().count("\n")
    for _ in range(3):                               # the same bad input, three times
        stream.send(barrett_grasp, stamp=(500, 0), **fields)
        stream.ros.spin_for(0.12)
    stream.ros.spin_for(0.25)
    assert (len(stream.quality), len(stream.closed), len(stream.markers)) == before, case
    new_lines = analyzer.output().splitlines()[log_before:]
    warnings = [line for line in new_lines if "WARN" in line]
    assert len(warnings) == 1 and word in warnings[0], "\n".join(new_lines)
    assert analyzer.alive
    stream.send(barrett_grasp)
    stream.wait(before[0] + 1)
    assert stream.quality[-1].force_closure


def test_parameters_are_declared_and_loaded_from_the_config(ros, analyzer):
    names = ros.wait_for_service(ListParameters, analyzer.name_of("grasp_analyzer/list_parameters"))
    listed = set(ros.call(names, ListParameters.Request()).result.names)
    assert set(PARAMETERS) <= listed
    get = ros.wait_for_service(GetParameters, analyzer.name_of("grasp_analyzer/get_parameters"))
    values = ros.call(get, GetParameters.Request(names=["hand", "object", "max_rate",
                                                        "cone_edges", "close_fingers"])).values
    assert [values[0].string_value, values[1].string_value] == ["barrett", "phone"]
    assert values[2].double_value == 10.0 and values[3].integer_value == 8
    assert values[4].bool_value is True


def test_name_namespace_parameters_from_the_command_line_and_clean_shutdown(ros, launch_node,
                                                                              barrett_grasp):
    proc = launch_node("grasp_analyzer", name="analyzer_b", namespace="/second",
                       params_file="config/analyzer.yaml",
                       params={"object_frame": "phone", "max_rate": 50, "cone_edges": 6,
                               "close_fingers": False})
    client = ros.wait_for_service(EvaluateGrasp, "/second/evaluate_grasp", proc=proc)
    request = EvaluateGrasp.Request()
    request.hand_pose.position.z = barrett_grasp["position"][2]
    (request.hand_pose.orientation.x, request.hand_pose.orientation.y,
     request.hand_pose.orientation.z, request.hand_pose.orientation.w) = barrett_grasp["quaternion"]
    response = ros.call(client, request)
    assert response.success, response.message
    assert response.quality.header.frame_id == "phone" and response.quality.cone_edges == 6
    closed = dict(zip(response.quality.joint_state.name, response.quality.joint_state.position))

    # close_fingers false: the measured joints are evaluated as given, the coupled (distal)
    # joints included: a distal joint that broke away keeps its measured value.
    stream = Stream(ros, proc, frame="phone")
    stream.send(barrett_grasp, joints=closed)
    stream.wait()
    q = stream.quality[-1]
    assert q.header.frame_id == "phone" and q.status == "ok" and q.contacts
    given = dict(zip(stream.closed[-1].name, stream.closed[-1].position))
    for joint in ("spread", "f1_proximal", "f2_proximal", "f3_proximal",
                  "f1_distal", "f2_distal", "f3_distal"):
        assert given[joint] == pytest.approx(closed[joint], abs=1e-12)

    # clean shutdown on Ctrl-C: exit code 0, quickly, no traceback
    start = time.monotonic()
    assert proc.stop() == 0
    assert time.monotonic() - start < 5
    assert "Traceback" not in proc.output() and "Exception" not in proc.output(), proc.output()


def test_a_bad_parameter_stops_the_start_with_a_message(launch_node):
    unknown = launch_node("grasp_analyzer", namespace="/bad1", params={"hand": "no_such_hand"})
    edges = launch_node("grasp_analyzer", namespace="/bad2", params={"cone_edges": 2})
    typed = launch_node("grasp_analyzer", namespace="/bad3", params={"close_fingers": "yes"})
    assert [p.wait(20) for p in (unknown, edges, typed)] == [1, 1, 1]
    for proc, word in ((unknown, "no_such_hand"), (edges, "cone_edges"), (typed, "close_fingers")):
        assert word in proc.output() and "Traceback" not in proc.output(), proc.output()
