"""The model registry: ids, search roots, safety of ids, caching."""

import os
from pathlib import Path

import pytest
import trimesh

from grasp_quality.errors import GraspInputError
from grasp_quality.model import locations, registry

REPO = Path(__file__).resolve().parents[2]
SOURCE_ROOT = REPO / "src" / "hand_description"


@pytest.fixture(autouse=True)
def clean_env(monkeypatch):
    monkeypatch.delenv(registry.MODEL_PATH_ENV, raising=False)
    monkeypatch.delenv(registry.MATERIALS_ENV, raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)


def _user_object(root: Path, oid: str, material="wood", size=0.05):
    d = root / "objects" / oid
    d.mkdir(parents=True)
    trimesh.creation.box((size, size, size)).export(d / f"{oid}.stl")
    (d / f"{oid}.yaml").write_text(
        f"id: {oid}\nmesh: {oid}.stl\nmaterial: {material}\ndensity: 700\n"
    )
    return d / f"{oid}.yaml"


def test_source_tree_is_a_root():
    assert locations.SOURCE_MODEL_ROOT == SOURCE_ROOT
    assert SOURCE_ROOT in registry.model_roots()


def test_phone_is_listed():
    assert "phone" in registry.object_ids()
    assert registry.object_path("phone") == SOURCE_ROOT / "objects" / "phone" / "phone.yaml"


@pytest.mark.parametrize("hid", ["barrett", "dlr"])
def test_shipped_hands_are_listed(hid):
    d = SOURCE_ROOT / "hands" / hid
    assert hid in registry.hand_ids()
    urdf, profile = registry.hand_paths(hid)
    assert urdf == d / f"{hid}.urdf" and profile == d / "grasp_profile.yaml"
    hand = registry.load_hand_by_id(hid)
    assert hand.id == hid
    assert registry.load_hand_by_id(hid) is hand  # cached


def test_load_object_by_id_is_cached():
    a = registry.load_object_by_id("phone")
    assert a.id == "phone" and a.material == "plastic"
    assert registry.load_object_by_id("phone") is a


def test_unknown_ids_list_the_known_ids():
    with pytest.raises(GraspInputError) as e:
        registry.object_path("teapot")
    msg = str(e.value)
    assert "teapot" in msg and "phone" in msg and registry.MODEL_PATH_ENV in msg
    with pytest.raises(GraspInputError) as e:
        registry.hand_paths("robotiq")
    assert "robotiq" in str(e.value) and "known hands" in str(e.value)
    for hid in registry.hand_ids():
        assert hid in str(e.value)


@pytest.mark.parametrize(
    "bad",
    [
        "../etc/passwd",
        "/etc/passwd",
        "phone/../phone",
        "phone.yaml",
        "",
        " phone",
        "phone\n",
        "..",
        ".",
        "a b",
        None,
        3,
        ["phone"],
    ],
)
def test_ids_that_are_not_ids_are_rejected(bad):
    for f in (
        registry.object_path,
        registry.load_object_by_id,
        registry.hand_paths,
        registry.load_hand_by_id,
    ):
        with pytest.raises(GraspInputError) as e:
            f(bad)
        assert "phone" in str(e.value) or "hand" in str(e.value)


def test_a_directory_without_the_model_files_is_not_an_id(tmp_path, monkeypatch):
    (tmp_path / "objects" / "empty").mkdir(parents=True)
    (tmp_path / "hands" / "half").mkdir(parents=True)
    (tmp_path / "hands" / "half" / "half.urdf").write_text("<robot name='half'/>")
    monkeypatch.setenv(registry.MODEL_PATH_ENV, str(tmp_path))
    assert "empty" not in registry.object_ids()
    assert "half" not in registry.hand_ids()


def test_model_path_adds_a_user_object(tmp_path, monkeypatch):
    _user_object(tmp_path / "mine", "block")
    monkeypatch.setenv(
        registry.MODEL_PATH_ENV,
        os.pathsep.join([str(tmp_path / "missing"), str(tmp_path / "mine")]),
    )
    assert {"block", "phone"} <= set(registry.object_ids())
    obj = registry.load_object_by_id("block")
    assert obj.material == "wood"
    assert obj.mass == pytest.approx(700 * 0.05**3)
    assert obj.source == tmp_path / "mine" / "objects" / "block" / "block.yaml"
    monkeypatch.delenv(registry.MODEL_PATH_ENV)
    assert "block" not in registry.object_ids()


def test_user_root_overrides_a_shipped_id(tmp_path, monkeypatch):
    _user_object(tmp_path, "phone", material="stone")
    monkeypatch.setenv(registry.MODEL_PATH_ENV, str(tmp_path))
    assert registry.object_ids().count("phone") == 1
    assert registry.load_object_by_id("phone").material == "stone"
    monkeypatch.delenv(registry.MODEL_PATH_ENV)
    assert registry.load_object_by_id("phone").material == "plastic"


def test_ament_prefix_share_is_a_root(tmp_path, monkeypatch):
    _user_object(tmp_path / "share" / "hand_description", "crate")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    assert "crate" in registry.object_ids()
    roots = registry.model_roots()
    assert roots.index(tmp_path / "share" / "hand_description") < roots.index(SOURCE_ROOT)


def test_a_root_named_twice_or_through_a_symlink_is_searched_once(tmp_path, monkeypatch):
    """model_roots drops a root named again (another spelling, a symlink to it), keeps the first
    spelling and its order, and leaves out what is not a directory (a file, a missing path)."""
    root = tmp_path / "models"
    _user_object(root, "crate")
    (tmp_path / "link").symlink_to(root, target_is_directory=True)
    (tmp_path / "file").write_text("not a root")
    spellings = [root, tmp_path / "link", tmp_path / "models" / ".." / "models", tmp_path / "file"]
    spellings.append(tmp_path / "missing")
    monkeypatch.setenv(registry.MODEL_PATH_ENV, os.pathsep.join(str(p) for p in spellings))
    roots = registry.model_roots()
    assert roots[0] == root and roots.count(root) == 1
    assert not {tmp_path / "link", tmp_path / "file", tmp_path / "missing"} & set(roots)
    assert len(roots) == len({r.resolve() for r in roots})  # no directory twice
    assert "crate" in registry.object_ids()


def test_user_object_with_unknown_material_is_rejected(tmp_path, monkeypatch):
    _user_object(tmp_path, "odd", material="unobtainium")
    monkeypatch.setenv(registry.MODEL_PATH_ENV, str(tmp_path))
    with pytest.raises(GraspInputError, match="odd.yaml.*unobtainium"):
        registry.load_object_by_id("odd")


def test_object_id_must_match_its_directory(tmp_path, monkeypatch):
    p = _user_object(tmp_path, "here")
    p.write_text(p.read_text().replace("id: here", "id: there"))
    monkeypatch.setenv(registry.MODEL_PATH_ENV, str(tmp_path))
    with pytest.raises(GraspInputError, match="there.*here"):
        registry.load_object_by_id("here")


def test_materials_path(tmp_path, monkeypatch):
    assert registry.materials_path() == REPO / "config" / "materials.yaml"
    share = tmp_path / "share" / "grasp_quality_node" / "config"
    share.mkdir(parents=True)
    (share / "materials.yaml").write_text("static_friction:\n  a: {a: 1}\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    assert registry.materials_path() == share / "materials.yaml"
    mine = tmp_path / "mine.yaml"
    mine.write_text("static_friction:\n  b: {b: 1}\n")
    monkeypatch.setenv(registry.MATERIALS_ENV, str(mine))
    assert registry.materials_path() == mine
    monkeypatch.setenv(registry.MATERIALS_ENV, str(tmp_path / "nope.yaml"))
    with pytest.raises(GraspInputError, match="nope.yaml"):
        registry.materials_path()
