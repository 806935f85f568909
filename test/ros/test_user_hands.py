"""A user's own hand through the nodes, as data and nothing else: the vendor gripper kept as its
vendor would ship it in xacro (test/data/models/hands/vendor_gripper_xacro), found through the
analyzer's model_paths parameter, closing on an object registered at runtime; and its
written-out twin (hands/vendor_gripper) giving the same answer."""

from __future__ import annotations

import pathlib

import pytest
import trimesh

from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp, RegisterObject

from .test_register_object import request

pytestmark = pytest.mark.ros

MODELS = pathlib.Path(__file__).resolve().parents[1] / "data" / "models"


@pytest.fixture(scope="module")
def user(module_launcher, ros):
    proc = module_launcher(
        "grasp_analyzer", namespace="/user_hands", params={"model_paths": [str(MODELS)]}
    )
    register = ros.wait_for_service(RegisterObject, proc.name_of("register_object"), proc=proc)
    evaluate = ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    return proc, register, evaluate


def test_a_xacro_hand_closes_on_a_registered_object(ros, user, make_request):
    proc, register, evaluate = user
    block = trimesh.creation.box(extents=(0.03, 0.03, 0.03))
    assert ros.call(register, request("block30", block, material="wood")).success
    answers = {}
    for hand in ("vendor_gripper_xacro", "vendor_gripper"):
        r = ros.call(
            evaluate,
            make_request(
                hand=hand,
                object="block30",
                position=(0.0, 0.0, -0.02),
                quaternion=(0, 0, 0, 1),
                joints={},
            ),
        )
        assert r.success, r.message
        assert r.quality.status_code == GraspQuality.OK and r.quality.contacts
        answers[hand] = r
    x, plain = answers["vendor_gripper_xacro"], answers["vendor_gripper"]
    xj, pj = x.quality.joint_state, plain.quality.joint_state
    assert list(xj.name) == list(pj.name) and list(xj.position) == pytest.approx(list(pj.position))
    assert x.volume == pytest.approx(plain.volume, rel=1e-12) and x.volume > 0
    assert proc.alive and "Traceback" not in proc.output()


def test_a_xacro_hand_s_error_is_an_answer(ros, user, make_request):
    """An unknown hand id names the hands there are, the xacro hand among them; the node keeps
    serving."""
    _, _, evaluate = user
    r = ros.call(evaluate, make_request(hand="vendor_gripper_xacr"))
    assert not r.success and "vendor_gripper_xacro" in r.message, r.message
