"""Vendor URDFs as shipped, and coupled fingers: package:// meshes (STL, DAE, OBJ) resolved
through the model roots, the ament index and ROS_PACKAGE_PATH; a gripper closed at q = 0
(`closes_toward: lower`); a mimic finger that touches first stops the closing (no link ends
inside the object, checked with the engine's own collision check)."""

import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_quality.engine import OK, Engine
from grasp_quality.errors import GraspInputError
from grasp_quality.model import registry
from grasp_quality.model.hand_loader import load_hand

MODELS = Path(__file__).resolve().parents[1] / "data" / "models"
HAND_DIR = MODELS / "hands" / "vendor_gripper"
PKG = MODELS / "vendor_gripper_description"
TOL = 1e-4
HALF = 0.015  # half width (y) of the test block


@pytest.fixture
def models(tmp_path, monkeypatch):
    """The test model root plus a 30 x 30 x 30 mm block (wood) in tmp_path."""
    d = tmp_path / "objects" / "block30"
    d.mkdir(parents=True)
    trimesh.creation.box((0.03, 2 * HALF, 0.03)).export(d / "block30.stl")
    (d / "block30.yaml").write_text("mesh: block30.stl\nmaterial: wood\nmass: 0.02\n")
    monkeypatch.setenv("GRASP_QUALITY_MODEL_PATH", os.pathsep.join([str(MODELS), str(tmp_path)]))
    registry.clear_caches()
    yield tmp_path
    registry.clear_caches()


def test_vendor_gripper_loads_unedited(models):
    hand = registry.load_hand_by_id("vendor_gripper")
    # three mesh formats, all through package:// URIs
    assert all(len(hand.links[n].shapes) == 1 for n in ("hand", "left_finger", "right_finger"))
    (finger,) = hand.fingers
    assert finger.closes_toward == "lower" and finger.direction == -1.0
    # the mimic finger is moved by the closing joint although it is in no finger's chain
    assert set(finger.links) == {"left_finger", "right_finger"}
    assert hand.open_value("finger_joint1") == pytest.approx(0.04)  # open at the upper limit
    assert hand.closed_limit("finger_joint1") == 0.0


@pytest.mark.parametrize("offset", [-0.012, -0.005, 0.005, 0.012])
def test_off_centre_object_no_finger_ends_inside(models, offset):
    """Fingers' inner faces are at y = +q (left) and y = -q (right, mimic). The block centred at
    y = offset: the nearer face is at |offset| + HALF, so closing must stop there with the nearer
    finger touching and nothing inside the block."""
    engine = Engine(tolerance=TOL)
    # hand 5 mm below the block's bottom face (block from z = -15 mm; fingers from z = 2 mm)
    ev = engine.evaluate("vendor_gripper", "block30", (0.0, -offset, -0.02), (0, 0, 0, 1))
    assert ev.status == OK, ev.message
    q = ev.joints["finger_joint1"]
    assert abs(offset) + HALF <= q <= abs(offset) + HALF + TOL
    near = "left_finger" if offset > 0 else "right_finger"
    far = "right_finger" if offset > 0 else "left_finger"
    assert {p.link for p in ev.patches} == {near}
    # not force closure, and the message says why: the coupled finger stopped short, by the
    # offset twice over (the block's far face is 2 |offset| from the open finger's face)
    assert not ev.quality.force_closure
    gap = re.search(rf"link {far} \(joint finger_joint\d\) ended ([\d.]+) mm", ev.message)
    assert gap and f"stopped when {near} touched" in ev.message, ev.message
    assert float(gap.group(1)) == pytest.approx(2e3 * abs(offset), abs=TOL * 1e3 + 0.05)
    # the engine's own collision check on the returned joints: nothing penetrates
    again = engine.evaluate(
        "vendor_gripper", "block30", (0.0, -offset, -0.02), (0, 0, 0, 1), ev.joints, close=False
    )
    assert again.status == OK and again.colliding_links == ()


def test_centred_object_both_fingers_touch(models):
    ev = Engine(tolerance=TOL).evaluate("vendor_gripper", "block30", (0, 0, -0.02), (0, 0, 0, 1))
    assert ev.status == OK
    assert {p.link for p in ev.patches} == {"left_finger", "right_finger"}
    assert ev.quality.force_closure  # two rubber pads squeezing a wooden block
    assert "coupled" not in ev.message


def test_coupled_gaps_name_only_parts_of_their_own():
    """A Barrett finger's distal joint mimics its closing joint but sits inside its subtree: no
    coupled part of its own, so a finger stopped by its proximal link alone reports no gap."""
    from grasp_quality.contact.closing import CONTACT, FingerClosing, coupled_gaps

    hand = registry.load_hand_by_id("barrett")
    f = hand.fingers[0]
    prox, dist = (ln for ln in f.links if hand.links[ln].shapes)
    info = {f.name: FingerClosing(f.name, CONTACT, f.closing_joint, 1.0, (prox,), False, None)}
    far = {prox: 0.0, dist: 0.005}
    assert coupled_gaps(hand, info, lambda ln: far.get(ln, 1.0), TOL) == ()


GUIDED = """<?xml version="1.0"?><robot name="{name}">
<link name="hand"><collision><origin xyz="0 0 -0.01"/><geometry><box size="0.04 0.16 0.02"/>
</geometry></collision></link>
<link name="left_pad">{pad_left}</link><link name="right_pad">{pad_right}</link>{extra_links}
{joints}
</robot>"""
PAD = (
    '<collision><origin xyz="0 {y} 0.03"/><geometry><box size="0.02 0.01 0.05"/></geometry>'
    "</collision>"
)


def _slide(name, parent, child, axis, y, mimic=None, multiplier=1):
    m = f'<mimic joint="{mimic}" multiplier="{multiplier}"/>' if mimic else ""
    return (
        f'<joint name="{name}" type="prismatic"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 {y} 0"/><axis xyz="0 {axis} 0"/>'
        f'<limit lower="0" upper="0.04" effort="1" velocity="1"/>{m}</joint>'
    )


@pytest.fixture
def guided(models):
    """Two prismatic jaws on a 10 mm ball's sides: 'guided' has a guide link beside the left
    jaw on its own mimic joint (a 4-bar's inner knuckle, never touching); 'crossed' has the
    right jaw in another finger, on a carriage that mimics the left jaw's joint."""
    o = models / "objects" / "ball10"
    o.mkdir(parents=True)
    trimesh.creation.icosphere(4, radius=0.01).export(o / "ball10.stl")
    (o / "ball10.yaml").write_text("mesh: ball10.stl\nmaterial: wood\nmass: 0.02\n")
    guide = (
        '<link name="guide"><collision><origin xyz="0 0.005 0"/><geometry>'
        '<box size="0.02 0.01 0.004"/></geometry></collision></link>'
    )
    hands = {
        "guided": (
            guide,
            _slide("jA", "hand", "left_pad", -1, 0.04)
            + _slide("jG", "hand", "guide", -1, 0.05, "jA")
            + _slide("jR", "hand", "right_pad", 1, -0.04, "jA"),
            "  - {name: g, joints: [jA], closing_joint: jA}\n",
        ),
        # Robotiq's pattern: the follower declares limits [0, 0.04] but mimics with -1
        "flipped": (
            "",
            _slide("jA", "hand", "left_pad", -1, 0.04)
            + _slide("jR", "hand", "right_pad", -1, -0.04, "jA", multiplier=-1),
            "  - {name: g, joints: [jA], closing_joint: jA}\n",
        ),
        "crossed": (
            '<link name="carriage"/>',
            _slide("jA", "hand", "left_pad", -1, 0.04)
            + _slide("jF", "hand", "carriage", 1, -0.04, "jA")
            + _slide("jB", "carriage", "right_pad", 1, 0.0),
            "  - {name: a, joints: [jA], closing_joint: jA}\n"
            "  - {name: b, joints: [jF, jB], closing_joint: jB}\n",
        ),
    }
    for name, (links, joints, fingers) in hands.items():
        d = models / "hands" / name
        d.mkdir(parents=True)
        pads = {"pad_left": PAD.format(y=0.005), "pad_right": PAD.format(y=-0.005)}
        (d / f"{name}.urdf").write_text(
            GUIDED.format(name=name, extra_links=links, joints=joints, **pads)
        )
        (d / "grasp_profile.yaml").write_text(
            f"id: {name}\nbase_link: hand\nfingers:\n{fingers}default_material: rubber\n"
        )
    registry.clear_caches()
    return models


@pytest.mark.parametrize(("hand", "offset"), [("guided", 0.0), ("crossed", 0.01)])
def test_no_gap_when_the_jaws_both_touch(guided, hand, offset):
    """Both jaws end on the ball: no coupled gap in the message, although a guide link never
    touches ('guided') and the right jaw's finger closes after the left's ('crossed': the left
    finger's own closing left it 20 mm short, before the second finger closed)."""
    ev = Engine(tolerance=TOL).evaluate(hand, "ball10", (0.0, -offset, -0.03), (0, 0, 0, 1))
    assert {p.link for p in ev.patches} == {"left_pad", "right_pad"}, ev.message
    assert "coupled" not in ev.message, ev.message


def test_a_follower_declared_against_its_coupling_takes_the_values_it_gives(guided):
    """Robotiq's URDFs declare a mimic follower's limits [0, x] with multiplier -1, so every
    value the coupling gives it is <= 0: its limits take in what the coupling gives (and keep the
    declared ones), so the closed joints the engine returns are valid input again, as a
    joint_states of the real gripper listing every joint is."""
    hand = registry.load_hand_by_id("flipped")
    assert (hand.joints["jR"].lower, hand.joints["jR"].upper) == (-0.04, 0.04)
    assert (hand.joints["jA"].lower, hand.joints["jA"].upper) == (0.0, 0.04)  # a leader: as is
    engine = Engine(tolerance=TOL)
    ev = engine.evaluate("flipped", "ball10", (0.0, 0.0, -0.03), (0, 0, 0, 1))
    assert ev.status == OK and {p.link for p in ev.patches} == {"left_pad", "right_pad"}
    assert ev.joints["jR"] == pytest.approx(-ev.joints["jA"]) and ev.joints["jR"] < 0
    again = engine.evaluate(
        "flipped", "ball10", (0.0, 0.0, -0.03), (0, 0, 0, 1), ev.joints, close=False
    )
    assert again.status == OK, again.message
    assert again.colliding_links == ()  # the engine's own check: nothing inside the ball
    assert {p.link for p in again.patches} == {"left_pad", "right_pad"}


def test_a_jaw_touching_when_open_names_the_other(models):
    """The block against the left jaw at its open value (closing BLOCKED at once): the right
    jaw stays open, 50 mm away, and the message says so."""
    off = 0.04 - HALF + TOL / 2  # the block's near face on the open left jaw (y = 0.04)
    ev = Engine(tolerance=TOL).evaluate("vendor_gripper", "block30", (0, -off, -0.02), (0, 0, 0, 1))
    assert not ev.quality.force_closure
    gap = re.search(
        r"coupled link right_finger \(joint finger_joint2\) ended ([\d.]+) mm", ev.message
    )
    assert gap and float(gap.group(1)) == pytest.approx(1e3 * (0.04 + off - HALF), abs=0.1), (
        ev.message
    )


def _copy_hand(dst: Path, urdf_text: str | None = None) -> tuple[Path, Path]:
    dst.mkdir(parents=True)
    urdf = dst / "vendor_gripper.urdf"
    urdf.write_text(urdf_text or (HAND_DIR / "vendor_gripper.urdf").read_text())
    shutil.copy(HAND_DIR / "grasp_profile.yaml", dst / "grasp_profile.yaml")
    return urdf, dst / "grasp_profile.yaml"


def test_package_resolved_through_ros_package_path(tmp_path, monkeypatch):
    monkeypatch.delenv("GRASP_QUALITY_MODEL_PATH", raising=False)
    monkeypatch.delenv("GRASP_QUALITY_ALLOW_EXTERNAL_MESHES", raising=False)  # not needed
    shutil.copytree(PKG, tmp_path / "ws" / "src" / "vendor_gripper_description")
    urdf, prof = _copy_hand(tmp_path / "elsewhere")
    with pytest.raises(GraspInputError, match="vendor_gripper_description.*not found"):
        load_hand(urdf, prof)
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws" / "src"))
    hand = load_hand(urdf, prof)
    assert hand.links["left_finger"].shapes[0].mesh is not None


def test_package_resolved_through_the_ament_index(tmp_path, monkeypatch):
    monkeypatch.delenv("GRASP_QUALITY_MODEL_PATH", raising=False)
    monkeypatch.delenv("GRASP_QUALITY_ALLOW_EXTERNAL_MESHES", raising=False)  # not needed
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    prefix = tmp_path / "install"
    shutil.copytree(PKG, prefix / "share" / "vendor_gripper_description")
    urdf, prof = _copy_hand(tmp_path / "elsewhere")
    monkeypatch.setenv(
        "AMENT_PREFIX_PATH", os.pathsep.join([str(prefix), os.environ.get("AMENT_PREFIX_PATH", "")])
    )
    hand = load_hand(urdf, prof)
    assert len(hand.links["right_finger"].shapes) == 1


def test_unknown_package_names_it_and_where_it_looked(tmp_path, monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "rpp"))
    text = (HAND_DIR / "vendor_gripper.urdf").read_text()
    urdf, prof = _copy_hand(
        tmp_path / "h", text.replace("vendor_gripper_description/meshes/hand", "no_such_pkg/hand")
    )
    with pytest.raises(GraspInputError) as e:
        load_hand(urdf, prof)
    msg = str(e.value)
    assert "no_such_pkg" in msg and "searched" in msg and str(tmp_path / "rpp") in msg
    assert "link 'hand'" in msg


def test_closes_toward_is_checked(tmp_path):
    urdf, prof = _copy_hand(tmp_path / "h")
    prof.write_text(prof.read_text().replace("closes_toward: lower", "closes_toward: inward"))
    with pytest.raises(GraspInputError, match="closes_toward"):
        load_hand(urdf, prof)


def test_default_closing_direction_unchanged(models):
    """A profile without closes_toward closes from the lower limit (the shipped hands)."""
    hand = registry.load_hand_by_id("jaw")
    assert all(f.closes_toward == "upper" for f in hand.fingers)
    assert hand.open_values() == {"left_joint": 0.0, "right_joint": 0.0}
    assert np.isclose(hand.closed_limit("left_joint"), 0.06)


def test_a_package_uri_cannot_leave_its_package(tmp_path, monkeypatch):
    """package://pkg/../x resolves outside the package's directory: refused, naming the mesh,
    even though the package itself was found (on ROS_PACKAGE_PATH, outside the model root)."""
    monkeypatch.delenv("GRASP_QUALITY_MODEL_PATH", raising=False)
    monkeypatch.delenv("GRASP_QUALITY_ALLOW_EXTERNAL_MESHES", raising=False)
    shutil.copytree(PKG, tmp_path / "ws" / "src" / "vendor_gripper_description")
    shutil.copy(PKG / "meshes" / "hand.stl", tmp_path / "ws" / "outside.stl")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws" / "src"))
    text = (
        (HAND_DIR / "vendor_gripper.urdf")
        .read_text()
        .replace(
            "package://vendor_gripper_description/meshes/hand.stl",
            "package://vendor_gripper_description/../../outside.stl",
        )
    )
    urdf, prof = _copy_hand(tmp_path / "elsewhere", text)
    with pytest.raises(GraspInputError, match="link 'hand'.*is outside .*gripper_description"):
        load_hand(urdf, prof)


def _package_copy(tmp_path, monkeypatch) -> Path:
    """The vendor package copied onto ROS_PACKAGE_PATH (no model root): its meshes dir."""
    monkeypatch.delenv("GRASP_QUALITY_MODEL_PATH", raising=False)
    shutil.copytree(PKG, tmp_path / "ws" / "src" / "vendor_gripper_description")
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws" / "src"))
    return tmp_path / "ws" / "src" / "vendor_gripper_description" / "meshes"


def test_a_collada_mesh_in_millimetres_is_read_in_metres(tmp_path, monkeypatch):
    """COLLADA's <unit meter="0.001"/> is applied (as RViz and Gazebo do): the finger drawn in
    millimetres is the same finger as the one drawn in metres."""
    urdf, prof = _copy_hand(tmp_path / "elsewhere")
    meshes = _package_copy(tmp_path, monkeypatch)
    before = load_hand(urdf, prof).links["left_finger"].shapes[0].mesh.bounds
    mm = trimesh.load(meshes / "finger_left.dae", force="mesh")
    mm.apply_scale(1000.0)
    text = trimesh.exchange.dae.export_collada(mm).decode()
    text = text.replace("<asset>", '<asset><unit meter="0.001" name="millimeter"/>', 1)
    assert '<unit meter="0.001"' in text
    (meshes / "finger_left.dae").write_text(text)
    after = load_hand(urdf, prof).links["left_finger"].shapes[0].mesh.bounds
    assert np.allclose(after, before, rtol=0, atol=1e-9), (after, before)


def test_nan_in_a_hand_mesh_is_named_not_dropped(tmp_path, monkeypatch):
    """A NaN vertex in a collision mesh: an error naming the file, not a finger whose triangles
    trimesh's processing dropped (an open finger that evaluates as if nothing happened)."""
    urdf, prof = _copy_hand(tmp_path / "elsewhere")
    meshes = _package_copy(tmp_path, monkeypatch)
    lines = (meshes / "finger_right.obj").read_text().splitlines()
    first = next(i for i, ln in enumerate(lines) if ln.startswith("v "))
    lines[first] = "v nan 0 0"
    (meshes / "finger_right.obj").write_text("\n".join(lines) + "\n")
    with pytest.raises(GraspInputError, match=r"finger_right\.obj.*1 vertices with NaN"):
        load_hand(urdf, prof)


CHAIN_URDF = """<?xml version="1.0"?>
<robot name="{name}">
  <link name="hand"><collision><origin xyz="0 0 -0.01"/>
    <geometry><box size="0.04 0.16 0.02"/></geometry></collision></link>
  <link name="mount"/>
  <link name="left_finger"><collision><origin xyz="0 0.005 0.03"/>
    <geometry><box size="0.02 0.01 0.05"/></geometry></collision></link>
  <link name="left_aux"/>
  <link name="right_finger"><collision><origin xyz="0 -0.005 0.03"/>
    <geometry><box size="0.02 0.01 0.05"/></geometry></collision></link>
  <joint name="mount_joint" type="fixed"><parent link="hand"/><child link="mount"/></joint>
  <joint name="A" type="prismatic"><parent link="mount"/><child link="left_finger"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
  <joint name="B" type="prismatic"><parent link="left_finger"/><child link="left_aux"/>
    <axis xyz="1 0 0"/>{limit_b}<mimic joint="A" multiplier="1"/></joint>
  <joint name="C" type="prismatic"><parent link="hand"/><child link="right_finger"/>
    <axis xyz="0 -1 0"/>{limit_c}<mimic joint="{lead_c}" multiplier="1"/></joint>
</robot>
"""
CHAIN_PROFILE = """id: {name}
base_link: hand
fingers:
  - {{name: g, joints: [A], closing_joint: A, closes_toward: lower}}
default_material: rubber
materials: {{hand: metal}}
"""
LIMIT = '<limit lower="0" upper="0.04" effort="1" velocity="1"/>'


@pytest.mark.parametrize(
    "name, lead_c, limit_b, limit_c",
    [
        ("direct", "A", LIMIT, LIMIT),
        ("chain", "B", LIMIT, LIMIT),  # C mimics B mimics A, C first in the tree
        ("chain_nolimits", "B", '<limit effort="1" velocity="1"/>', ""),
    ],
)
def test_a_mimic_of_a_mimic_moves_while_closing(models, name, lead_c, limit_b, limit_c):
    """The right finger follows A through B whatever the joints' order in the tree: the block
    8 mm off centre, the right finger touches first and closing stops there (before, with C
    earlier in the tree than B, C stood still during the sweep: the left finger closed on to
    the block, and C then jumped 16 mm into it). A mimic joint's limits may be left out (URDF
    makes lower and upper optional): its leader's limits through the coupling."""
    d = models / "hands" / f"mimic_{name}"
    d.mkdir(parents=True)
    hid = f"mimic_{name}"
    (d / f"{hid}.urdf").write_text(
        CHAIN_URDF.format(name=hid, lead_c=lead_c, limit_b=limit_b, limit_c=limit_c)
    )
    (d / "grasp_profile.yaml").write_text(CHAIN_PROFILE.format(name=hid))
    hand = registry.load_hand_by_id(hid)
    assert (hand.joints["C"].lower, hand.joints["C"].upper) == (0.0, 0.04)
    engine = Engine(tolerance=TOL)
    pose = ((0.0, 0.008, -0.03), (0, 0, 0, 1))
    ev = engine.evaluate(hid, "block30", *pose)
    assert ev.status == OK, ev.message
    # the block spans y in [-0.023, 0.007] in the hand frame: the right face at y = -q
    assert 0.023 <= ev.joints["A"] <= 0.023 + TOL
    assert ev.joints["C"] == pytest.approx(ev.joints["A"])
    assert {p.link for p in ev.patches} == {"right_finger"}
    again = engine.evaluate(hid, "block30", *pose, ev.joints, close=False)
    assert again.status == OK and again.colliding_links == ()


def test_a_mimic_without_limits_of_a_continuous_joint_is_refused(tmp_path):
    text = CHAIN_URDF.format(name="m", lead_c="A", limit_b=LIMIT, limit_c="")
    text = text.replace('<joint name="A" type="prismatic">', '<joint name="A" type="continuous">')
    text = text.replace(
        '<axis xyz="0 1 0"/><limit lower="0" upper="0.04"', '<axis xyz="0 0 1"/><limit'
    )
    (tmp_path / "m.urdf").write_text(text)
    (tmp_path / "grasp_profile.yaml").write_text(CHAIN_PROFILE.format(name="m"))
    with pytest.raises(GraspInputError, match="joint 'C'.*needs <limit lower= upper=>.*'A'"):
        load_hand(tmp_path / "m.urdf", tmp_path / "grasp_profile.yaml")


def test_a_urdf_rooted_above_the_hand_loads_the_hand_below_base_link(models):
    """A vendor's URDF rooted above the hand (a world link, an arm's flange with its own
    geometry, fixed joints down to the hand): the hand is base_link and what hangs below it,
    the rest is not part of it (it was refused: "links ... are not below it")."""
    text = (HAND_DIR / "vendor_gripper.urdf").read_text()
    above = (
        '<link name="world"/>\n'
        '  <link name="flange"><collision><geometry><box size="0.2 0.2 0.01"/></geometry>'
        "</collision></link>\n"
        '  <joint name="world_joint" type="fixed"><parent link="world"/><child link="flange"/>'
        "</joint>\n"
        '  <joint name="flange_joint" type="fixed"><parent link="flange"/><child link="hand"/>'
        '<origin xyz="0 0 0.1"/></joint>\n'
        '  <link name="hand">'
    )
    d = models / "hands" / "rooted_gripper"
    shutil.copytree(HAND_DIR, d)
    (d / "vendor_gripper.urdf").unlink()
    (d / "rooted_gripper.urdf").write_text(text.replace('<link name="hand">', above, 1))
    prof = (
        (d / "grasp_profile.yaml").read_text().replace("id: vendor_gripper", "id: rooted_gripper")
    )
    (d / "grasp_profile.yaml").write_text(prof)
    registry.clear_caches()
    hand = registry.load_hand_by_id("rooted_gripper")
    assert set(hand.links) == {"hand", "left_finger", "right_finger"}
    assert set(hand.joints) == {"finger_joint1", "finger_joint2"}
    engine = Engine(tolerance=TOL)
    pose = ((0.0, -0.005, -0.02), (0, 0, 0, 1))
    rooted = engine.evaluate("rooted_gripper", "block30", *pose)
    plain = engine.evaluate("vendor_gripper", "block30", *pose)
    assert rooted.status == plain.status == OK
    assert rooted.joints == pytest.approx(plain.joints)
    assert rooted.quality.epsilon == pytest.approx(plain.quality.epsilon)


KEPT_URDF = """<?xml version="1.0"?><robot name="kept">
<link name="hand"><collision><origin xyz="0 0 -0.01"/><geometry><box size="0.04 0.16 0.02"/>
</geometry></collision></link>
<link name="left_pad"><collision><origin xyz="0 0.005 0.03"/><geometry>
<mesh filename="../meshes/pad.stl"/></geometry></collision></link>
<link name="right_pad"><collision><origin xyz="0 -0.005 0.03"/><geometry>
<mesh filename="../meshes/pad.stl"/></geometry></collision></link>
{joints}
</robot>"""


@pytest.fixture
def kept(models):
    """A vendor package kept as shipped in the model root (its URDF under urdf/ with its own
    file name, meshes by relative paths ../meshes/), and a hand directory holding only the
    grasp profile."""
    pkg = models / "kept_gripper_description"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    trimesh.creation.box((0.02, 0.01, 0.05)).export(pkg / "meshes" / "pad.stl")
    joints = _slide("jA", "hand", "left_pad", -1, 0.04) + _slide(
        "jR", "hand", "right_pad", 1, -0.04, "jA"
    )
    (pkg / "urdf" / "kept_gripper.urdf").write_text(KEPT_URDF.format(joints=joints))
    d = models / "hands" / "kept"
    d.mkdir(parents=True)
    profile = "base_link: hand\nfingers:\n  - {name: g, joints: [jA], closing_joint: jA}\n"
    profile += "default_material: rubber\n"
    (d / "grasp_profile.yaml").write_text(
        "urdf: ../../kept_gripper_description/urdf/kept_gripper.urdf\n" + profile
    )
    registry.clear_caches()
    return d, profile


def test_the_profile_names_a_vendor_urdf_kept_as_shipped(kept):
    d, _ = kept
    assert "kept" in registry.hand_ids()
    hand = registry.load_hand_by_id("kept")
    assert hand.urdf.name == "kept_gripper.urdf"
    # the relative mesh paths resolve from the URDF's own directory
    assert hand.links["left_pad"].shapes[0].mesh.extents == pytest.approx([0.02, 0.01, 0.05])
    ev = Engine(tolerance=TOL).evaluate("kept", "block30", (0, 0, -0.02), (0, 0, 0, 1))
    assert ev.status == OK and {p.link for p in ev.patches} == {"left_pad", "right_pad"}


def test_a_hand_directory_without_its_urdf_says_what_it_holds(kept):
    d, profile = kept
    (d / "grasp_profile.yaml").write_text(profile)  # no urdf: key, no kept.urdf
    shutil.copy(d.parents[1] / "kept_gripper_description/urdf/kept_gripper.urdf", d)
    registry.clear_caches()
    with pytest.raises(GraspInputError) as e:
        registry.load_hand_by_id("kept")
    msg = str(e.value)
    assert "unknown hand id 'kept'" in msg and "kept/kept.urdf does not exist" in msg, msg
    assert "here: kept_gripper.urdf: name it kept.urdf or set `urdf:`" in msg, msg


@pytest.mark.parametrize("value", ["/abs/kept.urdf", "[a.urdf]", "''"])
def test_a_bad_profile_urdf_without_a_default_beside_it_is_named(kept, value):
    """No kept.urdf beside the profile: the hand is no hand, and the unknown-id error says why
    (the profile's value), not that kept.urdf is missing."""
    d, profile = kept
    (d / "grasp_profile.yaml").write_text(f"urdf: {value}\n" + profile)
    registry.clear_caches()
    with pytest.raises(GraspInputError, match="urdf: .* is not a path relative to the profile"):
        registry.load_hand_by_id("kept")


@pytest.mark.parametrize(
    "value, match",
    [
        ("../../../../../../../etc/hostname", "outside the model root"),
        ("[a.urdf]", "is not a path relative to the profile's directory"),
        ("/abs/kept.urdf", "is not a path relative to the profile's directory"),
    ],
)
def test_a_bad_profile_urdf_is_named(kept, value, match):
    d, profile = kept
    if value.startswith("../"):  # a file outside every root that exists
        outside = d.parents[2] / "outside.urdf"
        outside.write_text(KEPT_URDF)
        value = os.path.relpath(outside, d)
    (d / "grasp_profile.yaml").write_text(f"urdf: {value}\n" + profile)
    (d / "kept.urdf").write_text(KEPT_URDF)  # a default beside it must not hide the problem
    registry.clear_caches()
    with pytest.raises(GraspInputError, match=match):
        registry.load_hand_by_id("kept")


TWO_LINK = """<?xml version="1.0"?><robot name="{name}">
<link name="palm"><collision><origin xyz="0 0 -0.005"/><geometry><box size="0.04 0.1 0.01"/>
</geometry></collision></link>
<link name="proximal"><collision><origin xyz="0 0 0.025"/><geometry>
<box size="0.01 0.01 0.05"/></geometry></collision></link>
<link name="distal"><collision><origin xyz="0 0 0.02"/><geometry>
<box size="0.01 0.01 0.04"/></geometry></collision></link>
<joint name="j1" type="revolute"><parent link="palm"/><child link="proximal"/>
<origin xyz="0 0.03 0"/><axis xyz="1 0 0"/><limit lower="0" upper="1.2" effort="1" velocity="1"/>
</joint>
<joint name="j2" type="revolute"><parent link="proximal"/><child link="distal"/>
<origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="-0.2" upper="0.9" effort="1" velocity="1"/>
</joint>
</robot>"""


@pytest.fixture
def two_link(models):
    """One finger of two revolute joints and no <mimic> (an Allegro finger's kind), bending
    toward -y; the profile's `closes_with` (or none) per hand id."""
    o = models / "objects" / "ball10"
    o.mkdir(parents=True, exist_ok=True)
    trimesh.creation.icosphere(4, radius=0.01).export(o / "ball10.stl")
    (o / "ball10.yaml").write_text("mesh: ball10.stl\nmaterial: wood\nmass: 0.02\n")

    def make(name, closes_with="", breakaway="false", toward="upper", urdf=TWO_LINK):
        d = models / "hands" / name
        d.mkdir(parents=True)
        (d / f"{name}.urdf").write_text(urdf.format(name=name))
        extra = f", closes_with: {closes_with}" if closes_with else ""
        extra += f", closes_toward: {toward}"
        (d / "grasp_profile.yaml").write_text(
            "base_link: palm\nfingers:\n"
            f"  - {{name: f, joints: [j1, j2], closing_joint: j1, breakaway: {breakaway}{extra}}}\n"
            "default_material: rubber\n"
        )
        registry.clear_caches()
        return name

    return make


def test_closes_with_moves_a_joint_the_urdf_does_not_couple(two_link):
    """Without closes_with the distal joint stays where the caller set it (0) and the finger
    closes as one stick; with {j2: 0.5} it follows at half the rate and stops at its own upper
    limit (0.9) while j1 closes on to its limit (1.2 x 0.5 = 0.6 < 0.9; rate 2: 2.4 -> 0.9).
    Far from the object nothing touches, so both run to their limits."""
    far = (0.0, 0.5, 0.0)
    engine = Engine(tolerance=TOL)
    stick = engine.evaluate(two_link("stick"), "ball10", far, (0, 0, 0, 1))
    assert stick.joints["j1"] == pytest.approx(1.2) and stick.joints["j2"] == 0.0
    half = registry.load_hand_by_id(two_link("half", "{j2: 0.5}"))
    assert half.settable_joints == () and half.joints["j2"].mimic == ("j1", 0.5, 0.0)
    assert set(half.fingers[0].links) == {"proximal", "distal"}
    ev = engine.evaluate("half", "ball10", far, (0, 0, 0, 1))
    assert ev.joints["j1"] == pytest.approx(1.2) and ev.joints["j2"] == pytest.approx(0.6)
    ev = engine.evaluate(two_link("double", "{j2: 2.0}"), "ball10", far, (0, 0, 0, 1))
    assert ev.joints["j1"] == pytest.approx(1.2) and ev.joints["j2"] == pytest.approx(0.9)


def test_closes_with_stops_when_the_following_link_touches(two_link):
    """The finger stops when either link touches and nothing ends inside the ball (the engine's
    own collision check on the returned joints): a ball in the distal link's path stops both
    joints together; a ball beside the proximal link stops it, and with breakaway the distal
    joint then closes on alone (to its limit: the ball is below its reach)."""
    engine = Engine(tolerance=TOL)
    # the hand pose is the palm's in the object frame: minus the ball's place in the palm frame
    distal_path, proximal_path = (0.0, 0.0, -0.06), (0.0, -0.005, -0.025)
    cases = (
        ("follow", "false", distal_path, {"distal"}, False),
        ("follow_low", "false", proximal_path, {"proximal"}, False),
        ("follow_break", "true", proximal_path, {"proximal"}, True),
    )
    for name, breakaway, at, touching, broke in cases:
        ev = engine.evaluate(two_link(name, "{j2: 1.0}", breakaway), "ball10", at, (0, 0, 0, 1))
        assert ev.status == OK, ev.message
        assert {p.link for p in ev.patches} == touching, (name, ev.message)
        q1, q2 = ev.joints["j1"], ev.joints["j2"]
        assert 0 < q1 < 1.2
        assert (q2 == pytest.approx(0.9) and q2 > q1) if broke else q2 == pytest.approx(q1)
        again = engine.evaluate(name, "ball10", at, (0, 0, 0, 1), ev.joints, close=False)
        assert again.status == OK and again.colliding_links == ()


def test_closes_with_near_the_object_checks_the_poses_it_reports(two_link):
    """Rate 2: the distal joint reaches its limit (0.9) at j1 = 0.45 and stays there while j1
    goes on. Balls placed at the tip of poses past that point: the closing must check the
    clipped poses it returns (it checked j2 = 2 j1 beyond the limit: a contact reported with
    the link 21 mm away, or a link ending inside the ball)."""
    from grasp_quality.model.hand import link_poses

    engine = Engine(tolerance=TOL)
    hand = registry.load_hand_by_id(two_link("steep", "{j2: 2.0}"))
    for j1 in (0.55, 0.8):
        clipped = link_poses(hand, {"j1": j1, "j2": 0.9})
        tip = (clipped["distal"] @ np.array([0, 0, 0.04 + 0.011, 1]))[:3]  # a ball beyond it
        at = tuple(-tip)
        ev = engine.evaluate("steep", "ball10", at, (0, 0, 0, 1))
        assert ev.status == OK, ev.message
        assert ev.joints["j2"] == pytest.approx(0.9) and ev.joints["j1"] > 0.45
        assert {p.link for p in ev.patches} == {"distal"}, ev.message
        again = engine.evaluate("steep", "ball10", at, (0, 0, 0, 1), ev.joints, close=False)
        assert again.status == OK and again.colliding_links == ()


def test_closes_with_from_the_open_values_either_way(two_link):
    """A finger closed toward its lower limit (open at the upper): the follower starts at its
    own open value when the closing joint is at its open (upper) value; a follower whose limits
    exclude 0 starts at the nearest limit."""
    lower = TWO_LINK.replace(
        '<axis xyz="1 0 0"/><limit lower="0" upper="1.2"',
        '<axis xyz="-1 0 0"/><limit lower="-1.2" upper="0"',
    )
    hand = registry.load_hand_by_id(two_link("low", "{j2: -1.0}", toward="lower", urdf=lower))
    assert hand.open_value("j1") == 0.0
    assert hand.joints["j2"].mimic == ("j1", -1.0, 0.0)
    shifted = TWO_LINK.replace('lower="-0.2" upper="0.9"', 'lower="0.1" upper="0.9"')
    hand = registry.load_hand_by_id(two_link("shifted", "{j2: 1.0}", urdf=shifted))
    assert hand.joints["j2"].mimic == ("j1", 1.0, 0.1)  # open at 0.1 when j1 is open at 0
    far = (0.0, 0.5, 0.0)
    ev = Engine(tolerance=TOL).evaluate("low", "ball10", far, (0, 0, 0, 1))
    assert ev.joints["j1"] == pytest.approx(-1.2) and ev.joints["j2"] == pytest.approx(0.9)


@pytest.mark.parametrize(
    "closes_with, match",
    [
        ("{j1: 1.0}", "not one of the finger's other joints"),
        ("{nope: 1.0}", "not one of the finger's other joints"),
        ("{j2: 0}", "rate must not be 0"),
        ("{j2: .nan}", "not finite"),
        ("{j2: fast}", "is not a number"),
        ("[j2]", "must be a mapping joint -> rate"),
    ],
)
def test_a_bad_closes_with_is_named(two_link, closes_with, match):
    name = two_link("bad", closes_with)
    with pytest.raises(GraspInputError, match=match) as e:
        registry.load_hand_by_id(name)
    assert "finger 'f'" in str(e.value)


# ------------------------------------------------------------------- hands shipped as xacro
MACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="gripper" params="prefix stroke">
    <xacro:property name="pkg" value="package://vendor_gripper_description/meshes"/>
    <link name="${prefix}hand">
      <collision><geometry><mesh filename="${pkg}/hand.stl"/></geometry></collision>
    </link>
    <xacro:macro name="finger" params="side mesh sign">
      <link name="${prefix}${side}_finger">
        <collision><geometry><mesh filename="${pkg}/${mesh}"/></geometry></collision>
      </link>
    </xacro:macro>
    <xacro:finger side="left" mesh="finger_left.dae" sign="1"/>
    <xacro:finger side="right" mesh="finger_right.obj" sign="-1"/>
    <joint name="${prefix}finger_joint1" type="prismatic">
      <parent link="${prefix}hand"/><child link="${prefix}left_finger"/>
      <origin xyz="0 0 0.002"/><axis xyz="0 1 0"/>
      <limit lower="0.0" upper="${stroke}" effort="100" velocity="0.2"/>
    </joint>
    <joint name="${prefix}finger_joint2" type="prismatic">
      <parent link="${prefix}hand"/><child link="${prefix}right_finger"/>
      <origin xyz="0 0 0.002"/><axis xyz="0 -1 0"/>
      <limit lower="0.0" upper="${stroke}" effort="100" velocity="0.2"/>
      <mimic joint="${prefix}finger_joint1" multiplier="1" offset="0"/>
    </joint>
    <ros2_control name="${prefix}gripper" type="system"><hardware/></ros2_control>
  </xacro:macro>
</robot>
"""
TOP = """<?xml version="1.0"?>
<robot name="vendor_gripper" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="stroke" default="0.02"/>
  <xacro:include filename="$(find vendor_gripper_description)/urdf/gripper_macro.xacro"/>
  <xacro:gripper prefix="$(arg prefix)" stroke="$(arg stroke)"/>
</robot>
"""


def _xacro_hand(root, args="{stroke: 0.04}", top=TOP, hid="xgripper"):
    """The vendor gripper as a vendor ships it in xacro: the package (macro file, top-level
    .urdf.xacro, the meshes) in model root `root`, and a hand whose profile names the top-level
    file with its arguments."""
    pkg = root / "vendor_gripper_description"
    if not pkg.exists():
        shutil.copytree(PKG / "meshes", pkg / "meshes")
        (pkg / "urdf").mkdir()
        (pkg / "urdf" / "gripper_macro.xacro").write_text(MACRO)
    (pkg / "urdf" / f"{hid}.urdf.xacro").write_text(top)
    hand = root / "hands" / hid
    hand.mkdir(parents=True)
    profile = (HAND_DIR / "grasp_profile.yaml").read_text().replace("vendor_gripper", hid)
    profile += f"urdf: ../../vendor_gripper_description/urdf/{hid}.urdf.xacro\n"
    if args:
        profile += f"xacro_args: {args}\n"
    (hand / "grasp_profile.yaml").write_text(profile)
    return hand


def test_a_hand_shipped_as_xacro_is_expanded_at_load(models):
    """The vendor gripper written as vendors write theirs (a macro file included through
    $(find pkg), nested macros, properties, an argument the profile gives, a <ros2_control>
    block): it loads, and closes on the block exactly as the plain URDF does."""
    _xacro_hand(models)
    hand = registry.load_hand_by_id("xgripper")
    assert hand.open_value("finger_joint1") == pytest.approx(0.04)  # the profile's stroke
    assert set(hand.fingers[0].links) == {"left_finger", "right_finger"}
    engine = Engine(tolerance=TOL)
    got, want = (
        engine.evaluate(h, "block30", (0.0, 0.0, -0.02), (0, 0, 0, 1))
        for h in ("xgripper", "vendor_gripper")
    )
    assert got.status == OK, got.message
    assert got.joints == want.joints
    assert got.quality.force_closure and got.quality.volume > 0
    assert got.quality.volume == pytest.approx(want.quality.volume, rel=1e-12)
    assert [(p.link, p.type) for p in got.patches] == [(p.link, p.type) for p in want.patches]


def test_a_xacro_hand_s_default_file_and_prefix_argument(models):
    """`<id>.urdf.xacro` beside the profile is the hand's description when no `<id>.urdf` is
    there; a prefix argument renames every link and joint (the profile names them so)."""
    hand = models / "hands" / "pre"
    _xacro_hand(models, hid="unused")  # the package
    hand.mkdir(parents=True)
    (hand / "pre.urdf.xacro").write_text(
        TOP.replace("$(find vendor_gripper_description)", "../../vendor_gripper_description")
    )
    profile = (HAND_DIR / "grasp_profile.yaml").read_text().replace("vendor_gripper", "pre")
    for name in ("hand", "finger_joint1"):
        profile = profile.replace(f": {name}\n", f": p_{name}\n").replace(
            f"[{name}]", f"[p_{name}]"
        )
    (hand / "grasp_profile.yaml").write_text(profile + "xacro_args: {prefix: p_}\n")
    loaded = registry.load_hand_by_id("pre")
    assert loaded.base_link == "p_hand" and loaded.closing_joints == ("p_finger_joint1",)
    assert loaded.open_value("p_finger_joint1") == pytest.approx(0.02)  # the file's default


@pytest.mark.parametrize(
    "args, top, words",
    [
        (
            None,
            TOP.replace('<xacro:arg name="stroke" default="0.02"/>', ""),
            ["stroke", "xacro_args"],
        ),
        (
            "{stroke: 0.04}",
            TOP.replace("$(find vendor_gripper_description)", "$(find nopkg)"),
            ["$(find nopkg)", "package 'nopkg' not found", "searched"],
        ),
        (
            "{stroke: 0.04}",
            TOP.replace("gripper_macro.xacro", "missing.xacro"),
            ["could not expand", "missing.xacro"],
        ),
        ("[stroke]", TOP, ["xacro_args", "must be a mapping"]),
        ("{stroke: [1, 2]}", TOP, ["xacro_args: stroke", "string, number or boolean"]),
        ("{stroke: 0.04}", TOP.replace("$(arg stroke)", "${1/0}"), ["could not expand"]),
    ],
)
def test_xacro_errors_name_the_file_and_the_cause(models, args, top, words):
    _xacro_hand(models, args=args, top=top)
    with pytest.raises(GraspInputError) as e:
        registry.load_hand_by_id("xgripper")
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_a_xacro_include_outside_the_model_root_is_refused(models, tmp_path_factory):
    """A xacro file reads its includes; like a mesh, an include must lie in the model root or in
    a package $(find) found."""
    outside = tmp_path_factory.mktemp("elsewhere") / "macro.xacro"
    outside.write_text(MACRO)
    _xacro_hand(
        models,
        top=TOP.replace(
            "$(find vendor_gripper_description)/urdf/gripper_macro.xacro", str(outside)
        ),
    )
    with pytest.raises(GraspInputError, match=r"reads .*macro\.xacro', outside the model root"):
        registry.load_hand_by_id("xgripper")


def test_xacro_args_for_a_plain_urdf_are_refused(models):
    hand = models / "hands" / "plain"
    shutil.copytree(HAND_DIR, hand)
    (hand / "vendor_gripper.urdf").rename(hand / "plain.urdf")
    prof = hand / "grasp_profile.yaml"
    prof.write_text(prof.read_text().replace("vendor_gripper", "plain") + "xacro_args: {a: 1}\n")
    with pytest.raises(GraspInputError, match=r"plain\.urdf: the profile gives xacro_args, but"):
        registry.load_hand_by_id("plain")


def test_xacro_reads_package_uris_and_refuses_outside_files_before_reading(models, tmp_path):
    """An include through package:// (the Robotiq 2F-85's top-level file has one; xacro alone
    reads it as a relative path); a file outside the model root is refused before xacro opens
    it, so a `xacro.fatal` of its content cannot show it."""
    _xacro_hand(
        models,
        top=TOP.replace(
            "$(find vendor_gripper_description)", "package://vendor_gripper_description"
        ),
    )
    assert registry.load_hand_by_id("xgripper").open_value("finger_joint1") == pytest.approx(0.04)
    secret = tmp_path.parent / f"{tmp_path.name}_secret.yaml"
    secret.write_text("token: hunter2\n")
    leak = TOP.replace(
        "</robot>",
        f'<xacro:property name="s" value="${{xacro.load_yaml(\'{secret}\')}}"/>'
        '<xacro:if value="${s}">${xacro.fatal(str(s))}</xacro:if></robot>',
    )
    registry.clear_caches()
    shutil.rmtree(models / "hands" / "xgripper")
    _xacro_hand(models, top=leak)
    with pytest.raises(GraspInputError) as e:
        registry.load_hand_by_id("xgripper")
    assert "outside the model root" in str(e.value) and "hunter2" not in str(e.value)


def test_xacro_errors_say_where_and_misspelt_arguments_are_named(models):
    """A macro given a parameter it does not take: xacro's chain of macros and files is in the
    message. An xacro_args name that no file declares or uses (a typo would leave the default
    silently) is refused, listing the declared ones."""
    _xacro_hand(models, top=TOP.replace('stroke="$(arg stroke)"', 'stroke="$(arg stroke)" x="1"'))
    with pytest.raises(
        GraspInputError,
        match=r'Invalid parameter "x".*instantiating macro: '
        r"gripper \(.*gripper_macro\.xacro\)",
    ):
        registry.load_hand_by_id("xgripper")
    registry.clear_caches()
    shutil.rmtree(models / "hands" / "xgripper")
    _xacro_hand(models, args="{stroke: 0.04, strok: 0.03}")
    with pytest.raises(
        GraspInputError, match=r"xacro_args: strok: no argument .*declared: prefix, stroke"
    ):
        registry.load_hand_by_id("xgripper")


def test_xacro_finds_a_package_in_a_cloned_repository_and_an_empty_prefix(models):
    """`$(find pkg)` and package:// find <root>/<repo>/<pkg> when it holds a package.xml (a
    vendor repository of several packages cloned into a model root); `prefix:` with no value
    is the empty string."""
    repo = models / "vendor_ros2_drivers"
    repo.mkdir()
    _xacro_hand(models, args="{stroke: 0.04, prefix: }")
    (models / "vendor_gripper_description").rename(repo / "vendor_gripper_description")
    (repo / "vendor_gripper_description" / "package.xml").write_text("<package/>")
    profile = models / "hands" / "xgripper" / "grasp_profile.yaml"
    profile.write_text(profile.read_text().replace("../../", "../../vendor_ros2_drivers/"))
    hand = registry.load_hand_by_id("xgripper")
    assert hand.base_link == "hand" and len(hand.links["left_finger"].shapes) == 1


def test_a_xacro_hand_is_reloaded_when_an_included_file_changes(models):
    """The macro file changes (a vendor update, the user's edit): the next lookup loads the
    hand again, as after a change to the top-level file or the profile; unchanged, it is the
    same Hand object."""
    _xacro_hand(models)
    first = registry.load_hand_by_id("xgripper")
    assert registry.load_hand_by_id("xgripper") is first
    macro = models / "vendor_gripper_description" / "urdf" / "gripper_macro.xacro"
    assert macro in first.sources
    macro.write_text(MACRO.replace('upper="${stroke}"', 'upper="${stroke / 2}"'))
    st = macro.stat()
    os.utime(macro, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    again = registry.load_hand_by_id("xgripper")
    assert again is not first and again.open_value("finger_joint1") == pytest.approx(0.02)
    macro.unlink()  # gone: loaded again, and the error names it
    with pytest.raises(GraspInputError, match="gripper_macro.xacro"):
        registry.load_hand_by_id("xgripper")


def test_the_shipped_xacro_gripper_is_the_vendor_gripper(models):
    """test/data/models/hands/vendor_gripper_xacro (a model root's data, no code) expands to the
    vendor gripper: the same joints, limits, couplings and collision shapes."""
    x, plain = (registry.load_hand_by_id(h) for h in ("vendor_gripper_xacro", "vendor_gripper"))
    assert set(x.joints) == set(plain.joints) and set(x.links) == set(plain.links)
    for name, j in plain.joints.items():
        k = x.joints[name]
        assert (k.type, k.parent, k.child, k.mimic) == (j.type, j.parent, j.child, j.mimic)
        assert (k.lower, k.upper) == (j.lower, j.upper)
        np.testing.assert_array_equal(k.origin, j.origin)
        np.testing.assert_array_equal(k.axis, j.axis)
    for name, link in plain.links.items():
        assert [s.kind for s in x.links[name].shapes] == [s.kind for s in link.shapes]


def test_xacro_package_names_are_names_and_globs_stay_inside(models, tmp_path_factory):
    """`$(find ..)`, `$(find /)` and package://../ joined '..' or '/' to a model root and so
    allowed any file under it (a mesh's package:// too); a glob include outside the root was
    opened before it was checked. An optional include that is not there is no source."""
    outside = tmp_path_factory.mktemp("elsewhere")
    (outside / "notes.xacro").write_text("not xml")
    for include in (
        "$(find ..)/x.xacro",
        "$(find /)/x.xacro",
        "package://../outside/x.xacro",
        f"{outside}/no*.xacro",
        f"{models}/vendor_gripper_description/*/../../../x.xacro",
    ):
        shutil.rmtree(models / "hands" / "xgripper", ignore_errors=True)
        registry.clear_caches()
        _xacro_hand(
            models, top=TOP.replace("</robot>", f'<xacro:include filename="{include}"/></robot>')
        )
        with pytest.raises(GraspInputError) as e:
            registry.load_hand_by_id("xgripper")
        msg = str(e.value)
        assert any(
            w in msg
            for w in ("is not a package name", "outside the model root", "'..' after a wildcard")
        ), msg
        assert "could not expand" not in msg, msg
    shutil.rmtree(models / "hands" / "xgripper")
    registry.clear_caches()
    optional = '<xacro:include filename="extras.xacro" optional="true"/></robot>'
    _xacro_hand(models, top=TOP.replace("</robot>", optional))
    hand = registry.load_hand_by_id("xgripper")
    assert registry.load_hand_by_id("xgripper") is hand
    assert all(p.is_file() for p in hand.sources)


def test_a_mesh_package_uri_names_a_package(models, tmp_path):
    hand = models / "hands" / "dots"
    shutil.copytree(HAND_DIR, hand)
    urdf = hand / "vendor_gripper.urdf"
    urdf.write_text(
        urdf.read_text().replace("package://vendor_gripper_description", "package://..", 1)
    )
    urdf.rename(hand / "dots.urdf")
    prof = hand / "grasp_profile.yaml"
    prof.write_text(prof.read_text().replace("vendor_gripper", "dots"))
    with pytest.raises(GraspInputError, match=r"package '\.\.' is not a package name"):
        registry.load_hand_by_id("dots")


def test_a_profile_changed_while_its_hand_loads_loads_it_again(models, monkeypatch):
    """The files' stamp is taken before the load: a profile edited while a (slow) load runs
    is read on the next lookup, not hidden behind the hand loaded from the old one."""
    _xacro_hand(models)
    prof = models / "hands" / "xgripper" / "grasp_profile.yaml"
    load = registry._load_hand

    def load_then_edit(*a):
        hand = load(*a)
        prof.write_text(prof.read_text().replace("stroke: 0.04", "stroke: 0.03"))
        st = prof.stat()
        os.utime(prof, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
        return hand

    monkeypatch.setattr(registry, "_load_hand", load_then_edit)
    assert registry.load_hand_by_id("xgripper").open_value("finger_joint1") == pytest.approx(0.04)
    monkeypatch.setattr(registry, "_load_hand", load)
    assert registry.load_hand_by_id("xgripper").open_value("finger_joint1") == pytest.approx(0.03)


def test_a_symlinked_hand_directory_finds_its_urdf_through_the_link(models):
    """hands/<id> a symlink into a vendor package, the profile's urdf: relative to the real
    directory (../urdf/...): the path follows the link, as the operating system does."""
    pkg = models / "vendor_pkg"
    (pkg / "grasp").mkdir(parents=True)
    (pkg / "urdf").mkdir()
    shutil.copy(HAND_DIR / "vendor_gripper.urdf", pkg / "urdf" / "vg.urdf")
    prof = (HAND_DIR / "grasp_profile.yaml").read_text().replace("vendor_gripper", "vg")
    (pkg / "grasp" / "grasp_profile.yaml").write_text(prof + "urdf: ../urdf/vg.urdf\n")
    (models / "hands").mkdir(exist_ok=True)
    (models / "hands" / "vg").symlink_to(pkg / "grasp")
    assert registry.load_hand_by_id("vg").closing_joints == ("finger_joint1",)
