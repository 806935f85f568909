"""Objects registered at runtime: checked like object files, held in the model registry (bounded,
oldest dropped), found by the Engine like installed ones; installed ids refused."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from grasp_quality.defaults import MAX_REGISTERED_OBJECTS
from grasp_quality.engine import Engine
from grasp_quality.errors import GraspInputError
from grasp_quality.model import registry
from grasp_quality.model.objects import object_from_mesh, primitive_mesh
from grasp_quality.status import Status


@pytest.fixture(autouse=True)
def _clean_registry():
    yield
    for oid in registry.registered_object_ids():
        registry.unregister_object(oid)


def box(oid="block_rt", extents=(0.05, 0.05, 0.05), **kw):
    m = trimesh.creation.box(extents=extents)
    return object_from_mesh(oid, m.vertices, m.faces, kw.pop("material", "plastic"), 0.2, **kw)


def test_a_registered_mesh_is_checked_like_a_file_and_measured():
    obj = box()
    assert obj.volume == pytest.approx(0.05**3) and obj.density == pytest.approx(0.2 / 0.05**3)
    np.testing.assert_allclose(obj.center_of_mass, 0.0, atol=1e-12)
    assert obj.max_radius == pytest.approx(np.sqrt(3) * 0.025)


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda v, f: (v, f[:-1]), "not watertight"),
        (lambda v, f: (np.where(np.arange(len(v))[:, None] == 0, np.nan, v), f), "NaN"),
        (lambda v, f: (v, f[:, ::-1]), "outward winding"),
        (lambda v, f: (v * 1000, f), "across"),
        (lambda v, f: (v, f + len(v)), "names vertex"),
        (lambda v, f: (v, f[:0]), "no triangles"),
    ],
)
def test_bad_meshes_are_refused_naming_the_problem(change, words):
    m = trimesh.creation.box(extents=(0.05, 0.05, 0.05))
    v, f = change(np.asarray(m.vertices), np.asarray(m.faces))
    with pytest.raises(GraspInputError, match=words):
        object_from_mesh("bad_rt", v, f, "plastic", 0.2)


def test_size_material_mass_and_id_are_checked():
    m = trimesh.creation.icosphere(subdivisions=3, radius=0.03)
    with pytest.raises(GraspInputError, match="more than 100"):
        object_from_mesh("big_rt", m.vertices, m.faces, "plastic", 0.2, max_triangles=100)
    with pytest.raises(GraspInputError, match="unknown material"):
        box(material="unobtainium", friction_table=Engine().friction)
    with pytest.raises(GraspInputError, match="mass"):
        object_from_mesh("m_rt", m.vertices, m.faces, "plastic", -1.0)
    with pytest.raises(GraspInputError, match="id"):
        box(oid="../etc")


@pytest.mark.parametrize(
    "kind, dims, volume",
    [
        ("box", (0.02, 0.03, 0.04), 0.02 * 0.03 * 0.04),
        ("sphere", (0.03,), 4 / 3 * np.pi * 0.03**3),
        ("cylinder", (0.1, 0.02), np.pi * 0.02**2 * 0.1),
    ],
)
def test_primitives_are_closed_meshes_of_their_volume(kind, dims, volume):
    v, f = primitive_mesh(kind, dims)
    obj = object_from_mesh(f"{kind}_rt", v, f, "plastic", 0.1)
    assert obj.volume == pytest.approx(volume, rel=0.02)  # faceted sphere and cylinder


def test_bad_primitives_are_refused():
    with pytest.raises(GraspInputError, match="one of box"):
        primitive_mesh("cone", (1, 1))
    with pytest.raises(GraspInputError, match="positive"):
        primitive_mesh("box", (0.1, 0.0, 0.1))
    with pytest.raises(GraspInputError, match="3 positive"):
        primitive_mesh("box", (0.1,))


def test_the_engine_evaluates_a_registered_object_like_an_installed_one():
    registry.register_object(box("cube_rt", (0.056, 0.1, 0.03)))
    engine = Engine()
    hand, obj = engine.load("barrett", "cube_rt")
    assert obj.id == "cube_rt"
    # the paper's palm-on-the-side pose, on a box as wide as the handset
    ev = engine.evaluate("barrett", "cube_rt", (0.02805, 0, 0), (0.5, -0.5, -0.5, 0.5), {})
    assert ev.status == Status.OK and ev.patches  # contacts on the registered mesh


def test_installed_ids_are_refused_and_the_oldest_registration_dropped():
    with pytest.raises(GraspInputError, match="installed object"):
        registry.register_object(box("phone"))
    dropped = []
    for i in range(MAX_REGISTERED_OBJECTS + 2):
        dropped += registry.register_object(box(f"b{i}_rt"))
    assert dropped == ["b0_rt", "b1_rt"]
    assert len(registry.registered_object_ids()) == MAX_REGISTERED_OBJECTS
    with pytest.raises(GraspInputError, match="unknown object"):
        Engine().load("barrett", "b0_rt")
    # registering an id again replaces it and makes it the newest
    registry.register_object(box("b2_rt", (0.04, 0.04, 0.04)))
    assert registry.registered_object_ids()[-1] == "b2_rt"
    assert registry.load_object_by_id("b2_rt").volume == pytest.approx(0.04**3)


def test_an_unknown_id_lists_the_registered_objects_too():
    """A misspelt runtime id: the error names the registered ids (not only the installed ones
    and the model roots), and says so when none are registered."""
    with pytest.raises(GraspInputError, match=r"none registered \(register_object\)") as exc:
        Engine().load("barrett", "lblock_rt")
    assert str(exc.value).startswith("unknown object id 'lblock_rt'")
    registry.register_object(box("lblock_rt"))
    registry.register_object(box("cube_rt"))
    with pytest.raises(GraspInputError, match="registered at runtime: lblock_rt, cube_rt") as exc:
        Engine().load("barrett", "lblok_rt")
    assert str(exc.value).startswith("unknown object id 'lblok_rt'; known objects: ")
