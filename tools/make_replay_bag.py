#!/usr/bin/env python3
"""Make the replay bag: a Barrett hand approaching the handset and closing on it, recorded as
the grasp_analyzer's inputs, with the GraspQuality messages the analyzer must answer them with.

    bash tools/in_env.sh python tools/make_replay_bag.py            # rewrite bags/replay/
    bash tools/in_env.sh python tools/make_replay_bag.py --check    # exit 1 if it is stale

Written to bags/replay/:
  barrett_phone_approach/       the bag (MCAP + metadata.yaml), in log-time order:
      /joint_states   sensor_msgs/JointState       the open hand, then the fingers closing
      /hand_pose      geometry_msgs/PoseStamped    the palm approaching the +x side face
      /grasp_quality  grasp_quality_msgs/GraspQuality  the expected answer, logged 1 us after
                      the input that causes it (every input except the very first, which the
                      analyzer cannot evaluate alone: it needs a pose and a joint state)
  analyzer.yaml                 the grasp_analyzer parameters the answers were computed with
                                (the replay test starts the analyzer with this file)

The stream (all stamps synthetic, 0.2 s apart, from t = 1000 s): the open hand (spread 0) with
its palm 40 mm off the handset's +x side face, moving in 8 steps of 5 mm until the palm face lies
flat on it (the pose of the best grasp of config/search.yaml's grid row z = 0, y = +30 mm); then
the three fingers closing at one speed, each stopping where its proximal link touches (the values
Engine.evaluate finds closing from open at that pose): 5 steps before the first touch, then one
step per finger as they touch one after another. The analyzer
runs with close_fingers false: each message is evaluated as given, so the answers go from no
contacts, through the palm alone, to the closed grasp. Distal joints follow their proximal ones
(mimic: q/3 + 40 deg); the analyzer's topic path ignores measured mimic joints anyway.

Each expected answer is what the analyzer computes, in-process: convert.topic_inputs of the
latest (pose, joint state) pair -> Engine.evaluate -> convert.quality_msg, stamped with the
latest pose's stamp (the analyzer's rule).

Regenerate after any change to the hand or object models, the friction table, the engine
(closing, contacts, quality) or the message definitions that changes results: the replay test
(test/ros/test_replay.py) then fails and says which message differs; --check says whether the
committed bag is still what the code produces.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import shutil
import sys
import tempfile

import numpy as np
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.append(str(ROOT / "src" / "grasp_quality_node"))  # after install/ (in_env.sh)

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

from grasp_quality.defaults import DEFAULT_CONE_EDGES, DEFAULT_CONTACT_TOLERANCE
from grasp_quality.engine import Engine
from grasp_quality.experiments import paper
from grasp_quality.experiments.grid import grid_from_params
from grasp_quality.model import registry
from grasp_quality.status import Status
from grasp_quality_node import bags, convert, params

OUT = ROOT / "bags" / "replay"
BAG_NAME = "barrett_phone_approach"
PARAMS_NAME = "analyzer.yaml"
HAND, OBJECT, FRAME = "barrett", "phone", "object"
TOPICS = {"pose": "/hand_pose", "joints": "/joint_states", "quality": "/grasp_quality"}

#: grasp_analyzer parameters of the recording (written to bags/replay/analyzer.yaml)
ANALYZER = {
    "hand": HAND,
    "object": OBJECT,
    "object_frame": FRAME,
    "close_fingers": False,
    "max_rate": 10.0,
    "cone_edges": DEFAULT_CONE_EDGES,
    "contact_tolerance": DEFAULT_CONTACT_TOLERANCE,
    "materials_file": "",
}

APPROACH_STEPS = 8  # poses, 5 mm apart, the last one touching
APPROACH_STEP = 0.005  # m along +x (the palm normal points to -x)
#: closing: all proximal joints move at one speed (as the Barrett's motors do) and each stops at
#: its contact value; steps at these fractions of the first finger's contact value, then at each
#: finger's contact value in turn (so the fingers touch one after another)
CLOSING = (0.2, 0.4, 0.6, 0.8, 0.95)
START_NS, PERIOD_NS = 1000 * 10**9, 200 * 10**6
#: the final hand pose: grid point y = +30 mm, z = 0 of config/search.yaml
FINAL_OFFSET = (0.03, 0.0)

#: replay comparison: |got - want| <= ABS_TOL + REL_TOL * |want| for epsilon and volume
ABS_TOL, REL_TOL = 1e-9, 1e-6


def final_pose():
    p = paper.search_params(ROOT / "config" / "search.yaml")
    grid = grid_from_params({**p, "grid.minimum": FINAL_OFFSET, "grid.maximum": FINAL_OFFSET})
    point = grid[0]
    return point.position, point.quaternion, dict(zip(p["joint_names"], p["joint_positions"]))


def stream(engine):
    """[(topic, rclpy message, log time ns)] of the inputs, in order."""
    hand = registry.load_hand_by_id(HAND)
    position, quaternion, settable = final_pose()
    closed = engine.evaluate(HAND, OBJECT, position, quaternion, settable, close=True)
    if closed.status != Status.OK:
        raise SystemExit(f"final pose not evaluable: {closed.message}")
    proximal = {f.closing_joint: closed.joints[f.closing_joint] for f in hand.fingers}

    def joints_msg(angle, stamp):
        values = dict(settable)
        for name, q in proximal.items():
            values[name] = min(max(angle, hand.joints[name].lower), q)
        full = {}
        for name, joint in hand.joints.items():  # every movable joint, as a hand reports
            if not joint.movable:
                continue
            if joint.mimic is not None:
                leader, mult, off = joint.mimic
                full[name] = mult * values.get(leader, 0.0) + off
            else:
                full[name] = values.get(name, 0.0)
        msg = JointState(name=list(full), position=[float(v) for v in full.values()])
        msg.header.stamp = _stamp(stamp)
        return msg

    def pose_msg(x_offset, stamp):
        msg = PoseStamped()
        msg.header.frame_id = FRAME
        msg.header.stamp = _stamp(stamp)
        msg.pose = convert.pose_msg(_matrix(position + [x_offset, 0.0, 0.0], quaternion))
        return msg

    out, t = [], START_NS
    out.append((TOPICS["joints"], joints_msg(-math.inf, t), t))
    for k in range(APPROACH_STEPS):
        t += PERIOD_NS
        out.append((TOPICS["pose"], pose_msg((APPROACH_STEPS - 1 - k) * APPROACH_STEP, t), t))
    first = min(proximal.values())
    for angle in [f * first for f in CLOSING] + sorted(proximal.values()):
        t += PERIOD_NS
        out.append((TOPICS["joints"], joints_msg(angle, t), t))
    return out


def expected_answers(engine, inputs):
    """[(input index, GraspQuality)]: what the analyzer publishes after each input."""
    hand = registry.load_hand_by_id(HAND)
    pose = joints = None
    answers = []
    for i, (topic, msg, _t) in enumerate(inputs):
        if topic == TOPICS["pose"]:
            pose = msg
        else:
            joints = msg
        if pose is None or joints is None:
            continue
        inputs_ = convert.topic_inputs(
            pose.pose, joints, HAND, OBJECT, close=ANALYZER["close_fingers"], hand_model=hand
        )
        evaluation = inputs_.call(engine)
        if evaluation.status != Status.OK:
            raise SystemExit(
                f"input {i} ({topic}) is not evaluable ({evaluation.message}): the "
                f"analyzer would publish nothing; change the stream"
            )
        stamp = pose.header.stamp  # the analyzer's rule: the pose's stamp when set
        answers.append((i, convert.quality_msg(evaluation, FRAME, stamp)))
    return answers


def write(out_dir):
    engine = Engine(
        ANALYZER["materials_file"] or None,
        cone_edges=ANALYZER["cone_edges"],
        tolerance=ANALYZER["contact_tolerance"],
    )
    inputs = stream(engine)
    answers = dict(expected_answers(engine, inputs))
    out_dir.mkdir(parents=True, exist_ok=True)
    bag_dir = out_dir / BAG_NAME
    if bag_dir.exists():
        shutil.rmtree(bag_dir)
    # the analyzer's offered QoS: grasp_quality latched, so a replay keeps it latched
    with bags.BagWriter(bag_dir, qos={TOPICS["quality"]: params.LATCHED_QOS}) as bag:
        for i, (topic, msg, t) in enumerate(inputs):
            bag.write(topic, msg, t)
            if i in answers:
                bag.write(TOPICS["quality"], answers[i], t + 1000)
    analyzer_params = {"/**/grasp_analyzer": {"ros__parameters": ANALYZER}}
    (out_dir / PARAMS_NAME).write_text(
        "# grasp_analyzer parameters the replay bag's expected answers were computed with\n"
        "# (written by tools/make_replay_bag.py; test/ros/test_replay.py starts the analyzer\n"
        "# with this file).\n" + yaml.safe_dump(analyzer_params, sort_keys=False)
    )
    return inputs, answers


def read(bag_dir):
    """[(topic, rclpy message, log time)] of a replay bag (rosbags -> CDR -> rclpy)."""
    from rclpy.serialization import deserialize_message
    from rosbags.highlevel import AnyReader

    from grasp_quality_msgs.msg import GraspQuality

    types = {
        TOPICS["pose"]: PoseStamped,
        TOPICS["joints"]: JointState,
        TOPICS["quality"]: GraspQuality,
    }
    store = bags.typestore()
    out = []
    with AnyReader([pathlib.Path(bag_dir)], default_typestore=store) as reader:
        for connection, t, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            cdr = bytes(store.serialize_cdr(msg, connection.msgtype))
            out.append((connection.topic, deserialize_message(cdr, types[connection.topic]), t))
    return out


def differences(got, want, where="grasp_quality"):
    """Why GraspQuality `got` is not the expected `want` ([] when it matches): epsilon and
    volume within ABS_TOL + REL_TOL * |want|, everything discrete exactly."""
    out = []

    def close(a, b):
        return abs(a - b) <= ABS_TOL + REL_TOL * abs(b)

    for name in ("epsilon", "volume"):
        a, b = getattr(got, name), getattr(want, name)
        if not close(a, b):
            out.append(f"{where}.{name}: {a!r} != {b!r}")
    for name in ("status", "force_closure", "hand", "object", "cone_edges"):
        if getattr(got, name) != getattr(want, name):
            out.append(f"{where}.{name}: {getattr(got, name)!r} != {getattr(want, name)!r}")
    if (got.header.stamp.sec, got.header.stamp.nanosec, got.header.frame_id) != (
        want.header.stamp.sec,
        want.header.stamp.nanosec,
        want.header.frame_id,
    ):
        out.append(f"{where}.header: {got.header} != {want.header}")
    kinds = lambda m: [(c.link, c.type, len(c.vertices)) for c in m.contacts]
    if kinds(got) != kinds(want):
        out.append(f"{where}.contacts (link, type, vertices): {kinds(got)} != {kinds(want)}")
    if len(got.dropped) != len(want.dropped):
        out.append(f"{where}.dropped: {list(got.dropped)} != {list(want.dropped)}")
    if list(got.joint_state.name) != list(want.joint_state.name) or not np.allclose(
        got.joint_state.position, want.joint_state.position, rtol=0, atol=1e-12
    ):
        out.append(f"{where}.joint_state differs")
    gp, wp = got.hand_pose, want.hand_pose
    if not np.allclose(
        [gp.position.x, gp.position.y, gp.position.z],
        [wp.position.x, wp.position.y, wp.position.z],
        rtol=0,
        atol=1e-12,
    ):
        out.append(f"{where}.hand_pose differs")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=pathlib.Path, default=OUT, help="output directory")
    ap.add_argument(
        "--check",
        action="store_true",
        help="compare the bag in --out with a fresh one; exit 1 when they differ",
    )
    args = ap.parse_args(argv)
    if args.check:
        with tempfile.TemporaryDirectory() as tmp:
            write(pathlib.Path(tmp))
            fresh = read(pathlib.Path(tmp) / BAG_NAME)
        committed = read(args.out / BAG_NAME)
        problems = []
        if [(t, s) for t, _, s in fresh] != [(t, s) for t, _, s in committed]:
            problems.append("the message sequence differs")
        else:
            for k, ((topic, a, _), (_, b, _)) in enumerate(zip(fresh, committed)):
                if topic == TOPICS["quality"]:
                    problems += differences(b, a, f"message {k} {topic}")
        if problems:
            print(
                "replay bag is stale: regenerate it with tools/make_replay_bag.py\n  "
                + "\n  ".join(problems)
            )
            return 1
        print(f"replay bag {args.out / BAG_NAME} is up to date ({len(fresh)} messages)")
        return 0
    inputs, answers = write(args.out)
    print(f"wrote {args.out / BAG_NAME}: {len(inputs)} inputs, {len(answers)} expected answers")
    for i, (topic, _msg, t) in enumerate(inputs):
        q = answers.get(i)
        what = (
            "(no answer: a pose is needed too)"
            if q is None
            else (
                f"{len(q.contacts)} contacts {sorted(c.link for c in q.contacts)}, force closure "
                f"{q.force_closure}, epsilon {q.epsilon:.4f}, volume {q.volume:.4f}"
            )
        )
        print(f"  {(t - START_NS) / 1e9:4.1f} s {topic:14s} {what}")
    return 0


def _stamp(ns):
    from builtin_interfaces.msg import Time

    return Time(sec=int(ns // 10**9), nanosec=int(ns % 10**9))


def _matrix(position, quaternion):
    from grasp_quality.geometry.transforms import pose_matrix

    return pose_matrix(position, quaternion)


if __name__ == "__main__":
    sys.exit(main())
