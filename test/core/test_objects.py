"""Objects: the shipped handset mesh and the checks of load_object."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_quality.errors import GraspInputError
from grasp_quality.model.materials import load_friction_table
from grasp_quality.model.objects import GraspObject, load_object, object_from_mesh

REPO = Path(__file__).resolve().parents[2]
PHONE_DIR = REPO / "src" / "hand_description" / "objects" / "phone"
PHONE_YAML = PHONE_DIR / "phone.yaml"
MATERIALS = REPO / "config" / "materials.yaml"


@pytest.fixture(scope="module")
def phone() -> GraspObject:
    return load_object(PHONE_YAML, friction_table=load_friction_table(MATERIALS))


def _write_obj(tmp_path, mesh, **keys):
    mesh_file = tmp_path / "thing.stl"
    mesh.export(mesh_file)
    data = {"mesh": "thing.stl", "material": "wood", "mass": 1.0}
    data.update(keys)
    lines = [f"{k}: {v}" for k, v in data.items() if v is not None]
    y = tmp_path / "thing.yaml"
    y.write_text("\n".join(lines) + "\n")
    return y


# ---------------------------------------------------------------------------- the handset
def test_phone_mesh_is_closed_and_consistently_wound(phone):
    m = phone.mesh
    assert m.is_watertight
    assert m.is_winding_consistent
    assert m.is_volume
    assert m.volume > 0
    assert np.all(np.isfinite(m.vertices))


def test_phone_dimensions_match_the_published_handset(phone):
    # GraspIt's polyhedral handset: 57 x 203 x 52 mm, ~382 cm^3, 500 g. Ours (the union of the
    # three published boxes): 56.0 x 197.6 x 53.0 mm, 374.2 cm^3.
    ext = phone.mesh.extents * 1e3
    assert ext[0] == pytest.approx(57, abs=1.5)
    assert ext[1] == pytest.approx(203, abs=6.0)
    assert ext[2] == pytest.approx(52, abs=2.0)
    assert ext[1] > ext[2] > ext[0] - 5  # long along y
    assert phone.volume * 1e6 == pytest.approx(382, rel=0.03)
    assert phone.volume * 1e6 == pytest.approx(374.16, abs=0.05)


def test_phone_material_mass_density(phone):
    assert phone.id == "phone"
    assert phone.material == "plastic"
    assert phone.mass == pytest.approx(0.5)
    assert phone.density == pytest.approx(phone.mass / phone.volume)
    assert 1000 < phone.density < 1500  # kg/m^3: a solid plastic handset
    assert phone.source == PHONE_YAML


def test_phone_frame_origin_is_the_centre_of_gravity(phone):
    assert phone.center_of_mass.shape == (3,)
    np.testing.assert_allclose(phone.center_of_mass, 0.0, atol=1e-6)
    assert not phone.center_of_mass.flags.writeable


def test_phone_max_radius(phone):
    d = np.linalg.norm(phone.mesh.vertices - phone.center_of_mass, axis=1)
    assert phone.max_radius == pytest.approx(d.max())
    assert phone.max_radius == pytest.approx(0.1087, abs=5e-4)  # m


def test_phone_looks_like_a_handset(phone):
    """Ear piece (+y) and mouth piece (-y) protrude below the handle (-z) at the two ends."""
    m = phone.mesh
    pts = np.array(
        [
            [0, 0.0, 0.0],  # handle
            [0, 0.0, -0.015],  # below the handle: empty
            [0, 0.065, -0.015],  # ear piece
            [0, -0.075, -0.015],  # mouth piece
            [0, 0.0, 0.03],
        ]
    )  # above the back: empty
    assert m.contains(pts).tolist() == [True, False, True, True, False]
    assert m.vertices[:, 1].max() > 0.09 and m.vertices[:, 1].min() < -0.10


def test_phone_keeps_large_planar_faces(phone):
    """A prism of a 12-gon: 2 caps plus 12 side quads = 14 planar faces, 24 vertices, 44
    triangles; every side quad is exactly two triangles."""
    m = phone.mesh
    assert len(m.vertices) == 24 and len(m.faces) == 44
    facets = [f for f in m.facets]
    assert len(facets) == 14
    assert sorted(len(f) for f in facets)[-2:] == [10, 10]  # the two caps
    caps = [f for f in facets if len(f) == 10]
    for f in caps:
        n = m.face_normals[f]
        assert np.allclose(np.abs(n[:, 0]), 1.0)


def test_generator_reproduces_the_committed_mesh():
    script = REPO / "src" / "hand_description" / "scripts" / "make_phone.py"
    spec = importlib.util.spec_from_file_location("make_phone", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    fresh, info = mod.build_phone_mesh()
    assert fresh.is_watertight and fresh.is_winding_consistent
    assert info["volume_m3"] == pytest.approx(fresh.volume, rel=1e-12)
    committed = trimesh.load(PHONE_DIR / "phone.stl", force="mesh")
    assert committed.volume == pytest.approx(fresh.volume, rel=1e-6)
    np.testing.assert_allclose(
        np.sort(committed.vertices, axis=0), np.sort(fresh.vertices, axis=0), atol=1e-7
    )
    assert mod.main(["--check", "--out", str(PHONE_DIR / "phone.stl")]) == 0


# ---------------------------------------------------------------------------- load_object
def test_box_object_mass_from_density(tmp_path):
    y = _write_obj(tmp_path, trimesh.creation.box((0.1, 0.2, 0.3)), mass=None, density=500)
    o = load_object(y)
    assert o.id == "thing"
    assert o.mass == pytest.approx(500 * 0.006)
    np.testing.assert_allclose(o.center_of_mass, 0, atol=1e-12)
    assert o.max_radius == pytest.approx(np.linalg.norm([0.05, 0.1, 0.15]))


def test_off_centre_object_centre_of_mass(tmp_path):
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    box.apply_translation((0.3, 0, 0))
    o = load_object(_write_obj(tmp_path, box))
    np.testing.assert_allclose(o.center_of_mass, (0.3, 0, 0), atol=1e-9)
    assert o.max_radius == pytest.approx(np.sqrt(3) * 0.05)


def test_mass_and_density_must_agree(tmp_path):
    box = trimesh.creation.box((0.1, 0.1, 0.1))  # 1e-3 m^3
    assert load_object(_write_obj(tmp_path, box, mass=1.0, density=1000)).mass == 1.0
    with pytest.raises(GraspInputError, match="thing.yaml.*disagree"):
        load_object(_write_obj(tmp_path, box, mass=2.0, density=1000))


def test_scale_key_for_a_mesh_in_millimetres(tmp_path):
    y = _write_obj(tmp_path, trimesh.creation.box((100, 100, 100)), scale=0.001)
    assert load_object(y).volume == pytest.approx(1e-3)


def test_mesh_in_millimetres_without_scale_is_rejected(tmp_path):
    y = _write_obj(tmp_path, trimesh.creation.box((100, 200, 30)))
    with pytest.raises(GraspInputError, match="scale"):
        load_object(y)


def test_broken_mesh_file_error_names_the_file(tmp_path):
    (tmp_path / "thing.stl").write_bytes(b"solid oops\n this is not an stl\n")
    y = tmp_path / "thing.yaml"
    y.write_text("mesh: thing.stl\nmaterial: wood\nmass: 1\n")
    with pytest.raises(GraspInputError) as e:
        load_object(y)
    assert "thing.stl" in str(e.value) and "thing.yaml" in str(e.value)


def test_missing_mesh_file_error_names_the_file(tmp_path):
    y = tmp_path / "thing.yaml"
    y.write_text("mesh: nowhere.stl\nmaterial: wood\nmass: 1\n")
    with pytest.raises(GraspInputError, match="nowhere.stl"):
        load_object(y)


def test_open_mesh_is_rejected(tmp_path):
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    box.update_faces(np.arange(len(box.faces)) != 0)  # drop one triangle: a hole
    with pytest.raises(GraspInputError, match="thing.stl.*not watertight"):
        load_object(_write_obj(tmp_path, box))


def test_inside_out_mesh_is_rejected(tmp_path):
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    box.invert()
    with pytest.raises(GraspInputError, match="thing.stl.*inward"):
        load_object(_write_obj(tmp_path, box))


def test_inconsistent_winding_is_rejected(tmp_path):
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    faces = box.faces.copy()
    faces[0] = faces[0][::-1]
    bad = trimesh.Trimesh(box.vertices, faces, process=False)
    with pytest.raises(GraspInputError, match="thing.stl.*winding"):
        load_object(_write_obj(tmp_path, bad))


def test_nan_vertices_are_rejected(tmp_path):
    (tmp_path / "thing.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 0 nan 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    y = tmp_path / "thing.yaml"
    y.write_text("mesh: thing.obj\nmaterial: wood\nmass: 1\n")
    with pytest.raises(GraspInputError, match="thing.obj.*NaN"):
        load_object(y)


@pytest.mark.parametrize(
    "text, key",
    [
        ("material: wood\nmass: 1\n", "mesh"),
        ("mesh: thing.stl\nmass: 1\n", "material"),
        ("mesh: thing.stl\nmaterial: wood\n", "mass"),
        ("mesh: thing.stl\nmaterial: wood\nmass: -1\n", "mass"),
        ("mesh: thing.stl\nmaterial: wood\nmass: .nan\n", "mass"),
        ("mesh: thing.stl\nmaterial: wood\ndensity: abc\n", "density"),
        ("mesh: thing.stl\nmaterial: wood\nmass: 1\nid: ../x\n", "id"),
        ("mesh: thing.stl\nmaterial: wood\nmass: 1\ndensty: 3\n", "densty"),
        ("- just a list\n", "mapping"),
        ("mesh: [unclosed\n", "cannot read"),
    ],
)
def test_bad_yaml_is_rejected_naming_file_and_key(tmp_path, text, key):
    trimesh.creation.box((0.1, 0.1, 0.1)).export(tmp_path / "thing.stl")
    y = tmp_path / "thing.yaml"
    y.write_text(text)
    with pytest.raises(GraspInputError) as e:
        load_object(y)
    assert "thing.yaml" in str(e.value) and key in str(e.value)


def test_missing_yaml_file(tmp_path):
    with pytest.raises(GraspInputError, match="nothing.yaml"):
        load_object(tmp_path / "nothing.yaml")


def test_unknown_material_is_rejected_with_a_table(tmp_path):
    y = _write_obj(tmp_path, trimesh.creation.box((0.1, 0.1, 0.1)), material="unobtainium")
    assert load_object(y).material == "unobtainium"  # no table: not checked
    with pytest.raises(GraspInputError, match="thing.yaml.*unobtainium"):
        load_object(y, friction_table=load_friction_table(MATERIALS))


def _spheres(*parts):
    """Closed icospheres concatenated without a union: (radius, centre x, inward?) each."""
    meshes = []
    for radius, x, inward in parts:
        m = trimesh.creation.icosphere(subdivisions=3, radius=radius)
        m.apply_translation([x, 0.0, 0.0])
        if inward:
            m.invert()
        meshes.append(m)
    return trimesh.util.concatenate(meshes)


@pytest.mark.parametrize(
    "parts, match",
    [
        (((0.02, 0.0, False), (0.012, 0.015, False)), "body 1 of 2 overlaps another"),
        (((0.02, 0.0, False), (0.01, 0.0, False)), "body 2 of 2 overlaps another"),
        # equal icospheres 20 mm apart share vertices: one "body" to trimesh's body_count
        (((0.02, 0.0, False), (0.02, 0.02, False)), "body 1 of 2 overlaps another"),
    ],
)
def test_overlapping_closed_bodies_are_refused(parts, match):
    """Two closed surfaces concatenated, not joined: the volume and centre of mass would count
    the overlap twice (a sphere in a sphere: 1.13 x the volume), so refused with the repair."""
    from grasp_quality.model.objects import object_from_mesh

    m = _spheres(*parts)
    with pytest.raises(GraspInputError, match=match + r".*boolean union"):
        object_from_mesh("two", m.vertices, m.faces, "wood", 0.1)


def test_disjoint_bodies_and_a_cavity_are_one_rigid_object():
    """Bodies apart (one object in pieces) sum their volumes; an inward-wound inner shell is a
    cavity and subtracts."""
    from grasp_quality.model.objects import object_from_mesh

    apart = _spheres((0.02, 0.0, False), (0.01, 0.05, False))
    hollow = _spheres((0.02, 0.0, False), (0.01, 0.0, True))
    one, inner = (trimesh.creation.icosphere(subdivisions=3, radius=r).volume for r in (0.02, 0.01))
    a = object_from_mesh("apart", apart.vertices, apart.faces, "wood", 0.1)
    h = object_from_mesh("hollow", hollow.vertices, hollow.faces, "wood", 0.1)
    assert a.mesh.volume == pytest.approx(one + inner, rel=1e-9)
    assert h.mesh.volume == pytest.approx(one - inner, rel=1e-9)


def _boxes(*parts):
    """Closed boxes concatenated without a union: (extents, centre) each."""
    meshes = []
    for extents, centre in parts:
        b = trimesh.creation.box(extents)
        b.apply_translation(centre)
        meshes.append(b)
    return trimesh.util.concatenate(meshes)


def test_bodies_touching_face_to_face_and_a_ball_in_a_cavity_are_accepted():
    """A box standing on a plate (touching faces, no shared vertices) is one object; so is a
    rattle (a shell, its inward cavity, a ball inside the cavity)."""
    from grasp_quality.model.objects import object_from_mesh

    stacked = _boxes(((0.06, 0.06, 0.02), (0, 0, 0)), ((0.02, 0.02, 0.02), (0, 0, 0.02)))
    o = object_from_mesh("stacked", stacked.vertices, stacked.faces, "wood", 0.1)
    assert o.mesh.volume == pytest.approx(0.06 * 0.06 * 0.02 + 0.02**3, rel=1e-9)
    rattle = _spheres((0.02, 0.0, False), (0.015, 0.0, True), (0.005, 0.0, False))
    r = object_from_mesh("rattle", rattle.vertices, rattle.faces, "wood", 0.1)
    vol = [
        trimesh.creation.icosphere(subdivisions=3, radius=x).volume for x in (0.02, 0.015, 0.005)
    ]
    assert r.mesh.volume == pytest.approx(vol[0] - vol[1] + vol[2], rel=1e-9)


def test_crossing_bars_are_refused():
    """Two bars crossing like a plus sign: no corner of either lies inside the other, but their
    surfaces do (sampled), and the volume would be 5 % too large."""
    from grasp_quality.model.objects import object_from_mesh

    cross = _boxes(((0.1, 0.01, 0.01), (0, 0, 0)), ((0.01, 0.1, 0.01), (0, 0, 0)))
    with pytest.raises(GraspInputError, match="overlaps another closed body"):
        object_from_mesh("cross", cross.vertices, cross.faces, "wood", 0.1)


def test_a_stray_speck_of_a_scan_is_refused():
    """A 35 mm sphere and a 0.5 mm speck 25 cm away: accepted, the speck set the torque radius
    r to 0.25 m and cut every epsilon by 82 %. A small part that meets the rest (its box does)
    is part of the object."""
    from grasp_quality.model.objects import object_from_mesh

    speck = _spheres((0.035, 0.0, False), (0.0005, 0.25, False))
    with pytest.raises(GraspInputError, match=r"body 2 of 2 is .* % of the largest .* stray"):
        object_from_mesh("speck", speck.vertices, speck.faces, "wood", 0.1)
    pin = _boxes(((0.06, 0.06, 0.02), (0, 0, 0)), ((0.002, 0.002, 0.002), (0, 0, 0.011)))
    o = object_from_mesh("pin", pin.vertices, pin.faces, "wood", 0.1)
    assert o.mesh.volume == pytest.approx(0.06 * 0.06 * 0.02 + 0.002**3, rel=1e-9)


def test_a_part_wound_inside_out_is_no_cavity():
    """A second part wound inward beside the first (a mirrored CAD part): it lies in no other
    body, so it is no cavity; counted as one it gave a centre of mass outside the object."""
    from grasp_quality.model.objects import object_from_mesh

    handle = trimesh.creation.box((0.03, 0.15, 0.03))  # larger: the net volume stays > 0
    part = trimesh.creation.box((0.05, 0.05, 0.03))
    part.apply_translation([0, 0.11, 0])
    part.invert()
    m = trimesh.util.concatenate([handle, part])
    with pytest.raises(GraspInputError, match="body 2 of 2 is wound inward .* no cavity"):
        object_from_mesh("mirrored", m.vertices, m.faces, "wood", 0.1)


def test_a_mesh_file_of_too_many_triangles_is_refused(tmp_path, monkeypatch):
    from grasp_quality.model import objects

    monkeypatch.setattr(objects, "MAX_OBJECT_FILE_TRIANGLES", 1000)
    y = _write_obj(tmp_path, trimesh.creation.icosphere(subdivisions=3, radius=0.02))  # 1,280
    with pytest.raises(GraspInputError, match="has 1280 triangles, more than 1000: decimate"):
        load_object(y)
    monkeypatch.setattr(objects, "MAX_OBJECT_FILE_TRIANGLES", 1280)
    assert len(load_object(y).mesh.faces) == 1280


def test_a_mesh_closed_but_with_a_triangle_twice_gets_the_repair_that_applies(tmp_path):
    """No hole, but an edge shared by three triangles (a face listed twice): not fill_holes."""
    box = trimesh.creation.box((0.02, 0.02, 0.02))
    doubled = trimesh.Trimesh(box.vertices, np.vstack([box.faces, box.faces[:1]]), process=False)
    y = _write_obj(tmp_path, doubled)
    with pytest.raises(GraspInputError) as e:
        load_object(y)
    msg = str(e.value)
    assert "0 boundary edge(s)" in msg and "shared by three or more" in msg, msg
    assert "unique_faces" in msg and "fill_holes" not in msg, msg


def test_a_density_no_material_has_is_refused_as_a_unit_error(tmp_path):
    """An 8 mm part exported in millimetres is an 8 m cube, under the 10 m refusal: its mass
    of 4 g made it 8e-6 kg/m^3. A mass in grams on a mesh in metres is 1,000 times too dense.
    Both are refused, naming the density and the likely unit; a hollow box of cardboard
    (a closed carton, 3 kg/m^3 over its volume) and a tungsten block are objects."""
    part = trimesh.creation.box((8.0, 8.0, 8.0))
    with pytest.raises(GraspInputError, match=r"density of 7\.81e-06 kg/m\^3.*millimetres"):
        load_object(_write_obj(tmp_path, part, mass=0.004))
    cube = trimesh.creation.box((0.05, 0.05, 0.05))
    with pytest.raises(GraspInputError, match=r"denser than any material.*kilograms"):
        object_from_mesh("cube", cube.vertices, cube.faces, "wood", 200.0)  # 200 g
    carton = trimesh.creation.box((0.4, 0.3, 0.3))
    assert load_object(_write_obj(tmp_path, carton, mass=0.11)).density == pytest.approx(3.06, 0.01)
    block = object_from_mesh("w", cube.vertices, cube.faces, "wood", 19300 * 0.05**3)
    assert block.density == pytest.approx(19300)


def test_an_object_scaled_twice_is_refused(tmp_path):
    """A 7 cm part whose file declares millimetres, given scale: 0.001 as well, came out 70 um
    across (density 4.8e11 kg/m^3); a 2 mm bead is still an object."""
    y = _write_obj(tmp_path, trimesh.creation.box((0.05, 0.06, 0.07)), scale=0.001)
    with pytest.raises(GraspInputError, match=r"0\.07 mm across, less than 1 mm.*scale"):
        load_object(y)
    bead = trimesh.creation.icosphere(subdivisions=2, radius=0.001)
    y = _write_obj(tmp_path, bead, mass=3e-5)  # steel
    assert load_object(y).mesh.extents.max() == pytest.approx(0.002, rel=0.01)
