"""evaluate_grasp across processes: the installed grasp_analyzer in its own process, a client
here. A Barrett grasp of the handset gets epsilon and volume; every bad request gets success false
with a message naming the problem, and the next good request is answered."""

import math

import pytest

from grasp_quality_msgs.msg import Contact
from grasp_quality_msgs.srv import EvaluateGrasp

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def client(ros, analyzer):
    return ros.wait_for_service(EvaluateGrasp, analyzer.name_of("evaluate_grasp"), proc=analyzer)


def _assert_good(response):
    assert response.success, response.message
    assert response.force_closure and response.epsilon > 0.0 and response.volume > 0.0
    q = response.quality
    assert (q.epsilon, q.volume, q.force_closure) == (
        response.epsilon,
        response.volume,
        response.force_closure,
    )


def test_barrett_grasp_of_the_phone_gets_epsilon_and_volume(ros, client, make_request):
    response = ros.call(client, make_request())
    _assert_good(response)
    assert "force closure" in response.message
    q = response.quality
    assert (q.hand, q.object, q.status, q.header.frame_id) == ("barrett", "phone", "ok", "object")
    assert q.contacts and all(
        c.type in (Contact.POINT, Contact.LINE, Contact.PLANE) for c in q.contacts
    )
    assert all(len(c.cone_edges) == c.edges_per_vertex * len(c.vertices) for c in q.contacts)
    assert q.cone_edges == 8 and q.max_radius > 0.09 and q.compute_time > 0
    names = list(q.joint_state.name)
    for joint in ("spread", "f1_proximal", "f2_proximal", "f3_proximal", "f1_distal"):
        assert joint in names
    closed = dict(zip(names, q.joint_state.position))
    assert closed["f1_proximal"] > 0.1 and closed["f3_proximal"] > 0.1  # the fingers closed
    assert q.hand_pose.position.z == pytest.approx(make_request().hand_pose.position.z)


def test_empty_hand_and_object_mean_barrett_and_phone(ros, client, make_request):
    response = ros.call(client, make_request(hand="", object=""))
    _assert_good(response)
    assert (response.quality.hand, response.quality.object) == ("barrett", "phone")


def test_cone_edges_zero_is_the_default_and_a_request_may_ask_for_more(ros, client, make_request):
    default = ros.call(client, make_request(cone_edges=0))
    more = ros.call(client, make_request(cone_edges=16))
    assert default.quality.cone_edges == 8 and more.quality.cone_edges == 16
    _assert_good(more)
    # a finer pyramid approximates the cone better: the quality can only grow (slightly)
    assert more.epsilon >= default.epsilon * (1 - 1e-9)


def test_as_given_evaluates_the_joints_without_closing(ros, client, make_request):
    closed = ros.call(client, make_request())
    joints = dict(zip(closed.quality.joint_state.name, closed.quality.joint_state.position))
    given = {n: joints[n] for n in ("spread", "f1_proximal", "f2_proximal", "f3_proximal")}
    response = ros.call(client, make_request(joints=given, as_given=True))
    assert response.success, response.message
    again = dict(zip(response.quality.joint_state.name, response.quality.joint_state.position))
    for name, value in given.items():
        assert again[name] == pytest.approx(value)


NAN = float("nan")
BAD_REQUESTS = {
    "unknown hand": (dict(hand="shadow_hand"), ["shadow_hand", "hand"]),
    "unknown object": (dict(object="teapot"), ["teapot", "object"]),
    "a path as the hand": (dict(hand="../../etc/passwd"), ["../../etc/passwd", "hand id"]),
    "a path as the object": (dict(object="/etc/hosts"), ["/etc/hosts", "object id"]),
    "NaN in the position": (dict(position=(0.0, NAN, 0.0344)), ["position", "NaN"]),
    "NaN in the orientation": (dict(quaternion=(NAN, 0.7, 0.0, 0.0)), ["quaternion", "NaN"]),
    "zero quaternion": (dict(quaternion=(0.0, 0.0, 0.0, 0.0)), ["quaternion", "norm"]),
    "non-unit quaternion": (dict(quaternion=(0.0, 0.0, 0.0, 2.0)), ["quaternion", "unit"]),
    "unknown joint": (dict(joints={"thumb_roll": 0.1}), ["thumb_roll"]),
    "mimic joint": (dict(joints={"f2_spread": 0.1}), ["f2_spread", "mimic"]),
    "closing joint when closing": (dict(joints={"f1_proximal": 0.5}), ["f1_proximal", "closing"]),
    "value out of limits": (dict(joints={"spread": 4.0}), ["spread", "limits"]),
    "negative value out of limits": (dict(joints={"spread": -0.5}), ["spread", "limits"]),
    "NaN joint value": (dict(joints={"spread": NAN}), ["spread", "not finite"]),
    "names and positions differ in length": (
        dict(joints=(["spread"], [])),
        ["joints", "same length"],
    ),
    "more positions than names": (dict(joints=([], [0.1, 0.2])), ["joints", "same length"]),
    "repeated joint": (dict(joints=(["spread", "spread"], [0.1, 0.1])), ["spread", "twice"]),
    "hand pose in collision": (dict(position=(0.0, 0.0, 0.0)), ["collision"]),
    "too few cone edges": (dict(cone_edges=2), ["cone_edges"]),
    "too many cone edges": (dict(cone_edges=100000), ["cone_edges"]),
}


@pytest.mark.parametrize("case", list(BAD_REQUESTS))
def test_bad_request_fails_naming_the_problem_and_the_next_is_answered(
    ros, client, analyzer, make_request, case
):
    fields, words = BAD_REQUESTS[case]
    response = ros.call(client, make_request(**fields))
    assert not response.success, f"{case}: {response.message}"
    for word in words:
        assert word in response.message, f"{case}: {word!r} not in {response.message!r}"
    assert not response.force_closure and response.epsilon == 0.0 and response.volume == 0.0
    if case == "hand pose in collision":
        assert response.quality.status == "collision"
    assert analyzer.alive
    _assert_good(ros.call(client, make_request()))


def test_the_server_survives_a_burst_of_bad_requests(ros, client, analyzer, make_request):
    futures = [client.call_async(make_request(**fields)) for fields, _ in BAD_REQUESTS.values()]
    futures.append(client.call_async(make_request()))
    assert ros.spin_until(lambda: all(f.done() for f in futures), timeout=30)
    answers = [f.result() for f in futures]
    assert not any(a.success for a in answers[:-1])
    _assert_good(answers[-1])
    assert analyzer.alive and "Traceback" not in analyzer.output()


def test_nan_never_reaches_the_answer(ros, client, make_request):
    response = ros.call(client, make_request(position=(NAN, NAN, NAN)))
    assert not response.success
    assert not any(math.isnan(v) for v in (response.epsilon, response.volume))
