"""Hand configurations: pose from position + quaternion, validated caller-set joints."""

import dataclasses
import math

import numpy as np
import pytest

from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.transforms import normalize_quaternion
from grasp_quality.model.configuration import (
    HandConfiguration,
    joints_from_lists,
    make_configuration,
)
from grasp_quality.model.hand_loader import load_hand

URDF = """<?xml version="1.0"?>
<robot name="tiny">
  <link name="base">
    <collision><geometry><box size="0.05 0.05 0.01"/></geometry></collision>
  </link>
  <link name="knuckle"/>
  <link name="proximal">
    <collision><geometry><box size="0.04 0.01 0.01"/></geometry></collision>
  </link>
  <link name="distal"><collision><geometry><sphere radius="0.005"/></geometry></collision></link>
  <link name="slider">
    <collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision>
  </link>
  <link name="cap"/>
  <joint name="spread" type="revolute">
    <parent link="base"/><child link="knuckle"/><axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="1.0" effort="1" velocity="1"/>
  </joint>
  <joint name="proximal" type="revolute">
    <parent link="knuckle"/><child link="proximal"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="2.0" effort="1" velocity="1"/>
  </joint>
  <joint name="distal" type="revolute">
    <parent link="proximal"/><child link="distal"/><origin xyz="0.04 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0.2" upper="1.0" effort="1" velocity="1"/>
    <mimic joint="proximal" multiplier="0.333" offset="0.2"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="slider"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.02" effort="1" velocity="1"/>
  </joint>
  <joint name="fixed_cap" type="fixed"><parent link="base"/><child link="cap"/></joint>
</robot>
"""
PROFILE = """base_link: base
default_material: rubber
fingers:
  - name: f
    joints: [spread, proximal, distal]
    closing_joint: proximal
    breakaway: true
"""

IDENTITY_Q = (0.0, 0.0, 0.0, 1.0)


@pytest.fixture(scope="module")
def hand(tmp_path_factory):
    d = tmp_path_factory.mktemp("tiny")
    (d / "tiny.urdf").write_text(URDF)
    (d / "grasp_profile.yaml").write_text(PROFILE)
    return load_hand(d / "tiny.urdf", d / "grasp_profile.yaml")


# ---------------------------------------------------------------------------- pose
def test_identity(hand):
    c = make_configuration(hand, (0.1, -0.2, 0.3), IDENTITY_Q, {})
    assert isinstance(c, HandConfiguration)
    expect = np.eye(4)
    expect[:3, 3] = (0.1, -0.2, 0.3)
    np.testing.assert_array_equal(c.pose, expect)
    assert dict(c.joints) == {}
    np.testing.assert_allclose(c.position, (0.1, -0.2, 0.3))
    np.testing.assert_allclose(c.quaternion, IDENTITY_Q)


def test_quaternion_is_x_y_z_w(hand):
    h = math.sqrt(0.5)
    c = make_configuration(hand, (0, 0, 0), (0, 0, h, h), None)  # +90 deg about z
    np.testing.assert_allclose(c.pose[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(c.quaternion, (0, 0, h, h), atol=1e-12)
    c = make_configuration(hand, (0, 0, 0), (1, 0, 0, 0), None)  # 180 deg about x
    np.testing.assert_allclose(c.pose[:3, :3], np.diag([1, -1, -1]), atol=1e-15)


def test_pose_is_a_rigid_transform(hand):
    q = np.array([0.3, -0.5, 0.2, 0.7])
    q /= np.linalg.norm(q)
    c = make_configuration(hand, (1, 2, 3), q, {})
    R = c.pose[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_array_equal(c.pose[3], (0, 0, 0, 1))


def test_quaternion_within_tolerance_is_normalised(hand):
    q = np.array([0, 0, 0, 1 + 0.9e-6])
    c = make_configuration(hand, (0, 0, 0), q, {})
    np.testing.assert_allclose(c.pose[:3, :3], np.eye(3), atol=1e-15)
    assert normalize_quaternion(q)[3] == 1.0
    assert np.linalg.norm(normalize_quaternion((0.6, 0.8 * (1 - 5e-7), 0, 0))) == pytest.approx(
        1.0, abs=1e-15
    )


@pytest.mark.parametrize(
    "q",
    [
        (0, 0, 0, 1 + 2e-6),
        (0, 0, 0, 1 - 2e-6),
        (0, 0, 0, 0),
        (1, 1, 1, 1),
        (0, 0, 0, 2),
        (0.5, 0.5, 0.5, 0.5 + 1e-5),
    ],
)
def test_non_unit_quaternion_is_rejected(hand, q):
    with pytest.raises(GraspInputError, match="quaternion.*norm"):
        make_configuration(hand, (0, 0, 0), q, {})


@pytest.mark.parametrize(
    "position, quaternion, field",
    [
        ((math.nan, 0, 0), IDENTITY_Q, "position"),
        ((0, math.inf, 0), IDENTITY_Q, "position"),
        ((0, 0), IDENTITY_Q, "position"),
        ((0, 0, 0, 0), IDENTITY_Q, "position"),
        (("a", 0, 0), IDENTITY_Q, "position"),
        ((0, 0, 0), (0, 0, math.nan, 1), "quaternion"),
        ((0, 0, 0), (0, 0, 0, -math.inf), "quaternion"),
        ((0, 0, 0), (0, 0, 1), "quaternion"),
        ((0, 0, 0), None, "quaternion"),
    ],
)
def test_bad_position_or_quaternion(hand, position, quaternion, field):
    with pytest.raises(GraspInputError, match=field):
        make_configuration(hand, position, quaternion, {})


def test_pose_and_joints_are_read_only(hand):
    c = make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"spread": 0.1})
    with pytest.raises(ValueError):
        c.pose[0, 3] = 1.0
    with pytest.raises(TypeError):
        c.joints["spread"] = 0.2
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.pose = np.eye(4)


# ---------------------------------------------------------------------------- joints
def test_settable_joints(hand):
    c = make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"spread": 0.25, "slide": 0.01})
    assert dict(c.joints) == {"spread": 0.25, "slide": 0.01}


def test_unknown_joint_names_the_joint_and_the_settable_ones(hand):
    with pytest.raises(GraspInputError) as e:
        make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"elbow": 0.0})
    msg = str(e.value)
    assert "elbow" in msg and "spread" in msg and "slide" in msg
    assert "proximal" not in msg.split("settable joints:")[1]


def test_mimic_joint_is_rejected_unless_evaluating_as_given(hand):
    with pytest.raises(GraspInputError, match="'distal'.*proximal.*mimic"):
        make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"distal": 0.3})
    # as given, a coupled joint that broke away keeps its measured value
    config = make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"distal": 0.3}, allow_closing=True)
    assert config.joints == {"distal": 0.3}


def test_fixed_joint_is_rejected(hand):
    with pytest.raises(GraspInputError, match="fixed_cap.*fixed"):
        make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"fixed_cap": 0.0})


def test_closing_joint_only_when_evaluating_as_given(hand):
    with pytest.raises(GraspInputError, match="'proximal'.*closing"):
        make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"proximal": 1.0})
    c = make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"proximal": 1.0}, allow_closing=True)
    assert c.joints["proximal"] == 1.0


@pytest.mark.parametrize(
    "name, value", [("spread", -0.6), ("spread", 1.0 + 1e-6), ("slide", -1e-3), ("slide", 0.03)]
)
def test_values_outside_limits_name_joint_value_and_limits(hand, name, value):
    with pytest.raises(GraspInputError) as e:
        make_configuration(hand, (0, 0, 0), IDENTITY_Q, {name: value})
    msg = str(e.value)
    j = hand.joints[name]
    assert name in msg and f"{value:.9g}" in msg
    assert f"{j.lower:.9g}" in msg and f"{j.upper:.9g}" in msg


def test_limit_slack_clips(hand):
    c = make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"spread": 1.0 + 5e-10, "slide": -5e-10})
    assert c.joints["spread"] == 1.0 and c.joints["slide"] == 0.0


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, "0.1", None, True, [0.1]])
def test_non_finite_or_non_numeric_values(hand, value):
    with pytest.raises(GraspInputError, match="spread"):
        make_configuration(hand, (0, 0, 0), IDENTITY_Q, {"spread": value})


def test_numpy_scalars_are_accepted(hand):
    c = make_configuration(hand, np.zeros(3), np.array(IDENTITY_Q), {"spread": np.float32(0.5)})
    assert c.joints["spread"] == pytest.approx(0.5)
    assert type(c.joints["spread"]) is float


# ---------------------------------------------------------------------------- lists
def test_joints_from_lists():
    assert joints_from_lists(["a", "b"], [0.1, 0.2]) == {"a": 0.1, "b": 0.2}
    assert joints_from_lists([], []) == {}


def test_joints_from_lists_length_mismatch():
    with pytest.raises(GraspInputError, match=r"names \(2\).*positions \(1\)"):
        joints_from_lists(["a", "b"], [0.1])


def test_joints_from_lists_duplicates_and_bad_names():
    with pytest.raises(GraspInputError, match="'a' given twice"):
        joints_from_lists(["a", "a"], [0.1, 0.2])
    with pytest.raises(GraspInputError, match="name"):
        joints_from_lists(["", "b"], [0.1, 0.2])


# ---------------------------------------------------------------------------- the Barrett hand
@pytest.fixture(scope="module")
def barrett():
    from grasp_quality.model.registry import load_hand_by_id

    return load_hand_by_id("barrett")


def test_barrett_spread_is_the_settable_joint(barrett):
    c = make_configuration(barrett, (0, 0, 0.2), IDENTITY_Q, {"spread": math.pi / 2})
    assert c.joints == {"spread": math.pi / 2}
    with pytest.raises(GraspInputError, match="spread.*outside"):
        make_configuration(barrett, (0, 0, 0), IDENTITY_Q, {"spread": math.pi + 1e-3})
    with pytest.raises(GraspInputError, match="f2_spread.*mimic"):
        make_configuration(barrett, (0, 0, 0), IDENTITY_Q, {"f2_spread": 0.1})
    with pytest.raises(GraspInputError, match="f1_distal.*mimic"):
        make_configuration(barrett, (0, 0, 0), IDENTITY_Q, {"f1_distal": 0.8})
    for j in ("f1_proximal", "f2_proximal", "f3_proximal"):
        with pytest.raises(GraspInputError, match=f"{j}.*closing"):
            make_configuration(barrett, (0, 0, 0), IDENTITY_Q, {j: 0.5})
        make_configuration(barrett, (0, 0, 0), IDENTITY_Q, {j: 0.5}, allow_closing=True)
