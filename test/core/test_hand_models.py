"""Hand descriptions: the Barrett URDF against a direct DH computation, the DLR model, and the
errors of bad descriptions (each names the file and the element)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_quality.errors import GraspInputError
from grasp_quality.model.hand import full_joint_values, link_poses
from grasp_quality.model.hand_loader import load_hand

HANDS = Path(__file__).resolve().parents[2] / "src" / "hand_description" / "hands"
BARRETT = (HANDS / "barrett" / "barrett.urdf", HANDS / "barrett" / "grasp_profile.yaml")
DLR = (HANDS / "dlr" / "dlr.urdf", HANDS / "dlr" / "grasp_profile.yaml")


# ------------------------------------------------------------------ an independent DH computation
def _rx(deg):
    t = math.radians(deg)
    return np.array(
        [
            [1, 0, 0, 0],
            [0, math.cos(t), -math.sin(t), 0],
            [0, math.sin(t), math.cos(t), 0],
            [0, 0, 0, 1.0],
        ]
    )


def _ry(deg):
    t = math.radians(deg)
    return np.array(
        [
            [math.cos(t), 0, math.sin(t), 0],
            [0, 1, 0, 0],
            [-math.sin(t), 0, math.cos(t), 0],
            [0, 0, 0, 1.0],
        ]
    )


def _rz(deg):
    t = math.radians(deg)
    return np.array(
        [
            [math.cos(t), -math.sin(t), 0, 0],
            [math.sin(t), math.cos(t), 0, 0],
            [0, 0, 1, 0],
            [0, 0, 0, 1.0],
        ]
    )


def _tr(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _dh(theta_deg, d, a, alpha_deg):
    """GraspIt's convention: Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    return _rz(theta_deg) @ _tr(0, 0, d) @ _tr(a, 0, 0) @ _rx(alpha_deg)


def barrett_tip_dh(finger: int, spread_deg: float, prox_deg: float, distal_deg=None):
    """Fingertip (mm, palm frame) from the published Barrett.xml numbers. distal_deg: the
    distal DH theta when broken away; None = coupled (d/3 + 40)."""
    theta3 = prox_deg / 3.0 + 40.0 if distal_deg is None else distal_deg
    if finger == 1:
        T = _tr(25, 0, -1) @ _ry(180) @ _dh(spread_deg + 90, 0, 50, -90)
    elif finger == 2:
        T = _tr(-25, 0, -1) @ _dh(spread_deg + 90, 0, 50, 90)
    else:
        T = _tr(0, -50, -1) @ _ry(-90) @ _rz(-90)
    T = T @ _dh(prox_deg + 5, 0, 70, 0) @ _dh(theta3, 0, 55, 0)
    return T[:3, 3]


@pytest.fixture(scope="module")
def barrett():
    return load_hand(*BARRETT)


@pytest.fixture(scope="module")
def dlr():
    return load_hand(*DLR)


@pytest.mark.parametrize(
    "spread,prox", [(0, 0), (0, 60), (30, 45), (90, 140), (180, 10), (137.5, 77.7)]
)
def test_barrett_fingertips_match_dh(barrett, spread, prox):
    values = {
        "spread": math.radians(spread),
        "f1_proximal": math.radians(prox),
        "f2_proximal": math.radians(prox * 0.5),
        "f3_proximal": math.radians(prox),
    }
    full = full_joint_values(barrett, values)
    # the mimic joints follow: f2_spread = spread, distal = proximal / 3 + 40 deg
    assert full["f2_spread"] == pytest.approx(full["spread"])
    assert full["f1_distal"] == pytest.approx(math.radians(prox / 3 + 40))
    assert full["f2_distal"] == pytest.approx(math.radians(prox * 0.5 / 3 + 40))
    poses = link_poses(barrett, full)
    tip = np.array([0.055, 0, 0, 1.0])
    for finger, link, p in (
        (1, "f1_distal", prox),
        (2, "f2_distal", prox * 0.5),
        (3, "f3_distal", prox),
    ):
        got = (poses[link] @ tip)[:3] * 1000.0
        want = barrett_tip_dh(finger, spread, p)
        np.testing.assert_allclose(got, want, atol=1e-6, err_msg=f"finger {finger}")


def test_barrett_broken_away_distal_matches_dh(barrett):
    # breakaway: the distal joint given explicitly, away from its coupling
    values = {
        "spread": math.radians(20),
        "f1_proximal": math.radians(30),
        "f1_distal": math.radians(75),
    }
    poses = link_poses(barrett, full_joint_values(barrett, values))
    got = (poses["f1_distal"] @ [0.055, 0, 0, 1.0])[:3] * 1000.0
    np.testing.assert_allclose(got, barrett_tip_dh(1, 20, 30, distal_deg=75), atol=1e-6)


def test_barrett_palm_frame_convention(barrett):
    """Origin at the centre of the palm face, +z out of the face (the approach direction)."""
    shapes = barrett.links["palm"].shapes

    def inside_palm(p):
        for s in shapes:
            m = s.mesh_in_link()
            if m.contains([p])[0]:
                return True
        return False

    assert inside_palm([0, 0, -0.001])
    assert not inside_palm([0, 0, 0.001])
    # closing moves the fingertips toward +z, fingers 1, 2 on +y and finger 3 on -y at spread 0
    open_ = link_poses(barrett, full_joint_values(barrett, {}))
    closed = link_poses(
        barrett,
        full_joint_values(
            barrett, {n: math.radians(60) for n in ("f1_proximal", "f2_proximal", "f3_proximal")}
        ),
    )
    for ln in ("f1_distal", "f2_distal", "f3_distal"):
        z0 = (open_[ln] @ [0.055, 0, 0, 1])[2]
        z1 = (closed[ln] @ [0.055, 0, 0, 1])[2]
        assert z1 > z0 > 0
    assert (open_["f1_distal"] @ [0.055, 0, 0, 1])[1] > 0.1
    assert (open_["f3_distal"] @ [0.055, 0, 0, 1])[1] < -0.1
    assert (
        (open_["f1_distal"] @ [0.055, 0, 0, 1])[0] > 0 > (open_["f2_distal"] @ [0.055, 0, 0, 1])[0]
    )


def test_barrett_description(barrett):
    assert barrett.base_link == "palm" and barrett.palm_link == "palm"
    assert set(barrett.links) == {
        "palm",
        "f1_knuckle",
        "f1_proximal",
        "f1_distal",
        "f2_knuckle",
        "f2_proximal",
        "f2_distal",
        "f3_proximal",
        "f3_distal",
    }
    assert all(link.material == "rubber" for link in barrett.links.values())
    assert barrett.settable_joints == ("spread",)
    assert [f.closing_joint for f in barrett.fingers] == [
        "f1_proximal",
        "f2_proximal",
        "f3_proximal",
    ]
    assert all(f.breakaway for f in barrett.fingers)
    j = barrett.joints
    assert (j["spread"].lower, j["spread"].upper) == pytest.approx((0.0, math.pi))
    assert j["f2_spread"].mimic == ("spread", 1.0, 0.0)
    for f in ("f1", "f2", "f3"):
        assert (j[f"{f}_proximal"].lower, j[f"{f}_proximal"].upper) == pytest.approx(
            (0.0, math.radians(140))
        )
        lead, mult, off = j[f"{f}_distal"].mimic
        assert lead == f"{f}_proximal" and mult == pytest.approx(1 / 3)
        assert off == pytest.approx(math.radians(40))
        # the coupled range fits the distal limits; breakaway may go on to 88 deg
        assert j[f"{f}_distal"].lower <= off
        assert mult * j[f"{f}_proximal"].upper + off <= j[f"{f}_distal"].upper
        assert j[f"{f}_distal"].upper == pytest.approx(math.radians(88))
    assert barrett.finger_by_name["f1"].links == ("f1_proximal", "f1_distal")
    # real size: finger 1's proximal link spans GraspIt's link2 mesh (x -84..7.7 mm)
    ext = barrett.links["f1_proximal"].shapes[0].mesh.extents
    assert ext == pytest.approx([0.0917, 0.0268, 0.0189])


def test_dlr_model(dlr):
    assert [f.name for f in dlr.fingers] == ["thumb", "fore", "middle", "ring"]
    assert not any(f.breakaway for f in dlr.fingers)
    for f in dlr.fingers:
        n = f.name
        assert f.joints == (f"{n}_j1", f"{n}_j2", f"{n}_j3", f"{n}_j4")
        assert f.closing_joint == f"{n}_j3"
        assert dlr.joints[f"{n}_j4"].mimic == (
            f"{n}_j3",
            pytest.approx(1.047619),
            pytest.approx(math.pi / 2),
        )
        assert dlr.links[f"{n}_proximal"].material == "metal"
        assert dlr.links[f"{n}_medial"].material == "metal"
        assert dlr.links[f"{n}_distal"].material == "rubber"
        assert "sphere" in [s.kind for s in dlr.links[f"{n}_distal"].shapes]
        assert (dlr.joints[f"{n}_j3"].lower, dlr.joints[f"{n}_j3"].upper) == pytest.approx(
            (0.0, math.radians(100))
        )
        assert (dlr.joints[f"{n}_j1"].lower, dlr.joints[f"{n}_j1"].upper) == pytest.approx(
            (math.radians(-20), math.radians(70))
        )
    assert dlr.links["palm"].material == "metal"
    assert len(dlr.links["palm"].shapes) >= 3  # faceted palm
    assert set(dlr.settable_joints) == {
        f"{f}_j{k}" for f in ("thumb", "fore", "middle", "ring") for k in (1, 2)
    }
    # the mimic ratio is respected by the kinematics
    full = full_joint_values(dlr, {"middle_j3": 0.6})
    assert full["middle_j4"] == pytest.approx(1.047619 * 0.6 + math.pi / 2)
    straight = link_poses(dlr, full_joint_values(dlr, {}))
    bent = link_poses(dlr, full)
    # the distal link turns by j3 + (j4 - pi/2) relative to the straight finger
    R = straight["middle_distal"][:3, :3].T @ bent["middle_distal"][:3, :3]
    angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    assert angle == pytest.approx(0.6 + 1.047619 * 0.6, abs=1e-9)
    # straight fingers point to +y; closing bends them toward the palm side (-x)
    tip = straight["middle_distal"] @ [0, -0.0466, 0, 1]
    assert tip[1] > 0.3 and abs(tip[0]) < 1e-9
    assert (bent["middle_distal"] @ [0, -0.0466, 0, 1])[0] < -0.02


def test_dlr_accepts_a_friction_table_of_its_materials(dlr):
    hand = load_hand(*DLR, friction_table=["metal", "rubber", "plastic"])
    assert hand.links["thumb_distal"].material == "rubber"


# ------------------------------------------------------------------------------ bad descriptions
GOOD_URDF = """<?xml version="1.0"?>
<robot name="mini">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>
  <link name="finger"><collision><geometry>{geometry}</geometry></collision></link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="{child}"/>
    <origin xyz="0 0.04 0.02"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.03" effort="1" velocity="1"/>
  </joint>
</robot>
"""
GOOD_PROFILE = """id: mini
base_link: base
palm_link: {palm}
fingers:
  - name: jaw
    joints: [{joint}]
    closing_joint: {closing}
    breakaway: false
materials: {{base: metal, finger: {material}}}
"""


def _write(
    tmp_path,
    geometry='<box size="0.01 0.01 0.04"/>',
    child="finger",
    palm="base",
    joint="slide",
    closing="slide",
    material="rubber",
):
    urdf = tmp_path / "mini.urdf"
    prof = tmp_path / "grasp_profile.yaml"
    urdf.write_text(GOOD_URDF.format(geometry=geometry, child=child))
    prof.write_text(GOOD_PROFILE.format(palm=palm, joint=joint, closing=closing, material=material))
    return urdf, prof


def test_minimal_description_loads(tmp_path):
    hand = load_hand(*_write(tmp_path))
    assert hand.id == "mini" and hand.closing_joints == ("slide",)
    assert hand.fingers[0].links == ("finger",)


@pytest.mark.parametrize(
    "change, file, names",
    [
        (dict(joint="slide, elbow"), "profile", ["'elbow'"]),  # profile joint not in URDF
        (dict(child="fingr"), "urdf", ["'fingr'", "'slide'"]),  # joint's child link missing
        (dict(palm="hand_palm"), "profile", ["'hand_palm'"]),  # profile link not in URDF
    ],
)
def test_description_errors_name_the_file_and_the_element(tmp_path, change, file, names):
    urdf, prof = _write(tmp_path, **change)
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    assert str(prof if file == "profile" else urdf) in str(e.value)
    for name in names:
        assert name in str(e.value)


def test_bad_mesh_path(tmp_path):
    urdf, prof = _write(tmp_path, geometry='<mesh filename="meshes/no_such_finger.stl"/>')
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    msg = str(e.value)
    assert str(urdf) in msg and "'finger'" in msg and "no_such_finger.stl" in msg


def test_unreadable_mesh(tmp_path):
    (tmp_path / "broken.stl").write_text("this is not a mesh")
    urdf, prof = _write(tmp_path, geometry='<mesh filename="broken.stl"/>')
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    assert str(urdf) in str(e.value) and "broken.stl" in str(e.value)


def test_mesh_geometry_relative_to_urdf(tmp_path):
    mesh = trimesh.creation.box((0.01, 0.01, 0.04))
    (tmp_path / "meshes").mkdir()
    mesh.export(tmp_path / "meshes" / "finger.stl")
    hand = load_hand(*_write(tmp_path, geometry='<mesh filename="meshes/finger.stl"/>'))
    assert hand.links["finger"].shapes[0].mesh.extents == pytest.approx([0.01, 0.01, 0.04])


def test_unknown_material(tmp_path):
    urdf, prof = _write(tmp_path, material="unobtainium")
    load_hand(urdf, prof)  # without a table any name is accepted
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof, friction_table=["metal", "rubber"])
    assert str(prof) in str(e.value) and "'finger'" in str(e.value)
    assert "unobtainium" in str(e.value)


def test_closing_joint_not_in_chain(tmp_path):
    urdf, prof = _write(tmp_path, closing="wrist")
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    assert str(prof) in str(e.value) and "'wrist'" in str(e.value)


def test_unparsable_urdf(tmp_path):
    urdf, prof = _write(tmp_path)
    urdf.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    assert str(urdf) in str(e.value)


def test_unknown_joint_value(barrett):
    with pytest.raises(GraspInputError) as e:
        full_joint_values(barrett, {"sprad": 0.1})
    assert "'sprad'" in str(e.value)


# ------------------------------------------------------------------------------ link colours
def test_link_colours_default_to_a_palette_by_finger(tmp_path):
    """No colours in the profile: the palm has the palm colour, the finger its palette colour
    (its tip link darker than its others)."""
    from grasp_quality.defaults import FINGER_PALETTE, PALM_COLOR

    hand = load_hand(*_write(tmp_path))
    assert hand.links["base"].color == PALM_COLOR
    finger = np.array(hand.links["finger"].color)
    assert np.allclose(finger, 0.65 * np.array(FINGER_PALETTE[0]))  # the tip: dark


def test_dlr_colours_are_its_fingers(dlr):
    """The DLR profile's finger colours: a finger's links share a hue, the tip darker."""
    for finger in dlr.fingers:
        tip = np.array(dlr.links[f"{finger.name}_distal"].color)
        light = np.array(dlr.links[f"{finger.name}_proximal"].color)
        assert tip.sum() < light.sum()
        assert np.argmax(tip) == np.argmax(light)


def test_profile_colours_set_links_and_are_checked(tmp_path):
    urdf, prof = _write(tmp_path)
    text = prof.read_text()
    prof.write_text(text + "colors: {finger: [0.1, 0.2, 0.3]}\n")
    assert load_hand(urdf, prof).links["finger"].color == (0.1, 0.2, 0.3)
    for bad, words in (
        ("colors: {finger: [0.1, 2.0, 0.3]}", ["'finger'", "[0, 1]"]),
        ("colors: {finger: red}", ["'finger'", "[r, g, b]"]),
        ("colors: {thumb: [0.1, 0.2, 0.3]}", ["'thumb'"]),
        ("colors: [0.1, 0.2, 0.3]", ["'colors'"]),
    ):
        prof.write_text(text + bad + "\n")
        with pytest.raises(GraspInputError) as e:
            load_hand(urdf, prof)
        for word in [str(prof), *words]:
            assert word in str(e.value), (bad, str(e.value))
    prof.write_text(text.replace("breakaway: false", "breakaway: false\n    color: [1, 1, 9]"))
    with pytest.raises(GraspInputError, match="finger 'jaw': color"):
        load_hand(urdf, prof)


@pytest.mark.parametrize(
    "old, new, names",
    [
        ('<origin xyz="0 0.04 0.02"/>', '<origin xyz="0 nan 0.02"/>', ["joint 'slide'", "origin"]),
        ('<origin xyz="0 0.04 0.02"/>', '<origin xyz="0 0.04 0.02" rpy="inf 0 0"/>', ["origin"]),
        (
            '<geometry><box size="0.01 0.01 0.04"/>',
            '<origin xyz="0 nan 0"/><geometry><box size="0.01 0.01 0.04"/>',
            ["link 'finger'", "origin"],
        ),
        ('<box size="0.01 0.01 0.04"/>', '<box size="0.01 nan 0.04"/>', ["link 'finger'", "box"]),
        ('<box size="0.01 0.01 0.04"/>', '<box size="0.01 inf 0.04"/>', ["box"]),
        ('<box size="0.01 0.01 0.04"/>', '<sphere radius="inf"/>', ["sphere"]),
        ('<box size="0.01 0.01 0.04"/>', '<cylinder radius="0.01" length="nan"/>', ["cylinder"]),
    ],
)
@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # yourdfpy's sin(inf) while parsing
def test_non_finite_numbers_in_the_urdf_are_refused_at_load(tmp_path, old, new, names):
    """NaN or infinite origins and sizes: an error naming the file and element at load, not a
    silently open finger (fcl given a NaN transform) or a numpy error at the first evaluation."""
    urdf, prof = _write(tmp_path)
    text = urdf.read_text()
    assert old in text
    urdf.write_text(text.replace(old, new, 1))
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    assert str(urdf) in str(e.value)
    for name in names:
        assert name in str(e.value)


@pytest.mark.parametrize("scale", ["0 0 0", "1 0 1", "1 nan 1", "1 inf 1"])
def test_a_zero_or_non_finite_mesh_scale_is_refused(tmp_path, scale):
    (tmp_path / "f.stl").write_bytes(
        trimesh.creation.box((0.01, 0.01, 0.04)).export(file_type="stl")
    )
    urdf, prof = _write(tmp_path, geometry=f'<mesh filename="f.stl" scale="{scale}"/>')
    with pytest.raises(
        GraspInputError, match="link 'finger'.*mesh scale must be finite and non-zero"
    ):
        load_hand(urdf, prof)


def test_a_mirroring_mesh_scale_loads_as_a_closed_mesh(tmp_path):
    """scale with a negative component (a left finger mirrored from the right one's mesh)."""
    (tmp_path / "f.stl").write_bytes(
        trimesh.creation.box((0.01, 0.01, 0.04)).export(file_type="stl")
    )
    urdf, prof = _write(tmp_path, geometry='<mesh filename="f.stl" scale="1 -1 1"/>')
    mesh = load_hand(urdf, prof).links["finger"].shapes[0].mesh
    assert mesh.is_watertight and mesh.volume == pytest.approx(0.01 * 0.01 * 0.04)


@pytest.mark.parametrize(
    "old, new, key",
    [
        ("base_link: base", "base_link: [base]", "base_link"),
        ("palm_link: base", "palm_link: {a: 1}", "palm_link"),
        ("- name: jaw", "- name: [a, b]", "fingers[0].name"),
        ("joints: [slide]", "joints: [[slide]]", "joints"),
        ("closing_joint: slide", "closing_joint: {x: 1}", "closing_joint"),
    ],
)
def test_profile_names_of_the_wrong_type_are_named(tmp_path, old, new, key):
    """A list or mapping where the profile wants a name: an error naming the key, not a
    TypeError from a set lookup, nor the list taken as the string "['a', 'b']"."""
    urdf, prof = _write(tmp_path)
    assert old in prof.read_text()
    prof.write_text(prof.read_text().replace(old, new, 1))
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    assert str(prof) in str(e.value) and key in str(e.value) and "not a name" in str(e.value)


def test_a_yaml_syntax_error_in_the_profile_is_one_line(tmp_path):
    urdf, prof = _write(tmp_path)
    prof.write_text(prof.read_text().replace("materials: {", "materials: {[x]: 1, "))
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    msg = str(e.value)
    assert "\n" not in msg and "unhashable key" in msg and "line 9" in msg, msg


def test_a_mesh_in_a_format_trimesh_cannot_read_is_named(tmp_path):
    (tmp_path / "finger.step").write_text("ISO-10303-21;\n")
    urdf, prof = _write(tmp_path, geometry='<mesh filename="finger.step"/>')
    with pytest.raises(GraspInputError, match=r"format 'step' is not one trimesh reads \(.*stl"):
        load_hand(urdf, prof)


def test_a_urdf_without_a_robot_name_says_which_attribute(tmp_path):
    urdf, prof = _write(tmp_path)
    urdf.write_text(urdf.read_text().replace('<robot name="mini">', "<robot>"))
    with pytest.raises(GraspInputError, match="lacks its required attribute 'name'"):
        load_hand(urdf, prof)


# ------------------------------------------------------------------- vendor URDFs' own mistakes
def _edited(tmp_path, old, new, **change):
    urdf, prof = _write(tmp_path, **change)
    text = urdf.read_text()
    assert old in text
    urdf.write_text(text.replace(old, new, 1))
    return urdf, prof


def test_a_joint_loop_through_the_base_is_refused_not_walked_forever(tmp_path):
    """Every link has one parent, so no link is the child of two joints, but the joints form a
    loop (base -> finger -> base): an error naming the joints (the tree walks never ended)."""
    loop = '<joint name="back" type="fixed"><parent link="finger"/><child link="base"/></joint>'
    urdf, prof = _edited(tmp_path, "</robot>", loop + "\n</robot>")
    with pytest.raises(GraspInputError, match=r"'slide' <- 'back' form a loop|'back' <- 'slide'"):
        load_hand(urdf, prof)


@pytest.mark.parametrize(
    "old, new, names",
    [
        (  # an unexpanded xacro file saved as .urdf
            '<robot name="mini">',
            '<robot name="mini" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
            '<xacro:property name="stroke" value="0.06"/>',
            ["line 3", "<xacro:property>", "a xacro file", "expand"],
        ),
        (  # an expression left over
            'upper="0.03"',
            'upper="${stroke/2}"',
            ["line 8", "<limit upper='${stroke/2}'>", "joint 'slide'", "xacro expression"],
        ),
        ('<origin xyz="0 0.04 0.02"/>', '<origin xyz="0 0.04"/>', ["line 7", "joint 'slide'"]),
        (
            '<axis xyz="0 -1 0"/>',
            '<axis xyz="0 -1 zero"/>',
            ["<axis xyz='0 -1 zero'>", "3 numbers"],
        ),
        (
            '<box size="0.01 0.01 0.04"/>',
            '<box size="0.01 0.01"/>',
            ["link 'finger'", "<box size='0.01 0.01'>", "needs 3 numbers"],
        ),
        ('effort="1"', 'effort="one"', ["<limit effort='one'>", "needs 1 number"]),
    ],
)
def test_xacro_and_miscounted_numbers_name_the_line_and_element(tmp_path, old, new, names):
    urdf, prof = _edited(tmp_path, old, new)
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    msg = str(e.value)
    assert msg.startswith(str(urdf)), msg
    for name in names:
        assert name in msg, msg


def test_xacro_output_keeps_its_namespace_and_loads(tmp_path):
    """xacro's output keeps the root's xmlns:xacro (the Allegro hand's URDF has it): only xacro
    elements or expressions make a file xacro."""
    urdf, prof = _edited(
        tmp_path,
        '<robot name="mini">',
        '<robot name="mini" xmlns:xacro="http://www.ros.org/wiki/xacro">',
    )
    assert load_hand(urdf, prof).closing_joints == ("slide",)


def test_a_hand_without_collision_geometry_is_named(tmp_path):
    """A vendor URDF with <visual> only (Schunk's SVH ships so): every finger would close
    through the object and every grasp would have no contacts, silently."""
    urdf, prof = _write(tmp_path)
    urdf.write_text(urdf.read_text().replace("collision>", "visual>"))
    with pytest.raises(GraspInputError, match=r"no link below base_link 'base' has <collision>"):
        load_hand(urdf, prof)
    urdf.write_text(  # the palm has geometry, the jaw has none
        GOOD_URDF.format(geometry="", child="finger").replace(
            '<link name="finger"><collision><geometry></geometry></collision></link>',
            '<link name="finger"/>',
        )
    )
    with pytest.raises(GraspInputError, match=r"finger 'jaw': none of the links .* \(finger\)"):
        load_hand(urdf, prof)


@pytest.mark.parametrize(
    "uri",
    [
        "file://{dir}/my%20meshes/f.stl",
        "file://localhost{dir}/my%20meshes/f.stl",
        "file://{dir}/my meshes/f#2?.stl",  # '#' and '?' are file name characters here
    ],
)
def test_file_uris_are_decoded(tmp_path, uri):
    (tmp_path / "my meshes").mkdir()
    trimesh.creation.box((0.01, 0.01, 0.04)).export(tmp_path / "my meshes" / "f.stl")
    trimesh.creation.box((0.01, 0.01, 0.04)).export(tmp_path / "my meshes" / "f#2?.stl")
    geometry = f'<mesh filename="{uri.format(dir=tmp_path)}"/>'
    hand = load_hand(*_write(tmp_path, geometry=geometry))
    assert hand.links["finger"].shapes[0].mesh.extents == pytest.approx([0.01, 0.01, 0.04])


@pytest.mark.parametrize(
    "uri, host", [("file://cad-server/f.stl", "cad-server"), ("file://f.stl", "f.stl")]
)
def test_a_file_uri_of_another_host_is_refused(tmp_path, uri, host):
    urdf, prof = _write(tmp_path, geometry=f'<mesh filename="{uri}"/>')
    with pytest.raises(GraspInputError, match=f"names host '{host}'"):
        load_hand(urdf, prof)


def test_a_long_chain_of_fixed_joints_is_no_loop(tmp_path):
    """3,000 fixed joints in a chain: no loop (the loop check walks each link up once)."""
    urdf, prof = _write(tmp_path)
    chain = "".join(
        f'<link name="c{k}"/><joint name="cj{k}" type="fixed"><parent link="'
        f'{"base" if k == 0 else f"c{k - 1}"}"/><child link="c{k}"/></joint>'
        for k in range(3000)
    )
    urdf.write_text(urdf.read_text().replace("</robot>", chain + "</robot>"))
    hand = load_hand(urdf, prof)
    assert len(hand.joints) == 3001 and hand.joint_order[-1] == "cj2999"


def test_a_missing_path_outside_the_model_root_says_it_is_missing(tmp_path, monkeypatch):
    """An exporting machine's absolute path (Kinova's URDFs name /Users/...): that it does not
    exist here is the news, not only that it lies outside the root."""
    monkeypatch.delenv("GRASP_QUALITY_ALLOW_EXTERNAL_MESHES", raising=False)
    (tmp_path / "hand").mkdir()
    geometry = '<mesh filename="/Users/cad/CubeSat Simulation/finger.STL"/>'
    urdf, prof = _write(tmp_path / "hand", geometry=geometry)
    with pytest.raises(GraspInputError, match="outside the model root .* and does not exist"):
        load_hand(urdf, prof)
