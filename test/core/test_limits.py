"""Bounded cost per input (issue 11): ids too long for a file name, huge joint lists and names,
far-away positions, YAML bombs and oversized model files, model files naming meshes outside their
root. Every refusal is a GraspInputError naming the field or file, and quotes at most an excerpt
of the bad value."""

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_quality import validate
from grasp_quality.defaults import (
    EXCERPT_LENGTH,
    MAX_FRAME_ID_LENGTH,
    MAX_ID_LENGTH,
    MAX_JOINTS,
    MAX_MODEL_FILE_BYTES,
    MAX_POSITION,
)
from grasp_quality.engine import Engine
from grasp_quality.errors import GraspInputError
from grasp_quality.experiments.paper import load_examples
from grasp_quality.model import locations, registry
from grasp_quality.model.configuration import joints_from_lists
from grasp_quality.model.hand_loader import load_hand
from grasp_quality.model.materials import load_friction_table
from grasp_quality.model.objects import load_object
from grasp_quality.model.yaml_files import YamlLimitError, load_yaml, parse_yaml

REPO = Path(__file__).resolve().parents[2]
MATERIALS = REPO / "config" / "materials.yaml"
PHONE_YAML = REPO / "src" / "hand_description" / "objects" / "phone" / "phone.yaml"
#: An answer quoting input must stay this short, whatever the input's size.
BOUND = 1000
GRASP = dict(position=(0.0, 0.0, 0.0344), quaternion=(0.7071067811865476, 0.7071067811865476, 0, 0))


@pytest.fixture(autouse=True)
def clean_env(monkeypatch):
    for name in (registry.MODEL_PATH_ENV, locations.EXTERNAL_MESHES_ENV, "AMENT_PREFIX_PATH"):
        monkeypatch.delenv(name, raising=False)
    registry.clear_caches()
    yield
    registry.clear_caches()


@pytest.fixture(scope="module")
def engine():
    return Engine(MATERIALS)


def _refused(call, *words):
    """The GraspInputError message of call(); asserts it is short and names `words`."""
    with pytest.raises(GraspInputError) as e:
        call()
    msg = str(e.value)
    assert len(msg) < BOUND, len(msg)
    for w in words:
        assert w in msg, msg
    return msg


# ------------------------------------------------------------------------------ excerpts
@pytest.mark.parametrize(
    "value",
    [
        "x" * 10**6,
        [f"j{i}" for i in range(10**5)],
        {str(i): i for i in range(10**5)},
        b"y" * 10**6,
    ],
)
def test_excerpt_of_a_huge_value_is_short_and_marked(value):
    text = validate.excerpt(value)
    assert len(text) < 4 * EXCERPT_LENGTH
    assert str(len(value)) in text and "..." in text


def test_excerpt_of_a_short_value_is_its_repr():
    for v in ("abc", [1, 2, 3], {"a": 1}, 2.5, None):
        assert validate.excerpt(v) == repr(v)


# ------------------------------------------------------------------------------ ids
@pytest.mark.parametrize("n", [MAX_ID_LENGTH + 1, 256, 300, 10**6])
def test_an_id_too_long_for_a_file_name_is_refused_not_an_os_error(n):
    long_id = "a" * n
    for kind, find in (("hand", registry.hand_paths), ("object", registry.object_path)):
        msg = _refused(
            lambda find=find: find(long_id), f"{kind} id", f"{n} characters", str(MAX_ID_LENGTH)
        )
        assert "phone" in msg or "barrett" in msg  # the known ids are listed


def test_an_id_at_the_limit_is_looked_up():
    assert validate.is_model_id("a" * MAX_ID_LENGTH)
    _refused(lambda: registry.object_path("a" * MAX_ID_LENGTH), "unknown object id")


def test_engine_refuses_a_huge_hand_id(engine):
    _refused(lambda: engine.evaluate("h" * 10**6, "phone", **GRASP), "hand id", "1000000")


# ------------------------------------------------------------------------------ joints
def test_a_million_joint_names_are_refused_on_their_count():
    names = [f"j{i}" for i in range(10**6)]
    _refused(lambda: joints_from_lists(names, []), "1000000", str(MAX_JOINTS))


def test_joint_lists_at_the_limit_are_accepted():
    names = [f"j{i}" for i in range(MAX_JOINTS)]
    assert len(joints_from_lists(names, [0.0] * MAX_JOINTS)) == MAX_JOINTS


def test_a_huge_joint_name_is_quoted_as_an_excerpt(engine):
    huge = "n" * 10**7
    _refused(lambda: joints_from_lists([huge], [0.0]), "joint name", "10000000 characters")
    _refused(lambda: engine.evaluate("barrett", "phone", **GRASP, joints={huge: 0.0}), "10000000")


def test_unknown_joint_names_are_quoted_as_excerpts(engine):
    long_name = "z" * 200  # within the name limit, longer than an excerpt
    msg = _refused(
        lambda: engine.evaluate("barrett", "phone", **GRASP, joints={long_name: 0.0}),
        "has no joint",
        "200 characters",
    )
    assert long_name not in msg


# ------------------------------------------------------------------------------ positions
@pytest.mark.parametrize("x", [1e308, -1e308, MAX_POSITION * 1.01])
def test_a_position_beyond_the_limit_is_refused(engine, x):
    _refused(
        lambda: engine.evaluate("barrett", "phone", (x, 0.0, 0.0), GRASP["quaternion"]),
        "position",
        f"{MAX_POSITION:g} m",
    )


def test_a_far_position_within_the_limit_is_evaluated(engine):
    ev = engine.evaluate("barrett", "phone", (MAX_POSITION * 0.99, 0.0, 0.0), GRASP["quaternion"])
    assert ev.status == "ok" and not ev.patches  # far from the handset: no contact


def test_frame_ids():
    assert validate.frame_id("object") == "object"
    _refused(lambda: validate.frame_id(""), "frame_id", "empty")
    _refused(lambda: validate.frame_id("f" * (MAX_FRAME_ID_LENGTH + 1)), "frame_id", "characters")
    assert validate.frame_id("", allow_empty=True) == ""


# ------------------------------------------------------------------------------ YAML
def _bomb(levels=8, width=9):
    """A billion-laughs document: each line repeats the previous one `width` times."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


def test_alias_bomb_is_refused_while_composed():
    with pytest.raises(YamlLimitError, match="aliases expanded"):
        parse_yaml(_bomb())


def test_many_aliases_are_refused():
    text = "a: &a 1\nb: [" + ", ".join(["*a"] * 500) + "]\n"
    with pytest.raises(YamlLimitError, match="aliases"):
        parse_yaml(text)


def test_deep_nesting_is_refused():
    with pytest.raises(YamlLimitError, match="nested deeper"):
        parse_yaml("[" * 5000 + "]" * 5000)


def test_ordinary_aliases_still_work():
    assert parse_yaml("base: &b {mu: 0.5}\nother: *b\n") == {
        "base": {"mu": 0.5},
        "other": {"mu": 0.5},
    }


def test_an_oversized_file_is_refused_unread(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("a: 1\n" + "#" * (MAX_MODEL_FILE_BYTES + 10) + "\n")
    with pytest.raises(YamlLimitError, match="bytes"):
        load_yaml(big)


def test_numbers_with_an_exponent_are_floats_as_in_yaml_1_2():
    """PyYAML (YAML 1.1) reads 3e-5 and 1.2e3 as strings, and an object file with `mass: 3e-5`
    was refused as "'3e-05' is not a number"; the model files' reader takes them as floats."""
    data = parse_yaml("a: 3e-5\nb: 1.2e3\nc: -1E-2\nd: .5e1\ne: 2\nf: 1.0e+3\ng: e5\nh: 1e")
    assert {k: data[k] for k in "abcdef"} == {
        "a": 3e-5,
        "b": 1200.0,
        "c": -0.01,
        "d": 5.0,
        "e": 2,
        "f": 1000.0,
    }
    assert isinstance(data["e"], int) and data["g"] == "e5" and data["h"] == "1e"
    assert parse_yaml("a: ._e3\nb: 1_0e2") == {"a": "._e3", "b": 1000.0}  # no float of "._e3"


def test_every_shipped_yaml_is_within_the_limits():
    files = list((REPO / "config").glob("*.yaml"))
    files += list((REPO / "src" / "hand_description").glob("*/*/*.yaml"))
    assert len(files) >= 6
    for f in files:
        assert load_yaml(f) is not None


def _mini_hand(tmp_path, profile_extra="", geometry='<box size="0.01 0.01 0.04"/>'):
    urdf = tmp_path / "mini.urdf"
    urdf.write_text(
        '<?xml version="1.0"?>\n<robot name="mini">\n'
        '  <link name="base"><collision><geometry><box size="0.1 0.1 0.02"/></geometry>'
        "</collision></link>\n"
        f'  <link name="finger"><collision><geometry>{geometry}</geometry></collision></link>\n'
        '  <joint name="slide" type="prismatic"><parent link="base"/><child link="finger"/>\n'
        '    <origin xyz="0 0.04 0.02"/><axis xyz="0 -1 0"/>\n'
        '    <limit lower="0" upper="0.03" effort="1" velocity="1"/></joint>\n</robot>\n'
    )
    prof = tmp_path / "grasp_profile.yaml"
    prof.write_text(
        "id: mini\nbase_link: base\nfingers:\n  - name: jaw\n    joints: [slide]\n"
        "    closing_joint: slide\nmaterials: {base: metal, finger: rubber}\n" + profile_extra
    )
    return urdf, prof


def test_alias_bomb_in_a_grasp_profile(tmp_path):
    urdf, prof = _mini_hand(tmp_path, profile_extra=_bomb())
    msg = _refused(lambda: load_hand(urdf, prof), str(prof), "alias")
    assert "lol" not in msg


def test_alias_bomb_in_an_object_yaml(tmp_path):
    trimesh.creation.box((0.05, 0.05, 0.05)).export(tmp_path / "thing.stl")
    y = tmp_path / "thing.yaml"
    y.write_text("mesh: thing.stl\nmaterial: wood\nmass: 1.0\n" + _bomb().replace("a0:", "x0:"))
    _refused(lambda: load_object(y), str(y), "alias")


def test_alias_bomb_in_a_friction_table_and_examples(tmp_path):
    table = tmp_path / "materials.yaml"
    table.write_text(MATERIALS.read_text() + _bomb())
    _refused(lambda: load_friction_table(table), str(table), "alias")
    examples = tmp_path / "examples.yaml"
    examples.write_text(_bomb())
    _refused(lambda: load_examples(examples), str(examples), "alias")


def test_a_repeated_key_in_the_friction_table_is_still_refused(tmp_path):
    table = tmp_path / "materials.yaml"
    table.write_text("static_friction:\n  wood: {wood: 0.5}\n  wood: {wood: 0.4}\n")
    _refused(lambda: load_friction_table(table), "repeated")


def test_an_oversized_urdf_is_refused(tmp_path):
    urdf, prof = _mini_hand(tmp_path)
    urdf.write_text(urdf.read_text() + "<!--" + "x" * MAX_MODEL_FILE_BYTES + "-->\n")
    _refused(lambda: load_hand(urdf, prof), str(urdf), "bytes")


# ------------------------------------------------------------------------------ confinement
def _box(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box((0.05, 0.05, 0.05)).export(path)
    return path


def _object_in_root(root, mesh):
    d = root / "objects" / "thing"
    d.mkdir(parents=True)
    y = d / "thing.yaml"
    y.write_text(f"mesh: {mesh}\nmaterial: wood\ndensity: 700\n")
    return y


def test_object_mesh_escaping_its_root_is_refused(tmp_path, monkeypatch):
    outside = _box(tmp_path / "outside" / "box.stl")
    root = tmp_path / "root"
    for mesh in ("../../../outside/box.stl", str(outside)):
        y = _object_in_root(root, mesh)
        monkeypatch.setenv(registry.MODEL_PATH_ENV, str(root))
        msg = _refused(
            lambda y=y: load_object(y),
            str(y),
            "outside the model root",
            locations.EXTERNAL_MESHES_ENV,
        )
        assert str(root.resolve()) in msg
        monkeypatch.setenv(locations.EXTERNAL_MESHES_ENV, "1")  # allowed: loads
        assert load_object(y).volume == pytest.approx(0.05**3)
        monkeypatch.delenv(locations.EXTERNAL_MESHES_ENV)
        y.unlink()
        y.parent.rmdir()


def test_a_mesh_elsewhere_in_its_own_root_is_accepted(tmp_path, monkeypatch):
    root = tmp_path / "root"
    _box(root / "meshes" / "box.stl")
    _object_in_root(root, "../../meshes/box.stl")
    monkeypatch.setenv(registry.MODEL_PATH_ENV, str(root))
    assert registry.load_object_by_id("thing", MATERIALS).volume == pytest.approx(0.05**3)


def test_a_symlink_out_of_the_root_is_refused(tmp_path, monkeypatch):
    outside = _box(tmp_path / "outside" / "box.stl")
    root = tmp_path / "root"
    y = _object_in_root(root, "box.stl")
    os.symlink(outside, y.parent / "box.stl")
    monkeypatch.setenv(registry.MODEL_PATH_ENV, str(root))
    _refused(lambda: load_object(y), "outside the model root")


def test_a_model_file_outside_every_root_is_confined_to_its_directory(tmp_path):
    _box(tmp_path / "box.stl")
    d = tmp_path / "model"
    d.mkdir()
    (d / "thing.yaml").write_text("mesh: ../box.stl\nmaterial: wood\ndensity: 700\n")
    _refused(lambda: load_object(d / "thing.yaml"), "outside the model root")


@pytest.mark.parametrize("form", ["file://{p}", "{p}", "../outside/finger.stl"])
def test_hand_mesh_escaping_its_root_is_refused(tmp_path, form):
    outside = tmp_path / "outside" / "finger.stl"
    outside.parent.mkdir()
    trimesh.creation.box((0.01, 0.01, 0.04)).export(outside)
    hand_dir = tmp_path / "hand"
    hand_dir.mkdir()
    urdf, prof = _mini_hand(hand_dir, geometry=f'<mesh filename="{form.format(p=outside)}"/>')
    _refused(lambda: load_hand(urdf, prof), str(urdf), "outside the model root")


def test_shipped_models_are_inside_their_root(engine):
    ev = engine.evaluate("barrett", "phone", **GRASP, joints={"spread": 0.0})
    assert ev.status == "ok" and np.isfinite(ev.quality.epsilon)
