"""The engine end to end on real models: configuration -> pre-check -> closing -> contacts ->
quality, for the shipped Barrett hand and handset and for a user's own hand and object added as
files only (GRASP_QUALITY_MODEL_PATH), through the same code."""

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_quality import GraspInputError
from grasp_quality.contact.collision import build_scene, link_distance
from grasp_quality.engine import COLLISION, OK, Engine, patch_point_contacts
from grasp_quality.model import registry

TOL = 1e-4
# Barrett palm flat on the phone's +x side face (palm +z -> object -x, palm y along the
# handset's thickness so the face fits between the knuckle housings), fingers wrapping round.
PALM_FLAT_Q = (0.5, -0.5, -0.5, 0.5)  # columns: x -> -y, y -> +z, z -> -x
PALM_FLAT_P = (0.028 + 5e-5, 0.0, 0.007)


@pytest.fixture(scope="module")
def engine():
    return Engine(tolerance=TOL)


def test_palm_flat_quaternion_is_what_the_comment_says():
    from grasp_quality.geometry.transforms import pose_matrix

    R = pose_matrix((0, 0, 0), PALM_FLAT_Q)[:3, :3]
    assert np.allclose(R, np.column_stack([(0, -1, 0), (0, 0, 1), (-1, 0, 0)]))


def test_barrett_wrap_on_the_handset_touches_within_tolerance(engine):
    ev = engine.evaluate("barrett", "phone", PALM_FLAT_P, PALM_FLAT_Q, {"spread": 0.0})
    assert ev.status == OK, ev.message
    hand, obj = engine.load("barrett", "phone")
    scene = build_scene(hand, obj.mesh)
    touching = {p.link for p in ev.patches}
    assert "palm" in touching and len(touching) >= 4
    for link in hand.links:
        d = link_distance(scene, link, ev.link_poses[link])
        assert d > 0.0, f"{link} penetrates the handset"
        if link in touching:
            assert d <= TOL, f"{link} is {d} m from the handset"
    # each finger that touches stopped at contact, not at its joint limit
    for finger in hand.fingers:
        if any(link in touching for link in finger.links):
            assert ev.joints[finger.closing_joint] < hand.joints[finger.closing_joint].upper
    q = ev.quality
    assert q.force_closure and q.epsilon > 0 and q.volume > 0
    assert ev.max_radius == pytest.approx(obj.max_radius)
    # Nguyen: one point contact per patch vertex, m wrenches each
    points, normals, mu = patch_point_contacts(ev.patches)
    assert len(q.wrenches) == len(points) * ev.cone_edges
    assert np.all(mu == pytest.approx(1.0))  # rubber on plastic
    assert set(ev.timings) == {"configuration", "precheck", "closing", "contacts", "quality"}


def test_as_given_reproduces_the_closed_grasp(engine):
    closed = engine.evaluate("barrett", "phone", PALM_FLAT_P, PALM_FLAT_Q, {"spread": 0.0})
    again = engine.evaluate(
        "barrett", "phone", PALM_FLAT_P, PALM_FLAT_Q, closed.joints, close=False
    )
    assert again.status == OK
    assert again.quality.epsilon == pytest.approx(closed.quality.epsilon, rel=1e-9)
    assert again.quality.volume == pytest.approx(closed.quality.volume, rel=1e-9)
    assert [p.type for p in again.patches] == [p.type for p in closed.patches]


def test_open_hand_inside_the_handset_is_a_collision_not_a_score(engine):
    ev = engine.evaluate("barrett", "phone", (0.0, 0.0, 0.0), PALM_FLAT_Q)
    assert ev.status == COLLISION and ev.quality is None
    assert "palm" in ev.colliding_links and "collision" in ev.message
    assert engine.precheck("barrett", "phone", (0.0, 0.0, 0.0), PALM_FLAT_Q)


def test_bad_inputs_name_the_problem(engine):
    with pytest.raises(GraspInputError, match="teapot"):
        engine.evaluate("barrett", "teapot", PALM_FLAT_P, PALM_FLAT_Q)
    with pytest.raises(GraspInputError, match="quaternion"):
        engine.evaluate("barrett", "phone", PALM_FLAT_P, (0, 0, 0, 0))
    with pytest.raises(GraspInputError, match="spread"):
        engine.evaluate("barrett", "phone", PALM_FLAT_P, PALM_FLAT_Q, {"spread": 7.0})


#: a user-style parallel-jaw gripper as files only (hands/jaw/jaw.urdf + grasp_profile.yaml)
USER_MODELS = Path(__file__).resolve().parents[1] / "data" / "models"


def test_a_users_gripper_and_object_work_as_files_only(tmp_path, monkeypatch):
    obj_dir = tmp_path / "objects" / "block"
    obj_dir.mkdir(parents=True)
    trimesh.creation.box((0.03, 0.04, 0.05)).export(obj_dir / "block.stl")
    (obj_dir / "block.yaml").write_text("mesh: block.stl\nmaterial: wood\nmass: 0.06\n")
    monkeypatch.setenv(
        "GRASP_QUALITY_MODEL_PATH", os.pathsep.join([str(USER_MODELS), str(tmp_path)])
    )
    registry.clear_caches()
    assert "jaw" in registry.hand_ids() and "block" in registry.object_ids()

    engine = Engine(tolerance=TOL)
    # gripper base 2 mm below the block, jaws open across its 40 mm width (y)
    ev = engine.evaluate("jaw", "block", (0.0, 0.0, -0.027), (0, 0, 0, 1))
    assert ev.status == OK, ev.message
    planes = sorted((p for p in ev.patches if p.type == "plane"), key=lambda p: p.normal[1])
    assert [p.link for p in planes] == ["left_finger", "right_finger"]
    assert [len(p.vertices) for p in planes] == [4, 4]
    assert np.allclose(planes[0].normal, (0, -1, 0), atol=1e-9)  # left jaw pushes towards -y
    assert np.allclose(planes[1].normal, (0, 1, 0), atol=1e-9)
    assert all(p.mu == pytest.approx(1.0) for p in planes)  # rubber on wood
    assert ev.quality.force_closure and ev.quality.epsilon > 0
    # a friction table without the hand's materials: refused, naming the missing pair
    (tmp_path / "glass_only.yaml").write_text("static_friction:\n  glass: {glass: 0.2}\n")
    with pytest.raises(GraspInputError, match="rubber|metal|wood"):
        Engine(tmp_path / "glass_only.yaml").evaluate("jaw", "block", (0, 0, -0.027), (0, 0, 0, 1))
    registry.clear_caches()


def test_a_grid_grasp_with_a_qhull_dupridge_is_still_scored(engine):
    """Regression: at this grid point Qhull's default 6-D options fail ("QH6347 ... wide merge")
    on a full-rank wrench set; with Q12 it is scored. Checked independently: epsilon is the
    length of the longest ray along the worst direction inside conv(W) (a linear program), and
    the volume is that of a joggled hull (QJ) of the same wrenches."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull

    ev = engine.evaluate("barrett", "phone", (0.02805, -0.030, 0.015), PALM_FLAT_Q, {"spread": 0.0})
    assert ev.status == OK and ev.quality.force_closure, ev.quality.reason
    W = np.asarray(ev.quality.wrenches)
    u = ev.quality.worst_wrench / np.linalg.norm(ev.quality.worst_wrench)
    # maximise t: W^T lam = t u, sum lam = 1, lam >= 0   (variables lam..., t)
    k = len(W)
    A_eq = np.zeros((7, k + 1))
    A_eq[:6, :k], A_eq[:6, k], A_eq[6, :k] = W.T, -u, 1.0
    lp = linprog(
        np.r_[np.zeros(k), -1.0],
        A_eq=A_eq,
        b_eq=np.r_[np.zeros(6), 1.0],
        bounds=[(0, None)] * k + [(None, None)],
        method="highs",
    )
    assert lp.status == 0
    assert ev.quality.epsilon == pytest.approx(-lp.fun, rel=1e-6)
    assert ev.quality.volume == pytest.approx(ConvexHull(W, qhull_options="QJ").volume, rel=1e-6)


def test_no_line_contact_is_shorter_than_the_contact_band(engine):
    """Regression: at the palm-flat pose on the centre of gravity, f2_distal's edge touched the
    handset over 0.09 mm, once reported as a LINE of two near-identical vertices (duplicate
    wrenches for Qhull). A segment within 2 tolerances is a POINT."""
    ev = engine.evaluate("barrett", "phone", PALM_FLAT_P[:2] + (0.0,), PALM_FLAT_Q, {"spread": 0.0})
    assert ev.status == OK
    by_link = {p.link: p for p in ev.patches}
    assert by_link["f2_distal"].type == "point"
    for y in (-0.06, -0.03, 0.0, 0.03, 0.06):
        ev = engine.evaluate(
            "barrett", "phone", (PALM_FLAT_P[0], y, 0.0), PALM_FLAT_Q, {"spread": 0.0}
        )
        for p in ev.patches:
            if p.type == "line":
                assert np.linalg.norm(p.vertices[1] - p.vertices[0]) > 2 * TOL, (y, p.link)
