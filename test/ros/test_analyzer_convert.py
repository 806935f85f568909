"""The ROS layer's conversions and markers, in process, on a synthetic evaluation (a cube held by
six contacts: one plane patch, one line patch, four point contacts) with a real QualityResult."""

from types import SimpleNamespace

import numpy as np
import pytest
from geometry_msgs.msg import Pose
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker

from grasp_quality.contact.patches import ContactPatch
from grasp_quality.defaults import MAX_CONE_EDGES
from grasp_quality.errors import GraspInputError
from grasp_quality.status import PatchType
from grasp_quality.wrench_space.quality import evaluate_contacts
from grasp_quality_msgs.msg import Contact, GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp
from grasp_quality_node import convert, markers

pytestmark = pytest.mark.ros

H = 0.02  # half size of the cube, m
R = 0.05  # its "max radius" (torque scale)


def _patch(link, kind, vertices, normal, mu):
    v = np.asarray(vertices, dtype=float)
    return ContactPatch(
        link=link,
        type=PatchType(kind),
        vertices=v,
        position=v.mean(axis=0),
        normal=np.asarray(normal, dtype=float),
        mu=mu,
    )


def _evaluation(mu=0.5, frictionless_link=None):
    patches = [
        _patch(
            "palm",
            "plane",
            [[-0.01, -0.01, H], [0.01, -0.01, H], [0.01, 0.01, H], [-0.01, 0.01, H]],
            [0, 0, -1],
            mu,
        ),
        _patch("f3_distal", "line", [[-0.01, 0, -H], [0.01, 0, -H]], [0, 0, 1], mu),
        _patch("f1_distal", "point", [[H, 0.005, 0]], [-1, 0, 0], mu),
        _patch("f2_distal", "point", [[-H, -0.005, 0]], [1, 0, 0], mu),
        _patch("f1_proximal", "point", [[0.004, H, 0]], [0, -1, 0], mu),
        _patch("f2_proximal", "point", [[-0.004, -H, 0]], [0, 1, 0], mu),
    ]
    if frictionless_link:
        patches = [
            _patch(p.link, p.type, p.vertices, p.normal, 0.0) if p.link == frictionless_link else p
            for p in patches
        ]
    points = np.concatenate([p.vertices for p in patches])
    normals = np.concatenate([np.repeat(p.normal[None], len(p.vertices), 0) for p in patches])
    mus = np.concatenate([np.full(len(p.vertices), p.mu) for p in patches])
    quality = evaluate_contacts(points, normals, mus, max_radius=R, cone_edges=8)
    pose = np.eye(4)
    pose[:3, 3] = [0.0, 0.0, 0.05]
    return SimpleNamespace(
        hand="barrett",
        object="cube",
        status="ok",
        message="force closure: ...",
        pose=pose,
        joints={"spread": 0.0, "f1_proximal": 1.0, "f1_distal": 1.0333},
        patches=tuple(patches),
        dropped=(
            SimpleNamespace(
                link="f3_proximal", position=np.zeros(3), reason="vertex on an object edge"
            ),
        ),
        quality=quality,
        torque_origin=np.zeros(3),
        max_radius=R,
        cone_edges=8,
        timings={"closing": 0.004, "quality": 0.002},
    )


def test_quality_message_carries_contacts_cones_and_measures():
    ev = _evaluation()
    assert ev.quality.force_closure
    msg = convert.quality_msg(ev, "object", stamp=None)
    assert msg.header.frame_id == "object"
    assert (msg.hand, msg.object, msg.status) == ("barrett", "cube", "ok")
    assert [c.type for c in msg.contacts] == [Contact.PLANE, Contact.LINE] + [Contact.POINT] * 4
    assert [len(c.vertices) for c in msg.contacts] == [4, 2, 1, 1, 1, 1]
    for c, p in zip(msg.contacts, ev.patches):
        assert c.link == p.link and c.friction == pytest.approx(p.mu)
        assert c.edges_per_vertex == 8
        assert len(c.cone_edges) == 8 * len(c.vertices)
        n = np.array([c.normal.x, c.normal.y, c.normal.z])
        edges = np.array([[e.x, e.y, e.z] for e in c.cone_edges])
        np.testing.assert_allclose(edges @ n, 1.0)  # unit normal component
        tangential = np.linalg.norm(edges - np.outer(edges @ n, n), axis=1)
        np.testing.assert_allclose(tangential, p.mu)  # on the cone of half angle atan(mu)
        np.testing.assert_allclose([c.position.x, c.position.y, c.position.z], p.vertices.mean(0))
    assert msg.force_closure and msg.epsilon == pytest.approx(ev.quality.epsilon)
    assert msg.epsilon > 0 and msg.volume == pytest.approx(ev.quality.volume) and msg.volume > 0
    scaled = msg.worst_wrench_torque_over_r  # the hull's space: (force, torque / r)
    np.testing.assert_allclose(
        [scaled.force.x, scaled.force.y, scaled.force.z]
        + [scaled.torque.x, scaled.torque.y, scaled.torque.z],
        ev.quality.worst_wrench,
    )
    w = msg.worst_wrench  # physical: N and N m (torque / r times r)
    np.testing.assert_allclose([w.force.x, w.force.y, w.force.z], ev.quality.worst_wrench[:3])
    np.testing.assert_allclose(
        [w.torque.x, w.torque.y, w.torque.z], np.asarray(ev.quality.worst_wrench[3:]) * R
    )
    assert msg.status == "ok" and msg.status_code == GraspQuality.OK
    assert msg.reason == ""
    assert msg.dropped == ["f3_proximal: vertex on an object edge"]
    assert list(msg.joint_state.name) == ["spread", "f1_proximal", "f1_distal"]
    assert list(msg.joint_state.position) == pytest.approx([0.0, 1.0, 1.0333])
    assert msg.hand_pose.position.z == pytest.approx(0.05) and msg.hand_pose.orientation.w == 1.0
    assert msg.max_radius == R and msg.cone_edges == 8
    assert msg.compute_time == pytest.approx(0.006)


def test_frictionless_contact_has_one_edge_per_vertex_its_normal():
    msg = convert.quality_msg(_evaluation(frictionless_link="palm"), "object")
    palm = msg.contacts[0]
    assert palm.friction == 0.0 and palm.edges_per_vertex == 1 and len(palm.cone_edges) == 4
    assert all((e.x, e.y, e.z) == (0.0, 0.0, -1.0) for e in palm.cone_edges)


def test_collision_evaluation_is_a_failed_response_with_the_reason():
    ev = _evaluation()
    ev.status, ev.quality, ev.patches, ev.dropped = "collision", None, (), ()
    ev.message = "hand pose in collision: palm penetrate(s) the object"
    response = convert.fill_response(EvaluateGrasp.Response(), ev, "object")
    assert not response.success and "collision" in response.message
    q = response.quality
    assert q.status == "collision" and q.reason == ev.message and not q.contacts
    assert (q.epsilon, q.volume, q.force_closure) == (0.0, 0.0, False)


def test_ok_evaluation_is_a_successful_response_with_copies_of_the_measures():
    ev = _evaluation()
    response = convert.fill_response(EvaluateGrasp.Response(), ev, "phone")
    assert response.success and response.message == ev.message
    assert response.epsilon == response.quality.epsilon > 0
    assert response.volume == response.quality.volume > 0
    assert response.force_closure and response.quality.header.frame_id == "phone"


def test_request_defaults_and_fields():
    req = EvaluateGrasp.Request()
    inputs = convert.request_inputs(req)
    assert (inputs.hand, inputs.object, inputs.close, inputs.cone_edges) == (
        "barrett",
        "phone",
        True,
        None,
    )
    np.testing.assert_array_equal(inputs.quaternion, [0, 0, 0, 1])  # Pose's default: identity
    req.hand, req.object, req.as_given, req.cone_edges = "dlr", "mug", True, 6
    req.hand_pose.position.x = 0.1
    req.joints.name, req.joints.position = ["spread"], [0.5]
    inputs = convert.request_inputs(req)
    assert (inputs.hand, inputs.object, inputs.close, inputs.cone_edges) == ("dlr", "mug", False, 6)
    assert inputs.joints == {"spread": 0.5} and inputs.position[0] == 0.1


@pytest.mark.parametrize(
    "names, positions, words",
    [
        (["spread"], [], ["joints", "1 names", "0 positions", "same length"]),
        (["spread", "spread"], [0.1, 0.2], ["joints.name", "spread", "twice"]),
        ([""], [0.1], ["joints.name", "empty"]),
    ],
)
def test_bad_joint_lists_name_the_field(names, positions, words):
    req = EvaluateGrasp.Request()
    req.joints.name, req.joints.position = names, positions
    with pytest.raises(GraspInputError) as err:
        convert.request_inputs(req)
    for word in words:
        assert word in str(err.value)


def test_too_many_cone_edges_are_refused():
    with pytest.raises(GraspInputError, match="cone_edges"):
        convert.request_inputs(EvaluateGrasp.Request(cone_edges=MAX_CONE_EDGES + 1))


def test_topic_inputs_keep_settable_and_unknown_joints():
    from grasp_quality.model.registry import load_hand_by_id

    hand = load_hand_by_id("barrett")
    js = JointState(
        name=["spread", "f2_spread", "f1_proximal", "f1_distal", "thumb"],
        position=[0.1, 0.1, 1.0, 1.0, 0.0],
    )
    closing = convert.topic_inputs(Pose(), js, "barrett", "phone", close=True, hand_model=hand)
    assert closing.joints == {"spread": 0.1, "thumb": 0.0}  # the engine refuses "thumb"
    given = convert.topic_inputs(Pose(), js, "barrett", "phone", close=False, hand_model=hand)
    # as given, the coupled joints keep their measured values (a distal joint may break away)
    assert given.joints == {
        "spread": 0.1,
        "f2_spread": 0.1,
        "f1_proximal": 1.0,
        "f1_distal": 1.0,
        "thumb": 0.0,
    }
    assert not given.close


def test_topic_inputs_can_ignore_joints_the_hand_lacks():
    from grasp_quality.model.registry import load_hand_by_id

    hand = load_hand_by_id("barrett")
    js = JointState(
        name=["shoulder_pan", "spread", "f1_proximal", "elbow"], position=[0.3, 0.1, 1.0, -1.2]
    )
    kept = convert.topic_inputs(Pose(), js, "barrett", "phone", close=True, hand_model=hand)
    assert kept.joints == {"shoulder_pan": 0.3, "spread": 0.1, "elbow": -1.2}
    assert kept.ignored == ()
    dropped = convert.topic_inputs(
        Pose(), js, "barrett", "phone", close=True, hand_model=hand, ignore_unknown=True
    )
    assert dropped.joints == {"spread": 0.1} and dropped.ignored == ("shoulder_pan", "elbow")


def test_pose_round_trip():
    from grasp_quality.geometry.transforms import pose_matrix

    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = 0.1, -0.2, 0.3
    q = np.array([0.1, -0.3, 0.5, 0.8])
    q /= np.linalg.norm(q)
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = q
    back = convert.pose_msg(pose_matrix(*convert.pose_arrays(pose)))
    np.testing.assert_allclose(
        [back.orientation.x, back.orientation.y, back.orientation.z, back.orientation.w],
        q,
        atol=1e-12,
    )
    assert (back.position.x, back.position.y, back.position.z) == pytest.approx((0.1, -0.2, 0.3))
    # the same rotation with w < 0 comes back with w >= 0
    flipped = convert.pose_msg(pose_matrix((0.1, -0.2, 0.3), -q))
    assert flipped.orientation.w == pytest.approx(q[3])
    identity = convert.pose_msg(np.eye(4))
    assert [
        identity.orientation.x,
        identity.orientation.y,
        identity.orientation.z,
        identity.orientation.w,
    ] == [0.0, 0.0, 0.0, 1.0]
    assert all(
        np.copysign(1.0, v) > 0
        for v in (identity.orientation.x, identity.orientation.y, identity.orientation.z)
    )  # no -0.0
    # pose_from_arrays is pose_arrays' inverse, floats as given
    assert convert.pose_from_arrays(*convert.pose_arrays(pose)) == pose


def _by_ns(found):
    out = {}
    for m in found:
        out.setdefault(m.ns, []).append(m)
    return out


def test_markers_show_contacts_pyramids_worst_wrench_and_four_slices_beside_the_object():
    ev = _evaluation()
    found = markers.evaluation_markers(ev, "object")
    ns = _by_ns(found)
    for name in (
        markers.NS_POINTS,
        markers.NS_PATCHES,
        markers.NS_PYRAMIDS,
        markers.NS_WORST_FORCE,
        markers.NS_WORST_TORQUE,
        markers.NS_SUMMARY,
        *markers.SLICE_NAMESPACES,
    ):
        assert name in ns, name
    assert len({(m.ns, m.id) for m in found}) == len(found)  # ids unique per namespace
    assert all(m.header.frame_id == "object" and m.action == Marker.ADD for m in found)
    assert len(ns[markers.NS_POINTS][0].points) == 10  # every patch vertex
    pyramids = ns[markers.NS_PYRAMIDS]
    assert len(pyramids) == 6 and all(m.type == Marker.TRIANGLE_LIST for m in pyramids)
    assert len(pyramids[0].points) == 4 * 8 * 3  # 4 vertices x 8 faces
    assert pyramids[0].color == markers.mu_color(0.5)
    for name in markers.SLICE_NAMESPACES:
        mesh = [m for m in ns[name] if m.type == Marker.TRIANGLE_LIST]
        assert len(mesh) == 1 and len(mesh[0].points) % 3 == 0 and mesh[0].points
        xs = [p.x for p in mesh[0].points]
        assert min(xs) > R  # beside the object (+x)
        assert max(abs(p.y) for p in mesh[0].points) <= markers.SLICE_SIZE * R + 1e-9
    force = ns[markers.NS_WORST_FORCE][0]
    tip = np.array([force.points[1].x, force.points[1].y, force.points[1].z])
    wf = ev.quality.worst_force
    np.testing.assert_allclose(tip / np.linalg.norm(tip), wf / np.linalg.norm(wf))


def test_marker_colour_follows_mu():
    low, high = markers.mu_color(0.0), markers.mu_color(markers.MU_COLOR_MAX * 2)
    assert low.b == 1.0 and low.r == 0.0
    assert high.r == 1.0 and high.b == 0.0


def test_tracker_deletes_markers_that_no_longer_apply():
    tracker = markers.MarkerTracker()
    ev = _evaluation()
    first = tracker.update(markers.evaluation_markers(ev, "object"), "object")
    assert first.markers[0].action == Marker.DELETEALL
    assert all(m.action == Marker.ADD for m in first.markers[1:])
    fewer = _evaluation()
    fewer.patches = fewer.patches[:2]
    fewer.quality = SimpleNamespace(
        force_closure=False,
        epsilon=0.0,
        volume=0.0,
        worst_wrench=None,
        equations=None,
        reason="not force closure",
    )
    second = tracker.update(markers.evaluation_markers(fewer, "object"), "object")
    deleted = {(m.ns, m.id) for m in second.markers if m.action == Marker.DELETE}
    added = {(m.ns, m.id) for m in second.markers if m.action == Marker.ADD}
    assert not deleted & added
    assert (markers.NS_PYRAMIDS, 5) in deleted and (markers.NS_WORST_FORCE, 0) in deleted
    assert {(n, 0) for n in markers.SLICE_NAMESPACES} <= deleted
    assert (markers.NS_PYRAMIDS, 0) in added
    assert all(m.action != Marker.DELETEALL for m in second.markers)
    assert tracker.live
    cleared = tracker.clear("object")
    assert {(m.ns, m.id) for m in cleared.markers} == added
    assert all(m.action == Marker.DELETE for m in cleared.markers)
    assert not tracker.live and tracker.clear("object").markers == []
