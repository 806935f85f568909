"""The grasp_analyzer node in its own process: the topic path (hand_pose + joint_states in,
grasp_quality, closed_joint_states and grasp_markers out), its parameters (from files, the
command line and SetParameters at runtime), bad topic input and a clean shutdown."""

import itertools
import math
import pathlib
import time

import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp
from grasp_quality_node.analyzer import PARAMETERS
from grasp_quality_node.markers import NS_POINTS, NS_PYRAMIDS, NS_WORST_FORCE, SLICE_NAMESPACES

pytestmark = pytest.mark.ros

CONFIG_MATERIALS = pathlib.Path(__file__).resolve().parents[2] / "config" / "materials.yaml"


class Stream:
    """Publishes hand_pose and joint_states into one analyzer; collects its three outputs."""

    def __init__(self, ros, proc, warmup, frame="object"):
        """warmup: a good grasp (the barrett_grasp fixture) for the first, resent pair."""
        self.ros, self.proc, self.frame = ros, proc, frame
        self._stamps = itertools.count(10_000)  # clear of the explicit stamps below
        self.pose_pub = ros.publisher(PoseStamped, proc.name_of("hand_pose"))
        self.joints_pub = ros.publisher(JointState, proc.name_of("joint_states"))
        self.quality = ros.subscribe(GraspQuality, proc.name_of("grasp_quality"))
        self.closed = ros.subscribe(JointState, proc.name_of("closed_joint_states"))
        self.markers = ros.subscribe(MarkerArray, proc.name_of("grasp_markers"))
        ros.wait_for_subscribers(self.pose_pub)
        ros.wait_for_subscribers(self.joints_pub)
        # the analyzer's publishers must see our subscriptions too, or a message can be missed
        ros.spin_until(
            lambda: all(
                ros.node.count_publishers(proc.name_of(t))
                for t in ("grasp_quality", "closed_joint_states", "grasp_markers")
            ),
            10,
        )
        # one answered pair proves the connections both ways (send_until resends a lost first
        # pair; later pairs are sent once); its outputs are not the tests'
        self.send_good(warmup, resend=True)
        for got in (self.quality, self.closed, self.markers):
            got.clear()

    def send(self, grasp, position=None, quaternion=None, joints=None, frame=None, stamp=None):
        """Publish one pose and joint state; stamp (sec, nanosec) defaults to a new one."""
        pose = PoseStamped()
        pose.header.frame_id = self.frame if frame is None else frame
        pose.header.stamp.sec, pose.header.stamp.nanosec = stamp or (next(self._stamps), 0)
        p = grasp["position"] if position is None else position
        q = grasp["quaternion"] if quaternion is None else quaternion
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = map(float, p)
        (
            pose.pose.orientation.x,
            pose.pose.orientation.y,
            pose.pose.orientation.z,
            pose.pose.orientation.w,
        ) = map(float, q)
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

    def send_good(self, grasp, timeout=20.0, resend=False, **fields):
        """Publish a good pair and wait for all three of its outputs (its marker array is the
        one that adds markers: it is drawn after the quality is published), then for quiet;
        returns the counts (quality, closed, markers). With `resend`, an unanswered pair is
        sent again with a new stamp (`RosClient.send_until`) and the outputs awaited are the
        last pair's (the analyzer evaluates the latest pair only: nothing comes after them)."""
        stamps = []

        def send(attempt):
            stamps.append((next(self._stamps), 0))
            self.send(grasp, stamp=stamps[-1], **fields)

        def mine(header):
            return (header.stamp.sec, header.stamp.nanosec) == stamps[-1]

        def answered():
            return (
                any(mine(q.header) for q in self.quality[-3:])
                and any(mine(j.header) for j in self.closed[-3:])
                and any(
                    m.action == Marker.ADD and mine(m.header)
                    for a in self.markers[-3:]
                    for m in a.markers
                )
            )

        if resend:
            ok = self.ros.send_until(send, answered, timeout)
        else:
            send(0)
            ok = self.ros.spin_until(answered, timeout)
        assert ok, f"no outputs of a good pair after {timeout} s:\n{self.proc.output()}"
        return self.settle()

    def wait(self, count=1, timeout=10.0):
        ok = self.ros.spin_until(
            lambda: (
                len(self.quality) >= count
                and len(self.closed) >= count
                and len(self.markers) >= count
            ),
            timeout,
        )
        assert ok, (
            f"outputs {len(self.quality)}, {len(self.closed)}, {len(self.markers)} "
            f"(want {count}) after {timeout} s:\n{self.proc.output()}"
        )


@pytest.fixture(scope="module")
def stream(ros, analyzer, barrett_grasp):
    return Stream(ros, analyzer, barrett_grasp)


def test_streamed_pose_and_joints_give_quality_closed_joints_and_markers(stream, barrett_grasp):
    stream.send(barrett_grasp, stamp=(7, 0))
    stream.wait()
    q = stream.quality[-1]
    assert (q.hand, q.object, q.status, q.header.frame_id) == ("barrett", "phone", "ok", "object")
    assert (q.header.stamp.sec, q.header.stamp.nanosec) == (7, 0)  # the input's time
    assert q.force_closure and q.epsilon > 0 and q.volume > 0 and q.contacts

    closed = stream.closed[-1]
    values = dict(zip(closed.name, closed.position))
    for joint in (
        "spread",
        "f2_spread",
        "f1_proximal",
        "f1_distal",
        "f2_proximal",
        "f2_distal",
        "f3_proximal",
        "f3_distal",
    ):  # every movable joint
        assert joint in values and math.isfinite(values[joint])
    assert values["f1_proximal"] > 0.1
    assert list(closed.name) == list(q.joint_state.name)

    array = stream.markers[-1]
    # not the node's first array (the warm-up's came before): no DELETEALL, stale ones deleted
    assert all(m.action != Marker.DELETEALL for m in array.markers)
    spaces = {m.ns for m in array.markers if m.action == Marker.ADD}
    for ns in (NS_POINTS, NS_PYRAMIDS, NS_WORST_FORCE, *SLICE_NAMESPACES):
        assert ns in spaces, f"{ns} not in {sorted(spaces)}"
    meshes = [
        m for m in array.markers if m.ns in SLICE_NAMESPACES and m.type == Marker.TRIANGLE_LIST
    ]
    assert len(meshes) >= 2 and all(len(m.points) % 3 == 0 and m.points for m in meshes)
    assert all(m.header.frame_id == "object" for m in array.markers)


def test_unchanged_input_is_not_evaluated_again(stream, barrett_grasp):
    stream.send(barrett_grasp, stamp=(1000, 0))
    stream.wait(len(stream.quality) + 1)
    before = stream.settle()[0]
    stream.send(barrett_grasp, stamp=(1000, 0))  # the same pair again
    stream.ros.spin_for(0.3)
    assert len(stream.quality) == before
    stream.send(barrett_grasp, stamp=(1001, 0))  # a new measurement of the same pose
    stream.wait(before + 1)


def test_stream_faster_than_max_rate_is_evaluated_at_most_max_rate(stream, barrett_grasp):
    before = len(stream.quality)
    start = time.monotonic()
    while time.monotonic() - start < 1.0:  # 50 Hz for one second
        stream.send(barrett_grasp)
        stream.ros.spin_for(0.02)
    stream.ros.spin_for(0.2)
    evaluated = len(stream.quality) - before
    # max_rate 10 Hz (timer jitter allowed): at most that; a loaded machine may evaluate
    # fewer (each evaluation takes longer than the period), but some are evaluated
    assert 1 <= evaluated <= 13, evaluated


BAD_TOPIC_INPUT = {
    "NaN in the pose": (dict(position=(0.0, float("nan"), 0.0344)), "NaN"),
    "zero quaternion": (dict(quaternion=(0.0, 0.0, 0.0, 0.0)), "quaternion"),
    "unknown joint": (dict(joints={"thumb_roll": 0.2}), "thumb_roll"),
    "joint value out of limits": (dict(joints={"spread": 7.0}), "limits"),
    "pose in collision": (dict(position=(0.0, 0.0, 0.0)), "collision"),
    "pose in another frame": (dict(frame="world"), "world"),
}


def _deletes_only(array):
    return bool(array.markers) and all(m.action == Marker.DELETE for m in array.markers)


@pytest.mark.parametrize("case", list(BAD_TOPIC_INPUT))
def test_bad_topic_input_warns_once_publishes_nothing_and_the_next_is_evaluated(
    stream, analyzer, barrett_grasp, case
):
    fields, word = BAD_TOPIC_INPUT[case]
    before = stream.send_good(barrett_grasp)  # a good pair first: the latest state is good
    live = {(m.ns, m.id) for m in stream.markers[-1].markers if m.action == Marker.ADD}
    log_before = analyzer.output().count("\n")
    for _ in range(3):  # the same bad input, three times
        stream.send(barrett_grasp, stamp=(500, 0), **fields)
        stream.ros.spin_for(0.12)
    # the warning (and the deletion) come whenever the analyzer gets to them; then quiet
    assert stream.ros.spin_until(
        lambda: (
            word in "".join(analyzer.output().splitlines(keepends=True)[log_before:])
            and (case == "pose in another frame" or len(stream.markers) > before[2])
        ),
        20,
    ), analyzer.output()
    stream.settle()
    assert (len(stream.quality), len(stream.closed)) == before[:2], case
    cleared = stream.markers[before[2] :]
    # its markers no longer apply: deleted, once (a pose in another frame too: it is refused
    # and the last pose dropped, so the next joint state does not re-evaluate a stale pose)
    assert len(cleared) == 1 and _deletes_only(cleared[0]), case
    assert {(m.ns, m.id) for m in cleared[0].markers} == live
    new_lines = analyzer.output().splitlines()[log_before:]
    warnings = [line for line in new_lines if "WARN" in line]
    assert len(warnings) == 1 and word in warnings[0], "\n".join(new_lines)
    assert analyzer.alive
    stream.send_good(barrett_grasp)
    assert stream.quality[-1].force_closure


def test_markers_are_deleted_once_while_the_stream_stays_in_collision(
    stream, analyzer, barrett_grasp
):
    before = stream.send_good(barrett_grasp)
    log_before = analyzer.output().count("\n")
    for k in range(4):  # new stamps: each pair is evaluated
        stream.send(barrett_grasp, position=(0.0, 0.0, 0.0), stamp=(600 + k, 0))
        stream.ros.spin_for(0.15)
    assert stream.ros.spin_until(lambda: len(stream.markers) > before[2], 20)  # the deletion
    stream.settle()
    assert (len(stream.quality), len(stream.closed)) == before[:2]
    cleared = stream.markers[before[2] :]
    assert len(cleared) == 1 and _deletes_only(cleared[0])
    warnings = [line for line in analyzer.output().splitlines()[log_before:] if "WARN" in line]
    assert len(warnings) == 1 and "collision" in warnings[0], warnings
    stream.send(barrett_grasp)  # good again: markers again, added
    stream.wait(before[0] + 1)
    assert stream.ros.spin_until(lambda: len(stream.markers) >= before[2] + 2, 10)
    added = [m for m in stream.markers[-1].markers if m.action == Marker.ADD]
    assert added and all(m.action != Marker.DELETEALL for m in stream.markers[-1].markers)


def _set(ros, proc, **values):
    """SetParameters on the analyzer `proc` (string or bool values); returns the results."""
    client = ros.wait_for_service(
        SetParameters, proc.name_of("grasp_analyzer/set_parameters"), proc=proc
    )
    request = SetParameters.Request()
    for name, value in values.items():
        if isinstance(value, bool):
            v = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
        else:
            v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        request.parameters.append(Parameter(name=name, value=v))
    return ros.call(client, request).results


def _get(ros, proc, *names):
    client = ros.wait_for_service(
        GetParameters, proc.name_of("grasp_analyzer/get_parameters"), proc=proc
    )
    return ros.call(client, GetParameters.Request(names=list(names))).values


def test_runtime_hand_and_object_changes_are_checked_by_loading_them(
    ros, launch_node, barrett_grasp
):
    proc = launch_node("grasp_analyzer", namespace="/runtime", params_file="config/analyzer.yaml")
    ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    (bad_hand,) = _set(ros, proc, hand="no_such_hand")
    assert not bad_hand.successful and "no_such_hand" in bad_hand.reason, bad_hand.reason
    (bad_object,) = _set(ros, proc, object="teapot")
    assert not bad_object.successful and "teapot" in bad_object.reason, bad_object.reason
    (path,) = _set(ros, proc, hand="../barrett")
    assert not path.successful and "../barrett" in path.reason
    hand, obj = _get(ros, proc, "hand", "object")
    assert (hand.string_value, obj.string_value) == ("barrett", "phone")  # kept
    stream = Stream(ros, proc, barrett_grasp)  # ... and the topic path still works
    stream.send(barrett_grasp)
    stream.wait()
    assert stream.quality[-1].hand == "barrett" and stream.quality[-1].force_closure
    (ok,) = _set(ros, proc, hand="dlr")  # an installed hand is accepted
    assert ok.successful, ok.reason
    assert _get(ros, proc, "hand")[0].string_value == "dlr"
    assert proc.alive and "Traceback" not in proc.output()


def test_ignore_unknown_joints_leaves_out_the_arm_joints_with_one_warning(
    ros, launch_node, barrett_grasp
):
    proc = launch_node(
        "grasp_analyzer",
        namespace="/robot",
        params_file="config/analyzer.yaml",
        params={"ignore_unknown_joints": True},
    )
    ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    stream = Stream(ros, proc, barrett_grasp)
    robot = {"shoulder_pan_joint": 0.3, **barrett_grasp["joints"], "elbow_joint": -1.2}
    for k in range(3):
        stream.send(barrett_grasp, joints=robot, stamp=(100 + k, 0))
        stream.wait(k + 1)
    assert all(q.force_closure for q in stream.quality)
    assert not {"shoulder_pan_joint", "elbow_joint"} & set(stream.closed[-1].name)
    warnings = [line for line in proc.output().splitlines() if "WARN" in line]
    assert len(warnings) == 1, warnings
    assert "shoulder_pan_joint" in warnings[0] and "elbow_joint" in warnings[0]
    # switched off at runtime: a joint the hand lacks is an error again
    (ok,) = _set(ros, proc, ignore_unknown_joints=False)
    assert ok.successful, ok.reason
    before = stream.settle()
    stream.send(barrett_grasp, joints=robot, stamp=(200, 0))
    stream.ros.spin_for(0.4)
    assert len(stream.quality) == before[0]
    assert "no joint 'shoulder_pan_joint'" in proc.output(), proc.output()


def test_materials_file_is_the_friction_table_of_the_engine(
    ros, launch_node, make_request, tmp_path
):
    table = yaml.safe_load(CONFIG_MATERIALS.read_text())
    table["static_friction"]["plastic"]["rubber"] = 0.7  # the shipped table says 1.0
    mine = tmp_path / "materials.yaml"
    mine.write_text(yaml.safe_dump(table))
    proc = launch_node(
        "grasp_analyzer",
        namespace="/friction",
        params_file="config/analyzer.yaml",
        params={"materials_file": str(mine)},
    )
    client = ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    response = ros.call(client, make_request())
    assert response.success, response.message
    assert response.quality.contacts  # rubber links on plastic
    assert all(c.friction == pytest.approx(0.7) for c in response.quality.contacts)


def test_parameters_are_declared_and_loaded_from_the_config(ros, analyzer):
    names = ros.wait_for_service(ListParameters, analyzer.name_of("grasp_analyzer/list_parameters"))
    listed = set(ros.call(names, ListParameters.Request()).result.names)
    assert set(PARAMETERS) <= listed
    get = ros.wait_for_service(GetParameters, analyzer.name_of("grasp_analyzer/get_parameters"))
    values = ros.call(
        get,
        GetParameters.Request(names=["hand", "object", "max_rate", "cone_edges", "close_fingers"]),
    ).values
    assert [values[0].string_value, values[1].string_value] == ["barrett", "phone"]
    assert values[2].double_value == 10.0 and values[3].integer_value == 8
    assert values[4].bool_value is True


def test_name_namespace_parameters_from_the_command_line_and_clean_shutdown(
    ros, launch_node, barrett_grasp
):
    proc = launch_node(
        "grasp_analyzer",
        name="analyzer_b",
        namespace="/second",
        params_file="config/analyzer.yaml",
        params={"object_frame": "phone", "max_rate": 50, "cone_edges": 6, "close_fingers": False},
    )
    client = ros.wait_for_service(EvaluateGrasp, "/second/evaluate_grasp", proc=proc)
    request = EvaluateGrasp.Request()
    request.hand_pose.position.z = barrett_grasp["position"][2]
    (
        request.hand_pose.orientation.x,
        request.hand_pose.orientation.y,
        request.hand_pose.orientation.z,
        request.hand_pose.orientation.w,
    ) = barrett_grasp["quaternion"]
    response = ros.call(client, request)
    assert response.success, response.message
    assert response.quality.header.frame_id == "phone" and response.quality.cone_edges == 6
    closed = dict(zip(response.quality.joint_state.name, response.quality.joint_state.position))

    # close_fingers false: the measured joints are evaluated as given, the coupled (distal)
    # joints included: a distal joint that broke away keeps its measured value.
    stream = Stream(ros, proc, dict(barrett_grasp, joints=closed), frame="phone")
    stream.send(barrett_grasp, joints=closed)
    stream.wait()
    q = stream.quality[-1]
    assert q.header.frame_id == "phone" and q.status == "ok" and q.contacts
    given = dict(zip(stream.closed[-1].name, stream.closed[-1].position))
    for joint in (
        "spread",
        "f1_proximal",
        "f2_proximal",
        "f3_proximal",
        "f1_distal",
        "f2_distal",
        "f3_distal",
    ):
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
