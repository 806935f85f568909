"""The fuzz corpus of the grasp_analyzer (issue 11): malformed and oversized evaluate_grasp
requests and topic messages, each with the word its refusal must name. Used by
test/ros/test_fuzz.py (every request answered, bounded answers and logs, memory back after the
burst) and bench/bench_fuzz.py (the worst CPU and memory one message costs).

    for case in service_cases(): request = case.make()      # built on demand (some are big)
    for case in topic_cases(): pose, joints = case.make()    # either may be None
    valid_request()                                          # the good Barrett grasp

Plain module (no pytest): the benchmark imports it too.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from grasp_quality.defaults import MAX_ID_LENGTH, MAX_JOINTS, MAX_POSITION

#: A good Barrett grasp of the handset (as test/ros/conftest.py's BARRETT_PHONE_GRASP).
GOOD = {
    "hand": "barrett",
    "object": "phone",
    "position": (0.0, 0.0, 0.0344),
    "quaternion": (0.7071067811865476, 0.7071067811865476, 0.0, 0.0),
    "joints": {"spread": 0.0},
}
MB = 1_000_000
NAN, INF = math.nan, math.inf


@dataclass(frozen=True)
class Case:
    """One corpus entry: `make()` builds the message(s); `word` must be in the refusal."""

    name: str
    make: Callable
    word: str


def request(
    hand=None, object=None, position=None, quaternion=None, names=None, positions=None, edges=0
):
    """An EvaluateGrasp.Request; unset fields from GOOD."""
    from grasp_quality_msgs.srv import EvaluateGrasp

    req = EvaluateGrasp.Request()
    req.hand = GOOD["hand"] if hand is None else hand
    req.object = GOOD["object"] if object is None else object
    p = GOOD["position"] if position is None else position
    q = GOOD["quaternion"] if quaternion is None else quaternion
    pose = req.hand_pose
    pose.position.x, pose.position.y, pose.position.z = map(float, p)
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = map(float, q)
    req.joints.name = list(GOOD["joints"]) if names is None else names
    req.joints.position = (
        [float(v) for v in GOOD["joints"].values()] if positions is None else positions
    )
    req.cone_edges = edges
    return req


def valid_request():
    return request()


def _names(n, prefix="j"):
    return [f"{prefix}{k}" for k in range(n)]


def service_cases() -> list[Case]:
    """Malformed and oversized requests; each must be answered success false naming `word`."""
    c = Case
    return [
        c("hand id of 256 characters", lambda: request(hand="a" * 256), "hand id"),
        c("hand id of 1 MB", lambda: request(hand="a" * MB), "hand id"),
        c("object id of 1 MB", lambda: request(object="o" * MB), "object id"),
        c(
            "object id one over the limit",
            lambda: request(object="o" * (MAX_ID_LENGTH + 1)),
            "object id",
        ),
        c("hand id with a path", lambda: request(hand="../../../etc/passwd"), "hand id"),
        c("hand id with a newline", lambda: request(hand="barrett\n"), "hand id"),
        c("object id not ASCII", lambda: request(object="phöne"), "object id"),
        c("unknown hand id", lambda: request(hand="no_such_hand"), "hand id"),
        c(
            "1M joint names, 0 positions",
            lambda: request(names=_names(MB), positions=[]),
            "joints.name",
        ),
        c(
            "100k joint names and positions",
            lambda: request(names=_names(100_000), positions=[0.0] * 100_000),
            "joints.name",
        ),
        c(
            "1M joint positions, 0 names",
            lambda: request(names=[], positions=[0.0] * MB),
            "joints.position",
        ),
        c("2 names, 1 position", lambda: request(names=["spread", "x"], positions=[0.0]), "joints"),
        c(
            "joint name of 10 MB",
            lambda: request(names=["n" * 10 * MB], positions=[0.0]),
            "joint name",
        ),
        c(
            "joint name given twice",
            lambda: request(names=["spread"] * 2, positions=[0.0] * 2),
            "twice",
        ),
        c("empty joint name", lambda: request(names=[""], positions=[0.0]), "joint name"),
        c("unknown joint", lambda: request(names=["thumb_roll"], positions=[0.0]), "thumb_roll"),
        c("joint value NaN", lambda: request(positions=[NAN]), "spread"),
        c("joint value 1e308", lambda: request(positions=[1e308]), "spread"),
        c("position NaN", lambda: request(position=(NAN, 0.0, 0.0)), "position"),
        c("position infinite", lambda: request(position=(0.0, INF, 0.0)), "position"),
        c("position 1e308", lambda: request(position=(1e308, 0.0, 0.0)), "position"),
        c(
            "position beyond the limit",
            lambda: request(position=(0.0, 0.0, MAX_POSITION * 1.5)),
            "position",
        ),
        c("zero quaternion", lambda: request(quaternion=(0.0, 0.0, 0.0, 0.0)), "quaternion"),
        c("non-unit quaternion", lambda: request(quaternion=(1.0, 1.0, 1.0, 1.0)), "quaternion"),
        c("quaternion NaN", lambda: request(quaternion=(NAN, 0.0, 0.0, 1.0)), "quaternion"),
        c("cone_edges 2", lambda: request(edges=2), "cone_edges"),
        c("cone_edges 17", lambda: request(edges=17), "cone_edges"),
        c("cone_edges 2^32-1", lambda: request(edges=2**32 - 1), "cone_edges"),
        c("cone_edges 2^31-1", lambda: request(edges=2**31 - 1), "cone_edges"),
        c("pose in collision", lambda: request(position=(0.0, 0.0, 0.0)), "collision"),
    ]


def pose_msg(frame="object", position=None, quaternion=None, stamp=(1, 0)):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    p = GOOD["position"] if position is None else position
    q = GOOD["quaternion"] if quaternion is None else quaternion
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = map(float, p)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = map(float, q)
    return msg


def joints_msg(names=None, positions=None, stamp=(1, 0)):
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
    msg.name = list(GOOD["joints"]) if names is None else names
    msg.position = [float(v) for v in GOOD["joints"].values()] if positions is None else positions
    return msg


def topic_cases() -> list[Case]:
    """Malformed and oversized topic messages: make() -> (PoseStamped or None, JointState or
    None). Each must give one warning naming `word`, of bounded length."""
    c = Case
    return [
        c(
            "hand_pose frame_id of 10 MB",
            lambda: (pose_msg(frame="f" * 10 * MB), None),
            "hand_pose",
        ),
        c("hand_pose in another frame", lambda: (pose_msg(frame="world"), None), "world"),
        c("hand_pose NaN", lambda: (pose_msg(position=(NAN, 0.0, 0.0)), joints_msg()), "NaN"),
        c(
            "hand_pose 1e308",
            lambda: (pose_msg(position=(1e308, 0.0, 0.0)), joints_msg()),
            "position",
        ),
        c(
            "joint_states of 1M names",
            lambda: (None, joints_msg(names=_names(MB), positions=[])),
            "joint_states",
        ),
        c(
            "joint_states one over the limit",
            lambda: (
                None,
                joints_msg(names=_names(MAX_JOINTS + 1), positions=[0.0] * (MAX_JOINTS + 1)),
            ),
            "joint_states",
        ),
        c(
            "joint_states names and positions differ",
            lambda: (pose_msg(), joints_msg(names=["spread", "x"], positions=[0.0])),
            "joint_states",
        ),
        c(
            "joint_states name of 10 MB",
            lambda: (pose_msg(), joints_msg(names=["n" * 10 * MB], positions=[0.0])),
            "joint_states",
        ),
    ]
