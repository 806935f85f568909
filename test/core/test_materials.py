"""The friction table: GraspIt's static coefficients, symmetric, validated."""

import dataclasses
import itertools
from pathlib import Path

import pytest

from grasp_quality.errors import GraspInputError
from grasp_quality.model.materials import FrictionTable, load_friction_table

REPO = Path(__file__).resolve().parents[2]
MATERIALS = REPO / "config" / "materials.yaml"

GRASPIT = {  # reference-models.md, upper triangle
    ("glass", "glass"): 0.2,
    ("glass", "metal"): 0.2,
    ("glass", "plastic"): 0.2,
    ("glass", "wood"): 0.3,
    ("glass", "rubber"): 1.0,
    ("glass", "stone"): 0.3,
    ("metal", "metal"): 0.2,
    ("metal", "plastic"): 0.2,
    ("metal", "wood"): 0.3,
    ("metal", "rubber"): 1.0,
    ("metal", "stone"): 0.4,
    ("plastic", "plastic"): 0.3,
    ("plastic", "wood"): 0.4,
    ("plastic", "rubber"): 1.0,
    ("plastic", "stone"): 0.4,
    ("wood", "wood"): 0.4,
    ("wood", "rubber"): 1.0,
    ("wood", "stone"): 0.6,
    ("rubber", "rubber"): 2.0,
    ("rubber", "stone"): 1.5,
    ("stone", "stone"): 0.7,
}


@pytest.fixture(scope="module")
def table() -> FrictionTable:
    return load_friction_table(MATERIALS)


def test_materials(table):
    assert set(table.materials) == {
        "frictionless",
        "glass",
        "metal",
        "plastic",
        "wood",
        "rubber",
        "stone",
    }
    assert "rubber" in table and "unobtainium" not in table


def test_graspit_numbers(table):
    for (a, b), mu in GRASPIT.items():
        assert table.mu(a, b) == mu, (a, b)


def test_symmetric(table):
    for a, b in itertools.product(table.materials, repeat=2):
        assert table.mu(a, b) == table.mu(b, a)


def test_paper_pairs(table):
    assert table.mu("rubber", "plastic") == 1.0  # large cones (Barrett pads on the handset)
    assert table.mu("metal", "plastic") == 0.2  # small cones (DLR palm on the handset)


def test_frictionless(table):
    for m in table.materials:
        assert table.mu("frictionless", m) == 0.0


def test_unknown_pair_names_both_materials(table):
    with pytest.raises(GraspInputError) as e:
        table.mu("rubber", "unobtainium")
    msg = str(e.value)
    assert "rubber" in msg and "unobtainium" in msg and str(MATERIALS) in msg
    with pytest.raises(GraspInputError, match="foam.*felt"):
        table.mu("foam", "felt")


def test_loaded_once(table):
    assert load_friction_table(MATERIALS) is table
    assert load_friction_table(str(MATERIALS)) is table


def test_default_path_is_the_installed_table(table, monkeypatch):
    monkeypatch.delenv("GRASP_QUALITY_MATERIALS", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    assert load_friction_table().mu("wood", "stone") == 0.6


def _write(tmp_path, text):
    p = tmp_path / "materials.yaml"
    p.write_text(text)
    return p


def test_edited_file_is_reloaded(tmp_path):
    p = _write(tmp_path, "static_friction:\n  a: {a: 0.5}\n")
    assert load_friction_table(p).mu("a", "a") == 0.5
    p.write_text("static_friction:\n  a: {a: 0.75}\n")
    assert load_friction_table(p).mu("a", "a") == 0.75


def test_pair_in_both_orders_must_agree(tmp_path):
    ok = _write(tmp_path, "static_friction:\n  a: {a: 1, b: 0.5}\n  b: {b: 1, a: 0.5}\n")
    assert load_friction_table(ok).mu("b", "a") == 0.5
    bad = _write(tmp_path, "static_friction:\n  a: {a: 1, b: 0.5}\n  b: {b: 1, a: 0.6}\n")
    with pytest.raises(GraspInputError, match="a / b|b / a"):
        load_friction_table(bad)


@pytest.mark.parametrize(
    "text, what",
    [
        ("static_friction:\n  a: {a: -0.1}\n", ">= 0"),
        ("static_friction:\n  a: {a: .nan}\n", ">= 0"),
        ("static_friction:\n  a: {a: lots}\n", "number"),
        ("static_friction:\n  a: {a: true}\n", "number"),
        ("static_friction:\n  a: {a: 1, b: 1}\n", "b / b"),  # incomplete table
        ("static_friction:\n  a: {a: 1, a: 2}\n", "repeated"),  # duplicate key in a row
        ("static_friction:\n  a: 0.3\n", "mapping"),
        ("static_friction: {}\n", "mapping"),
        ("friction: {a: {a: 1}}\n", "static_friction"),
        ("static_friction: [unclosed\n", "cannot read"),
    ],
)
def test_invalid_files_are_rejected_naming_the_file(tmp_path, text, what):
    p = _write(tmp_path, text)
    with pytest.raises(GraspInputError) as e:
        load_friction_table(p)
    assert str(p) in str(e.value) and what in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(GraspInputError, match="nothing.yaml"):
        load_friction_table(tmp_path / "nothing.yaml")


def test_table_is_read_only(table):
    with pytest.raises(TypeError):
        table.coefficients[("rubber", "rubber")] = 9.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        table.materials = ()
