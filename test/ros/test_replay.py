"""Bag replay: the recorded inputs of bags/replay/ (a Barrett hand approaching the handset and
closing on it: geometry_msgs/PoseStamped on hand_pose, sensor_msgs/JointState on joint_states)
are published into a grasp_analyzer running in its own process, with the parameters the bag was
made with (bags/replay/analyzer.yaml: close_fingers false, the joints evaluated as given), one
input at a time: each answer is awaited before the next input goes out, and answers are matched
to the bag's expected GraspQuality messages in order.

Tolerance: epsilon and volume within 1e-9 + 1e-6 * |expected| (the same engine on the same
inputs: only floating-point noise of another BLAS or Qhull build may differ); status, force
closure, header (stamp, frame), hand, object, cone edges, the contacts' links, types and vertex
counts and the number of dropped contacts exactly; final joints and pose to 1e-12.

When this fails after a change of the models, the engine or the messages that changes results
on purpose, regenerate the bag: `bash tools/in_env.sh python tools/make_replay_bag.py`.
"""

from __future__ import annotations

import importlib.util
import pathlib

import pytest
import rclpy  # noqa: F401  (the built workspace is required, not optional)
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[2]
TOOL = ROOT / "tools" / "make_replay_bag.py"


def _tool():
    spec = importlib.util.spec_from_file_location("make_replay_bag", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


replay = _tool()
BAG = replay.OUT / replay.BAG_NAME
PARAMS = replay.OUT / replay.PARAMS_NAME


def test_replay_bag_is_small_and_complete():
    messages = replay.read(BAG)
    topics = [t for t, _, _ in messages]
    assert 20 <= len(messages) <= 60
    assert {replay.TOPICS["pose"], replay.TOPICS["joints"]} <= set(topics)
    n_in = sum(t != replay.TOPICS["quality"] for t in topics)
    assert topics.count(replay.TOPICS["quality"]) == n_in - 1  # all but the very first input
    answers = [m for t, m, _ in messages if t == replay.TOPICS["quality"]]
    counts = [len(q.contacts) for q in answers]
    assert counts[0] == 0 and counts == sorted(counts) and counts[-1] >= 4  # approach, close
    assert answers[-1].force_closure and not answers[0].force_closure
    assert (BAG / "metadata.yaml").is_file()
    assert sum(p.stat().st_size for p in BAG.glob("*.mcap")) < 200_000


def test_replay_into_a_running_analyzer_gives_the_recorded_answers(launch_node, ros):
    messages = replay.read(BAG)
    proc = launch_node("grasp_analyzer", namespace="/replay", params_file=PARAMS)
    ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    publishers = {
        replay.TOPICS["pose"]: ros.publisher(PoseStamped, proc.name_of("hand_pose")),
        replay.TOPICS["joints"]: ros.publisher(JointState, proc.name_of("joint_states")),
    }
    got = []
    # transient local, as the analyzer offers grasp_quality (depth 1): the analyzer's writer may
    # match this reader only after its first answer (each side discovers the other on its
    # own); that answer is then delivered at the match. One answer at most is outstanding (the
    # next input waits for it), so none is lost, and the fresh analyzer has no older one.
    from rclpy.qos import DurabilityPolicy, QoSProfile

    qos = QoSProfile(depth=50, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    sub = ros.node.create_subscription(GraspQuality, proc.name_of("grasp_quality"), got.append, qos)
    for pub in publishers.values():
        ros.wait_for_subscribers(pub)  # our writers matched the analyzer's readers (reliable)
    assert ros.spin_until(lambda: sub.get_publisher_count() >= 1, timeout=10)

    compared = 0
    problems = []
    for k, (topic, msg, _t) in enumerate(messages):
        if topic != replay.TOPICS["quality"]:
            publishers[topic].publish(msg)
            continue
        want = compared + 1
        assert ros.spin_until(lambda want=want: len(got) >= want, timeout=15), (
            f"no answer to bag message {k - 1} ({messages[k - 1][0]}) within 15 s:\n"
            + proc.output()
        )
        problems += replay.differences(got[compared], msg, f"answer {compared} (bag message {k})")
        compared += 1
    ros.spin_for(0.5)  # and nothing more than the answers
    assert len(got) == compared, f"{len(got) - compared} extra grasp_quality messages"
    assert not problems, (
        "the analyzer's answers differ from the bag (regenerate it with "
        "tools/make_replay_bag.py if the change is meant):\n  " + "\n  ".join(problems)
    )
    ros.node.destroy_subscription(sub)


def test_replay_bag_is_what_the_engine_computes_now(capsys):
    """The in-process check (no ROS transport): tells a stale bag from a broken node."""
    assert replay.main(["--check"]) == 0, capsys.readouterr().out
