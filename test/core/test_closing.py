"""Closing (section 3.2) and the penetration pre-check, with real fcl geometry."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_quality.contact.closing import BOUND_STEP_DISTANCE, close_fingers
from grasp_quality.contact.collision import build_scene, link_distance, penetrating_links
from grasp_quality.model.hand import full_joint_values, link_poses
from grasp_quality.model.hand_loader import load_hand

HANDS = Path(__file__).resolve().parents[2] / "src" / "hand_description" / "hands"
TOL = 1e-4


@pytest.fixture(scope="module")
def barrett():
    return load_hand(HANDS / "barrett" / "barrett.urdf", HANDS / "barrett" / "grasp_profile.yaml")


@pytest.fixture(scope="module")
def dlr():
    return load_hand(HANDS / "dlr" / "dlr.urdf", HANDS / "dlr" / "grasp_profile.yaml")


def _hand_pose(z=0.0, y=0.0, x=0.0, rot=None):
    T = np.eye(4)
    if rot is not None:
        T[:3, :3] = rot
    T[:3, 3] = (x, y, z)
    return T


def _poses_in_object(hand, pose, values):
    return {n: pose @ T for n, T in link_poses(hand, values).items()}


def _check_closed(hand, scene, pose, values, info, tol=TOL):
    """No link penetrates; each touching link is within tolerance; every finger's moved links
    are clear of the object (distance > 0)."""
    poses = _poses_in_object(hand, pose, values)
    assert penetrating_links(scene, poses, tolerance=1e-9) == []
    for f in hand.fingers:
        fi = info[f.name]
        for ln in f.links:
            if not hand.links[ln].shapes:
                continue
            d = link_distance(scene, ln, poses[ln])
            assert d > 0.0, f"{ln} intersects the object after closing"
            if ln in fi.touching:
                assert d <= tol, f"{ln} touching but {d} from the object"
            if fi.distances[ln] > BOUND_STEP_DISTANCE:  # far on a fine mesh: a lower bound
                assert d >= fi.distances[ln] - 1e-12
            else:
                assert d == pytest.approx(fi.distances[ln], abs=1e-12)
        if fi.status == "contact":
            assert fi.touching
        # every joint within its limits
        for jn in f.joints:
            j = hand.joints[jn]
            assert j.lower - 1e-9 <= values[jn] <= j.upper + 1e-9, jn


# ------------------------------------------------------------------------------------ Barrett
@pytest.mark.parametrize("spread", [0.0, math.pi / 3, math.pi / 2])
def test_barrett_closes_on_a_box(barrett, spread):
    box = trimesh.creation.box((0.06, 0.06, 0.1))
    scene = build_scene(barrett, box)
    pose = _hand_pose(z=-0.05 - 0.013)  # palm face 13 mm below the box, approach +z
    before = scene.queries
    values, info = close_fingers(barrett, box, pose, {"spread": spread}, scene, tolerance=TOL)
    queries = scene.queries - before
    _check_closed(barrett, scene, pose, values, info)
    assert {f: i.status for f, i in info.items()} == {
        "f1": "contact",
        "f2": "contact",
        "f3": "contact",
    }
    for i in info.values():
        assert any(0 < i.distances[ln] <= TOL for ln in i.touching)
    assert values["spread"] == spread and values["f2_spread"] == pytest.approx(spread)
    # coupled distal joints (no breakaway here: the distal links touch first)
    for f in ("f1", "f2", "f3"):
        if not info[f].breakaway:
            assert values[f"{f}_distal"] == pytest.approx(
                values[f"{f}_proximal"] / 3 + math.radians(40)
            )
    assert queries < 200  # a few tens of distance queries per grasp


def test_barrett_closes_on_a_rotated_offset_box(barrett):
    box = trimesh.creation.box((0.057, 0.203, 0.052))
    scene = build_scene(barrett, box)
    R = trimesh.transformations.rotation_matrix(0.25, [1, 0.3, 0])[:3, :3]
    pose = _hand_pose(z=-0.026 - 0.045, y=0.01, x=-0.005, rot=R)
    assert (
        penetrating_links(scene, _poses_in_object(barrett, pose, full_joint_values(barrett))) == []
    )
    values, info = close_fingers(barrett, box, pose, {"spread": 0.4}, scene)
    _check_closed(barrett, scene, pose, values, info)
    assert any(i.status == "contact" for i in info.values())


def test_breakaway_proximal_blocked_distal_continues(barrett):
    # a wide slab just above the proximal links: they touch its underside first; the distal
    # joints, beyond the slab's edges, break away and curl around the edges
    slab = trimesh.creation.box((0.2, 0.2, 0.05))
    scene = build_scene(barrett, slab)
    pose = _hand_pose(z=-0.025 - 0.03)
    values, info = close_fingers(barrett, slab, pose, {"spread": 0.0}, scene)
    _check_closed(barrett, scene, pose, values, info)
    for f in ("f1", "f2", "f3"):
        fi = info[f]
        assert fi.breakaway and fi.coupled_joint == f"{f}_distal"
        assert f"{f}_proximal" in fi.touching
        coupled = values[f"{f}_proximal"] / 3 + math.radians(40)
        assert values[f"{f}_distal"] > coupled + math.radians(5)
        assert f"{f}_distal" in fi.touching or values[f"{f}_distal"] == pytest.approx(
            barrett.joints[f"{f}_distal"].upper
        )
    # the proximal stopped well before its limit
    assert values["f1_proximal"] < math.radians(60)


def test_no_breakaway_when_the_distal_touches_first(barrett):
    box = trimesh.creation.box((0.06, 0.06, 0.1))
    scene = build_scene(barrett, box)
    pose = _hand_pose(z=-0.063)
    values, info = close_fingers(barrett, box, pose, {"spread": 0.0}, scene)
    for f in ("f1", "f2", "f3"):
        assert info[f].touching == (f"{f}_distal",) and not info[f].breakaway


def test_finger_touching_nothing_ends_at_limit(barrett):
    tiny = trimesh.creation.box((0.01, 0.01, 0.01))
    scene = build_scene(barrett, tiny)
    pose = _hand_pose(z=-0.3)  # far below the object
    values, info = close_fingers(barrett, tiny, pose, {"spread": 1.0}, scene)
    for f in barrett.fingers:
        assert info[f.name].status == "limit" and info[f.name].at_limit
        assert info[f.name].touching == ()
        assert values[f.closing_joint] == pytest.approx(barrett.joints[f.closing_joint].upper)
        assert info[f.name].samples <= 5  # the whole sweep is certified free in a few steps


def test_thin_sheet_is_not_tunnelled(barrett):
    # a 1 mm sheet above the hand: every finger must stop on it, none passes through
    sheet = trimesh.creation.box((0.4, 0.4, 0.001))
    scene = build_scene(barrett, sheet)
    pose = _hand_pose(z=-0.07)
    values, info = close_fingers(barrett, sheet, pose, {"spread": 0.5}, scene)
    _check_closed(barrett, scene, pose, values, info)
    poses = _poses_in_object(barrett, pose, values)
    for f in ("f1", "f2", "f3"):
        assert info[f].status == "contact"
        tip = poses[f"{f}_distal"] @ [0.055, 0, 0, 1]
        assert tip[2] < 0  # below the sheet (object frame z = 0)


def test_open_values_default_to_lower_limits(barrett):
    box = trimesh.creation.box((0.06, 0.06, 0.1))
    scene = build_scene(barrett, box)
    pose = _hand_pose(z=-0.063)
    a, _ = close_fingers(barrett, box, pose, {"spread": 0.2}, scene)
    b, _ = close_fingers(barrett, box, pose, full_joint_values(barrett, {"spread": 0.2}), scene)
    assert a == pytest.approx(b)
    # a closing joint given by the caller starts there (here: already past the contact)
    c, info = close_fingers(barrett, box, pose, {"spread": 0.2, "f1_proximal": 0.3}, scene)
    assert c["f1_proximal"] >= 0.3


# ------------------------------------------------------------------------------------ pre-check
def test_precheck_flags_a_penetrating_open_hand(barrett):
    box = trimesh.creation.box((0.06, 0.06, 0.1))
    scene = build_scene(barrett, box)
    open_values = full_joint_values(barrett, {"spread": 0.0})
    # palm face 5 mm inside the bottom face of the box
    inside = _hand_pose(z=-0.05 + 0.005)
    flagged = penetrating_links(scene, _poses_in_object(barrett, inside, open_values))
    assert "palm" in flagged
    # clear of the box: nothing flagged
    clear = _hand_pose(z=-0.05 - 0.02)
    assert penetrating_links(scene, _poses_in_object(barrett, clear, open_values)) == []


def test_precheck_touching_is_not_penetrating(barrett):
    # the palm face laid exactly on a face of a big block (knuckles beside it)
    block = trimesh.creation.box((0.02, 0.04, 0.05))
    scene = build_scene(barrett, block)
    pose = _hand_pose(z=-0.025)
    poses = _poses_in_object(barrett, pose, full_joint_values(barrett, {"spread": 0.0}))
    assert link_distance(scene, "palm", poses["palm"]) == 0.0
    assert penetrating_links(scene, poses, tolerance=TOL) == []
    # 1 mm deeper it penetrates
    poses = _poses_in_object(
        barrett, _hand_pose(z=-0.024), full_joint_values(barrett, {"spread": 0.0})
    )
    assert "palm" in penetrating_links(scene, poses, tolerance=TOL)


def test_precheck_link_wholly_inside_the_object(barrett):
    big = trimesh.creation.box((1.0, 1.0, 1.0))
    scene = build_scene(barrett, big)
    poses = _poses_in_object(barrett, _hand_pose(), full_joint_values(barrett))
    # fcl's surface distance is positive, yet every link is inside
    assert link_distance(scene, "palm", poses["palm"]) > 0.1
    assert set(penetrating_links(scene, poses)) == set(barrett.links)


def test_precheck_object_wholly_inside_a_link(barrett):
    pebble = trimesh.creation.icosphere(subdivisions=1, radius=0.002)
    pebble.apply_translation([0, 0, -0.005])  # inside the palm plate
    scene = build_scene(barrett, pebble)
    poses = _poses_in_object(barrett, _hand_pose(), full_joint_values(barrett))
    assert penetrating_links(scene, poses) == ["palm"]


# ------------------------------------------------------------------------------------ DLR
def test_dlr_closes_with_rounded_fingertips(dlr):
    box = trimesh.creation.box((0.052, 0.203, 0.057))
    scene = build_scene(dlr, box)
    # palm face (x = -28 mm, facing -x) 5 mm from the box; the fingers reach along +y
    T_obj = np.eye(4)
    T_obj[:3, 3] = (-0.028 - 0.026 - 0.005, 0.20, 0.0)
    pose = np.linalg.inv(T_obj)
    values, info = close_fingers(dlr, box, pose, {"thumb_j1": 0.5}, scene)
    _check_closed(dlr, scene, pose, values, info)
    assert info["middle"].touching == ("middle_distal",)
    assert info["thumb"].status == "contact"
    for f in dlr.fingers:
        n = f.name
        assert values[f"{n}_j4"] == pytest.approx(1.047619 * values[f"{n}_j3"] + math.pi / 2)


# ------------------------------------------------------------------ a user's parallel-jaw gripper
#: the gripper's URDF and grasp profile, shared with test_engine.py
JAW = Path(__file__).resolve().parents[1] / "data" / "models" / "hands" / "jaw"


def test_parallel_jaw_gripper_closes_on_a_box():
    hand = load_hand(JAW / "jaw.urdf", JAW / "grasp_profile.yaml")
    assert hand.links["base"].material == "metal"
    box = trimesh.creation.box((0.03, 0.04, 0.05))  # 40 mm between the jaws
    scene = build_scene(hand, box)
    pose = _hand_pose(z=-0.025 - 0.002)  # base 2 mm below the box
    values, info = close_fingers(hand, box, pose, {}, scene)
    _check_closed(hand, scene, pose, values, info)
    # inner jaw faces at |y| = 0.065 - q - 0.005 = 0.02 within the tolerance
    for side in ("left", "right"):
        assert info[side].status == "contact"
        assert info[side].touching == (f"{side}_finger",)
        q = values[f"{side}_joint"]
        assert 0.065 - q - 0.005 - 0.02 == pytest.approx(0.0, abs=TOL)
        assert 0.065 - q - 0.005 - 0.02 > 0
    # an object out of the jaws' way: they end at their limit (scene built on the fly)
    aside = trimesh.creation.box((0.01, 0.01, 0.01))
    aside.apply_translation((0.1, 0.0, 0.0))
    values, info = close_fingers(hand, aside, pose, {}, None)
    assert all(i.status == "limit" for i in info.values())
