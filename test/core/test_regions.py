"""Contact regions independent of the tessellation (contact/regions.py): the same physical
grasp on the same shape meshed from a few hundred to 20,000+ triangles gives the same contact
types, the same force-closure verdict and epsilon within 5 %, with a small bounded number of
vertices per region. Shapes from trimesh.creation, written as object files into tmp_path and
evaluated through the Engine (real meshes, real FCL, real Qhull)."""

import itertools
import math
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_quality.contact.patches import find_patches
from grasp_quality.contact.regions import simplify_polygon
from grasp_quality.defaults import DEFAULT_SMOOTH_ANGLE, MAX_REGION_VERTICES
from grasp_quality.engine import OK, Engine
from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.features import curvature_along, mesh_features, smooth_surface
from grasp_quality.model import registry
from grasp_quality.model.objects import load_object, object_from_mesh

USER_MODELS = Path(__file__).resolve().parents[1] / "data" / "models"

#: shapes: id -> mesh (metres). Spheres of 20 mm (jaw) and 35 mm (Barrett) radius, upright
#: cylinders and a mug-like annulus of 20 mm outer radius, a box subdivided 0-6 times.
SPHERE_MESHES = {
    **{f"ico{s}": ("icosphere", s) for s in (2, 3, 4, 5)},  # 320, 1280, 5120, 20480 triangles
    "uv": ("uv_sphere", 90),  # 31,680 triangles
    "split": ("split", 3),  # 1,880: ico3 with 300 edges split in place (the same polyhedron)
    "jitter": ("jitter", 4),  # 5,120: ico4, vertices moved by up to 0.05 % of the radius
}
CYLINDER_SECTIONS = (32, 256, 1024, 8000)  # 128 .. 32,000 triangles
ANNULUS_SECTIONS = (32, 128, 1024, 5000)  # 256 .. 40,000 triangles
BOX_SUBDIVISIONS = (0, 2, 4, 6)  # 12 .. 49,152 triangles
CAPSULE_COUNTS = (8, 16, 32, 64, 128)  # 128 .. 32,256 triangles
ROUNDED_BOX_COUNTS = (16, 24, 48, 96)  # 1,020 .. 36,000 triangles


def _split_edges(mesh, count, seed=0):
    """`mesh` with `count` random edges split at their midpoints (not moved on to the surface):
    the same polyhedron, irregularly triangulated (T-junction free: both faces split)."""
    rng = np.random.default_rng(seed)
    V = [tuple(v) for v in mesh.vertices]
    F = [list(f) for f in mesh.faces]
    for _ in range(count):
        fi = int(rng.integers(len(F)))
        a, b, c = F[fi]
        nb = next(j for j, f in enumerate(F) if j != fi and a in f and b in f)
        k = len(V)
        V.append(tuple((np.array(V[a]) + np.array(V[b])) / 2))
        d = next(x for x in F[nb] if x not in (a, b))
        F[fi] = [a, k, c]
        F.append([k, b, c])
        F[nb] = [b, k, d]
        F.append([k, a, d])
    out = trimesh.Trimesh(np.array(V), np.array(F), process=False)
    assert out.is_watertight and out.is_winding_consistent
    return out


def _sphere(kind, n, radius):
    if kind == "icosphere":
        return trimesh.creation.icosphere(subdivisions=n, radius=radius)
    if kind == "split":
        return _split_edges(trimesh.creation.icosphere(subdivisions=n, radius=radius), 300)
    if kind == "jitter":
        m = trimesh.creation.icosphere(subdivisions=n, radius=radius)
        move = np.random.default_rng(1).uniform(-5e-4, 5e-4, m.vertices.shape) * radius
        return trimesh.Trimesh(m.vertices + move, m.faces, process=False)
    # built at unit radius then scaled: trimesh merges a small UV sphere's pole vertices
    # into an open mesh
    m = trimesh.creation.uv_sphere(radius=1.0, count=[n, n])
    m.apply_scale(radius)
    assert m.is_watertight
    return m


def _capsule(count):
    """A capsule of 20 mm radius with a 60 mm straight side, its axis along x. Its caps join the
    side smoothly, so the whole surface is one smooth region, and trimesh meshes the side with
    triangles that run its whole length (corner normals shared with the caps)."""
    m = trimesh.creation.capsule(height=3.0, radius=1.0, count=[count, count])
    m.apply_scale(0.02)
    m.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))
    assert m.is_watertight
    return m


def _rounded_box(count):
    """A 26 x 50 x 50 mm box with 5 mm fillets (the hull of UV spheres at its corners): flat
    faces of 16 x 40 mm joined to their fillets tangentially, one smooth region."""
    # at unit radius, then scaled: trimesh merges a small UV sphere's pole rings
    sphere = 0.005 * trimesh.creation.uv_sphere(radius=1.0, count=[count, count]).vertices
    half = np.array([0.013, 0.025, 0.025]) - 0.005
    corners = [np.array(c) * half for c in itertools.product((-1, 1), repeat=3)]
    return trimesh.convex.convex_hull(np.vstack([sphere + c for c in corners]))


def _box(k):
    b = trimesh.creation.box((0.03, 0.04, 0.05))
    for _ in range(k):
        b = b.subdivide()
    return b


@pytest.fixture(scope="module")
def engine(tmp_path_factory):
    root = tmp_path_factory.mktemp("region_models")
    meshes = {}
    for name, (kind, n) in SPHERE_MESHES.items():
        meshes[f"s20_{name}"] = _sphere(kind, n, 0.02)
        meshes[f"s35_{name}"] = _sphere(kind, n, 0.035)
    for s in CYLINDER_SECTIONS:
        meshes[f"cyl{s}"] = trimesh.creation.cylinder(radius=0.02, height=0.05, sections=s)
    for s in ANNULUS_SECTIONS:
        meshes[f"mug{s}"] = trimesh.creation.annulus(
            r_min=0.015, r_max=0.02, height=0.05, sections=s
        )
    for k in BOX_SUBDIVISIONS:
        meshes[f"box{k}"] = _box(k)
    for c in CAPSULE_COUNTS:
        meshes[f"cap{c}"] = _capsule(c)
    for c in ROUNDED_BOX_COUNTS:
        meshes[f"rbox{c}"] = _rounded_box(c)
    for name, mesh in meshes.items():
        d = root / "objects" / name
        d.mkdir(parents=True)
        mesh.export(d / f"{name}.stl")
        (d / f"{name}.yaml").write_text(f"mesh: {name}.stl\nmaterial: wood\nmass: 0.1\n")
    mp = pytest.MonkeyPatch()
    mp.setenv("GRASP_QUALITY_MODEL_PATH", os.pathsep.join([str(USER_MODELS), str(root)]))
    registry.clear_caches()
    yield Engine()
    mp.undo()
    registry.clear_caches()


def _jaw(engine, oid):
    """The test jaw squeezing the object along y, fingers' mid-height at the object's centre."""
    ev = engine.evaluate("jaw", oid, (0.0, 0.0, -0.03), (0, 0, 0, 1))
    assert ev.status == OK, ev.message
    return ev


def _bounded(ev):
    assert all(1 <= len(p.vertices) <= MAX_REGION_VERTICES for p in ev.patches)
    for p in ev.patches:
        assert p.vertex_normals.shape == p.vertices.shape
        assert np.allclose(np.linalg.norm(p.vertex_normals, axis=1), 1.0)


def _triangles(engine, oid):
    return len(registry.load_object_by_id(oid).mesh.faces)


def test_pads_on_a_sphere_are_two_points_at_every_tessellation(engine):
    """Two flat pads on a sphere touch it in two points: two frictional point contacts cannot
    resist a torque about the line through them (rank 5), whatever the mesh."""
    for name in SPHERE_MESHES:
        ev = _jaw(engine, f"s20_{name}")
        _bounded(ev)
        assert [p.type for p in ev.patches] == ["point", "point"], (name, ev.message)
        assert not ev.quality.force_closure and "rank 5" in ev.quality.reason
        # each point sits where the sphere's normal is the pad's (radial, along y)
        for p in ev.patches:
            assert abs(abs(p.normal[1]) - 1.0) < 1e-3
            assert np.linalg.norm(p.vertices[0]) == pytest.approx(0.02, abs=2e-4)


def test_barrett_on_a_sphere_same_verdict_and_epsilon(engine):
    """The Barrett hand, fingers spread 60 degrees, wrapping a 35 mm sphere from 20 mm below
    it: force closure at every tessellation, epsilon within 5 % of the finest mesh's."""
    results = {}
    for name in SPHERE_MESHES:
        oid = f"s35_{name}"
        bottom = float(registry.load_object_by_id(oid).mesh.bounds[0][2])
        ev = engine.evaluate(
            "barrett", oid, (0.0, 0.0, bottom - 0.02 - 0.0128), (0, 0, 0, 1), {"spread": 1.047}
        )
        assert ev.status == OK, ev.message
        _bounded(ev)
        assert len(ev.patches) == 3 and sum(len(p.vertices) for p in ev.patches) <= 4
        assert ev.quality.force_closure, (name, ev.message)
        results[name] = ev.quality.epsilon
    ref = results["uv"]
    for name, eps in results.items():
        assert eps == pytest.approx(ref, rel=0.05), (name, results)


def _engine_for(tmp_path, monkeypatch, meshes):
    """An Engine that finds `meshes` ({id: mesh}, metres, wood) as installed objects."""
    for name, m in meshes.items():
        d = tmp_path / "objects" / name
        d.mkdir(parents=True)
        m.export(d / f"{name}.stl")
        (d / f"{name}.yaml").write_text(f"mesh: {name}.stl\nmaterial: wood\nmass: 0.1\n")
    monkeypatch.setenv(
        "GRASP_QUALITY_MODEL_PATH", os.pathsep.join([str(USER_MODELS), str(tmp_path)])
    )
    registry.clear_caches()
    return Engine()


def test_barrett_on_a_fine_cone_rim_is_one_point_per_finger(tmp_path, monkeypatch):
    """Barrett from above on a cone's base rim (the hand turned over): one POINT per fingertip
    at 256 to 8,000 sections. At 8,000 each of f1 and f2 got two POINTs 0.01 mm apart, one with
    the flat base's normal (a patch on the base, kept as found) and one from the crease pass:
    a POINT of the link within tol of a crease POINT is part of it."""
    meshes = {
        f"cone{s}": trimesh.creation.cone(0.025, 0.05, sections=s).apply_translation((0, 0, -0.025))
        for s in (256, 8000)
    }
    engine = _engine_for(tmp_path, monkeypatch, meshes)
    volumes = []
    for name in meshes:
        ev = engine.evaluate(
            "barrett", name, (0.0, 0.0, 0.025 + 0.004 + 0.0128), (1, 0, 0, 0), {"spread": 1.047}
        )
        assert ev.status == OK, ev.message
        assert sorted(p.link for p in ev.patches) == ["f1_distal", "f2_distal", "f3_distal"]
        assert all(p.type == "point" for p in ev.patches)
        volumes.append(ev.quality.volume)
    registry.clear_caches()
    assert volumes[1] == pytest.approx(volumes[0], rel=0.02)


def test_facets_of_a_very_fine_cylinder_are_planar():
    """Adjacent triangles within COPLANAR_ANGLE are one facet, but a chain of them turns: the
    side of a cylinder or cone of more than 6,283 sections was one "facet" (its normals
    spanning 180 deg, no sharp edge at the rim's sections)."""
    from grasp_quality.geometry.features import COPLANAR_ANGLE

    for mesh, facets in (
        (trimesh.creation.cylinder(radius=0.02, height=0.05, sections=8000), None),
        (trimesh.creation.box((0.01, 0.02, 0.03)).subdivide().subdivide(), 6),
    ):
        f = mesh_features(mesh)
        cos = np.einsum("ij,ij->i", f.tri_normal, f.facet_normal[f.tri_facet])
        assert np.min(cos) >= math.cos(COPLANAR_ANGLE)
        if facets is not None:  # a subdivided box still has its six faces
            assert len(f.facet_normal) == facets
        else:  # the side's facets each span at most COPLANAR_ANGLE, the caps one each
            assert len(f.facet_normal) > 2 * math.pi / COPLANAR_ANGLE / 2


def _ridged_cylinder(sections, every, height):
    """A lying cylinder (axis x, 20 mm radius, 100 mm long) whose every `every`-th side
    generator is pushed out by `height` (m): sparse sharp edges inside its smooth side, as
    rounding leaves on a very fine mesh (a 50,000-section cylinder stored in float32)."""
    m = trimesh.creation.cylinder(radius=0.02, height=0.1, sections=sections)
    v = m.vertices.copy()
    side = np.hypot(v[:, 0], v[:, 1]) > 0.019
    k = np.round(np.arctan2(v[:, 1], v[:, 0]) / (2 * math.pi / sections)).astype(int)
    v[side & (k % every == 0), :2] *= 1 + height / 0.02
    out = trimesh.Trimesh(v, m.faces)
    out.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))
    return out


def test_noise_edges_on_a_fine_cylinder_do_not_split_a_line_contact(tmp_path, monkeypatch):
    """Barrett closing on a lying 8,000-section cylinder: one LINE per distal link. With a
    20 nm ridge every 25 sections (sharp edges of 1.3e-3 rad among smooth ones of 7.9e-4, as
    float32 rounding leaves on 50,000 sections), each ridge in a pad's tolerance band was a
    LINE of its own, apart from the pad's parallel facets with no finding between them: 5 to
    9 LINEs per link and the hull volume +60 %. The findings are joined through the band."""
    meshes = {"cyl": _ridged_cylinder(8000, 25, 0.0), "ridged": _ridged_cylinder(8000, 25, 2e-8)}
    engine = _engine_for(tmp_path, monkeypatch, meshes)
    for name, ridges in (("cyl", False), ("ridged", True)):  # sharp edges inside the side
        f = mesh_features(registry.load_object_by_id(name).mesh)
        along = np.abs(f.facet_normal[f.edge_facets][..., 0]) < 0.5
        assert bool(np.all(along, axis=1).any()) == ridges
    volume = {}
    for name in meshes:
        bottom = float(registry.load_object_by_id(name).mesh.bounds[0][2])
        ev = engine.evaluate("barrett", name, (0, 0, bottom - 0.0128 - 0.02), (0, 0, 0, 1))
        assert ev.status == OK, ev.message
        _bounded(ev)
        assert sorted((p.link, p.type) for p in ev.patches) == [
            (f"f{i}_distal", "line") for i in (1, 2, 3)
        ], (name, ev.message)
        volume[name] = ev.quality.volume
    registry.clear_caches()
    assert volume["ridged"] == pytest.approx(volume["cyl"], rel=0.05)


def test_a_link_corner_just_past_a_rim_is_part_of_the_rim_contact(tmp_path, monkeypatch):
    """Barrett turned 90 deg under a lying cylinder, f1's distal link reaching past its end:
    its edge crosses the rim (a POINT with the edges' cross product as normal) and its corner
    lies on the side 0.04 mm from the rim (a POINT with the side's normal). That is one
    contact, the rim's, as on 8,192 sections; at 512 and 2,048 it was two POINTs 41 deg apart
    and the hull volume +34 %."""
    meshes = {}
    for s in (512, 8192):
        m = trimesh.creation.cylinder(radius=0.02, height=0.1, sections=s)
        meshes[f"cyl{s}"] = m.apply_transform(
            trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0])
        )
    engine = _engine_for(tmp_path, monkeypatch, meshes)
    turn = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    volume = {}
    for name in meshes:
        bottom = float(registry.load_object_by_id(name).mesh.bounds[0][2])
        ev = engine.evaluate("barrett", name, (0, 0, bottom - 0.0128 - 0.03), turn, {"spread": 0})
        assert ev.status == OK, ev.message
        assert sorted((p.link, p.type) for p in ev.patches) == [
            (f"f{i}_distal", "point") for i in (1, 2, 3)
        ], (name, ev.message)
        (rim,) = [p for p in ev.patches if p.link == "f1_distal"]
        assert rim.vertices[0][0] == pytest.approx(-0.05, abs=1e-6)  # on the rim
        volume[name] = ev.quality.volume
    registry.clear_caches()
    assert volume["cyl512"] == pytest.approx(volume["cyl8192"], rel=0.01)


def test_barrett_on_an_ellipsoid_same_verdict_and_epsilon(tmp_path, monkeypatch):
    """An ellipsoid of 40, 30 and 35 mm semi-axes (not a sphere anywhere: the contacts go on the
    osculating quadric, not on a sphere or the band's middle), Barrett turned 90 degrees:
    force closure and epsilon within 5 % of the finest mesh's at 1,280 to 20,480 triangles,
    irregular triangulations included (before: 0.021 to 0.030 on meshes of 13k to 21k)."""
    meshes = {f"ell{k}": trimesh.creation.icosphere(subdivisions=k) for k in (3, 4, 5)}
    meshes["ell_split"] = _split_edges(trimesh.creation.icosphere(subdivisions=3), 600, seed=2)
    for m in meshes.values():
        m.apply_scale((0.04, 0.03, 0.035))
    engine = _engine_for(tmp_path, monkeypatch, meshes)
    turn = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    eps = {}
    for name in meshes:
        bottom = float(registry.load_object_by_id(name).mesh.bounds[0][2])
        ev = engine.evaluate(
            "barrett", name, (0.0, 0.0, bottom - 0.02 - 0.0128), turn, {"spread": 1.047}
        )
        assert ev.status == OK, ev.message
        _bounded(ev)
        assert [p.type for p in ev.patches] == ["point"] * 3, name
        assert ev.quality.force_closure, (name, ev.message)
        eps[name] = ev.quality.epsilon
    registry.clear_caches()
    for e in eps.values():
        assert e == pytest.approx(eps["ell5"], rel=0.05), eps


def _barrett_on(engine, oid, **kw):
    bottom = float(registry.load_object_by_id(oid).mesh.bounds[0][2])
    return engine.evaluate(
        "barrett", oid, (0.0, 0.0, bottom - 0.02 - 0.0128), (0, 0, 0, 1), {"spread": 1.047}, **kw
    )


def test_barrett_on_a_fine_sphere_matches_the_exact_sphere(engine):
    """On the finer meshes the grasp's epsilon is that of the same grasp on the exact sphere
    (the same joints, each contact at the link's nearest point of the sphere) within 2 %; the
    middle of the tolerance band, clipped by the link's edge, was 7-12 % off."""
    from grasp_quality.experiments.reference import sphere_epsilon

    compared = 0
    for name in SPHERE_MESHES:
        oid = f"s35_{name}"
        ev = _barrett_on(engine, oid)
        lo, hi = registry.load_object_by_id(oid).mesh.bounds
        true = sphere_epsilon(ev, 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)))
        if true is None:  # a coarse mesh: a contact link reaches inside the exact sphere
            continue
        compared += 1
        assert ev.quality.epsilon == pytest.approx(true, rel=0.02), (name, true)
    assert compared >= 2


def test_the_contacts_do_not_depend_on_where_in_the_band_a_finger_stopped(engine):
    """Two valid closings (far links stepping by their half-space bound, or by their exact
    distance) stop the fingers at different places in the tolerance band; evaluated as they
    stopped, the grasps have the same regions and epsilon within 0.5 %."""
    from grasp_quality.contact.closing import close_fingers
    from grasp_quality.contact.collision import build_scene

    hand = registry.load_hand_by_id("barrett")
    for name in ("ico5", "uv"):
        oid = f"s35_{name}"
        mesh = registry.load_object_by_id(oid).mesh
        ev = _barrett_on(engine, oid)
        exact = build_scene(hand, mesh)
        exact.proxy = None  # every step from an exact distance
        joints, _ = close_fingers(hand, mesh, ev.pose, {"spread": 1.047}, exact)
        assert any(abs(joints[j] - ev.joints[j]) > 1e-6 for j in joints)  # another stop
        other = engine.evaluate(
            "barrett", oid, ev.pose[:3, 3], _quaternion(ev.pose), joints, close=False
        )
        assert [p.type for p in other.patches] == [p.type for p in ev.patches], name
        assert other.quality.epsilon == pytest.approx(ev.quality.epsilon, rel=0.005), name


def test_a_point_on_a_cylinder_or_capsule_side_stays_on_the_mesh():
    """The osculating-sphere placement is for spheres: on a cylinder's or capsule's side (not
    a sphere there: the fit's corners miss it) a sphere link's and a box edge's POINT stay on
    the mesh, normal radial within 2 deg (the capsule's interpolated normals lean 1.1 deg
    towards its caps, as before), at any height."""
    from grasp_quality.model.shapes import box_shape, sphere_shape

    tol = 1e-4
    capsule = trimesh.creation.capsule(height=0.05, radius=0.02, count=[32, 32])
    edge_pose = np.eye(4)
    edge_pose[:3, :3] = trimesh.transformations.rotation_matrix(math.pi / 4, [0, 1, 0])[:3, :3]
    for mesh in [
        trimesh.creation.cylinder(radius=0.02, height=0.05, sections=s) for s in (32, 1024)
    ] + [capsule]:
        for z in (0.0, 0.012, 0.02):
            for shape, gap in (
                (sphere_shape(0.005), 0.005),
                (box_shape((0.01, 0.02, 0.01)), 0.005 * math.sqrt(2)),
            ):
                pose = edge_pose.copy() if gap > 0.005 else np.eye(4)
                pose[:3, 3] = (0.02 + gap + 0.5 * tol, 0.0, z)
                patches, _ = find_patches("L", [shape], pose, mesh, mu=0.5, tolerance=tol)
                assert len(patches) == 1 and patches[0].type == "point", (z, patches)
                p = patches[0]
                assert np.allclose(p.vertices[0], (0.02, 0.0, z), atol=tol), (z, p.vertices)
                assert p.vertex_normals[0] @ np.array([-1.0, 0.0, 0.0]) > math.cos(
                    math.radians(2)
                )  # (a capsule's side leans 1.1 deg: README)


def _quaternion(T):
    from grasp_quality.geometry.transforms import matrix_to_quaternion

    return matrix_to_quaternion(T[:3, :3])


@pytest.mark.parametrize(
    "prefix, sections", [("cyl", CYLINDER_SECTIONS), ("mug", ANNULUS_SECTIONS)]
)
def test_pads_on_a_cylinder_are_two_lines_at_every_tessellation(engine, prefix, sections):
    """Flat pads on an upright cylinder (and on the outside of a mug-like annulus) touch it
    along two lines, the whole height of the body: force closure, the same epsilon."""
    eps = {}
    for s in sections:
        oid = f"{prefix}{s}"
        ev = _jaw(engine, oid)
        _bounded(ev)
        assert [p.type for p in ev.patches] == ["line", "line"], (oid, ev.message)
        for p in ev.patches:
            ends = p.vertices[np.argsort(p.vertices[:, 2])]
            assert ends[:, 2] == pytest.approx([-0.025, 0.025], abs=1e-6)  # the body's height
            assert np.allclose(np.abs(p.vertex_normals[:, 1]), 1.0, atol=1e-3)
        assert ev.quality.force_closure
        eps[s] = ev.quality.epsilon
    ref = eps[sections[-1]]
    assert _triangles(engine, f"{prefix}{sections[-1]}") >= 20000
    for e in eps.values():
        assert e == pytest.approx(ref, rel=0.05), eps


@pytest.mark.parametrize(
    "prefix, sections", [("cyl", CYLINDER_SECTIONS), ("mug", ANNULUS_SECTIONS)]
)
def test_barrett_on_a_rim_is_one_point_per_finger_at_every_tessellation(engine, prefix, sections):
    """The Barrett hand's distal links on the top rim of an upright cylinder (and of the
    mug-like annulus): a convex link on a convex curved crease touches it at one point, not at
    every rim vertex within the tolerance band (40+ POINTs at 5,000 sections before): one POINT
    per distal link on the rim, the same hull volume within 5 %."""
    volume, where = {}, {}
    for s in sections:
        oid = f"{prefix}{s}"
        ev = engine.evaluate("barrett", oid, (0, 0, -0.0398), (0, 0, 0, 1), {"spread": 1.047})
        assert ev.status == OK, ev.message
        _bounded(ev)
        links = sorted(p.link for p in ev.patches)
        assert links == ["f1_distal", "f2_distal", "f3_distal"], (oid, ev.message)
        for p in ev.patches:
            assert p.type == "point", (oid, p.link, p.type)
            (v,) = p.vertices
            assert v[2] == pytest.approx(0.025, abs=1e-6)  # on the top face's edge
            # on the rim polygon: inside the circle by at most the chord's sagitta
            sagitta = 0.02 * (1 - math.cos(math.pi / s))
            assert 0.02 - sagitta - 1e-6 <= np.hypot(v[0], v[1]) <= 0.02 + 1e-6, (oid, v)
            where.setdefault(p.link, []).append(v)
        volume[s] = ev.quality.volume
    ref = volume[sections[-1]]
    for v in volume.values():
        assert v == pytest.approx(ref, rel=0.05), volume
    for link, vs in where.items():  # the same place on the rim, within a coarse chord
        assert np.ptp(np.array(vs), axis=0).max() <= 2 * math.pi * 0.02 / sections[0], link


def test_pads_on_a_fine_cylinder_cap_are_bounded_planes(engine):
    """The jaw squeezing a 1,024-section cylinder across its flat ends (hand turned 90 deg about
    x): each pad's overlap with the cap is a polygon whose arc has hundreds of vertices; the
    PLANE keeps at most MAX_REGION_VERTICES of them (5,408 wrenches and minutes in Qhull
    before), inside the true outline."""
    q = (math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4))
    ev = engine.evaluate("jaw", "cyl1024", (0.0, 0.03, 0.0), q)
    assert ev.status == OK, ev.message
    _bounded(ev)
    assert [p.type for p in ev.patches] == ["plane", "plane"], ev.message
    for p in ev.patches:
        assert np.allclose(np.abs(p.vertices[:, 2]), 0.025, atol=1e-9)  # on the caps
        assert np.all(np.hypot(p.vertices[:, 0], p.vertices[:, 1]) <= 0.02 + 1e-9)
    assert ev.quality.force_closure


@pytest.mark.parametrize("sections", [32, 5000])
def test_two_shapes_of_one_link_on_a_rim_stay_two_points(sections):
    """Two spheres of one link touching a cylinder's rim 5 mm apart are two contacts: the crease
    pass must not join them into one POINT between them, where the link is not (a coarse rim
    edge holds both)."""
    from grasp_quality.model.shapes import sphere_shape

    cyl = trimesh.creation.cylinder(radius=0.02, height=0.05, sections=sections)
    shapes = []
    for side in (1, -1):
        phi = side * 0.0025 / 0.02
        r = 0.003
        c = (0.02 + r / math.sqrt(2)) * np.array([math.cos(phi), math.sin(phi), 0.0])
        c[2] = 0.025 + r / math.sqrt(2)
        _, d, _ = trimesh.proximity.closest_point(cyl, c[None])
        origin = np.eye(4)
        origin[:3, 3] = c
        shapes.append(sphere_shape(float(d[0]) - 5e-5, origin))  # 0.05 mm off the rim
    patches, _ = find_patches("link", shapes, np.eye(4), cyl, mu=0.5)
    assert [p.type for p in patches] == ["point", "point"], [p.vertices for p in patches]
    assert sorted(np.sign(p.vertices[0][1]) for p in patches) == [-1.0, 1.0]


@pytest.mark.parametrize("x", [0.0, 0.012])
def test_pads_on_a_capsule_side_are_two_lines_at_every_tessellation(engine, x):
    """Flat pads across the straight side of a capsule (smoothly joined to its caps) touch it
    along two lines as long as the pads are wide, centred or off centre: force closure and the
    same epsilon at every tessellation (the side's long triangles do not make it curved)."""
    eps = {}
    for c in CAPSULE_COUNTS:
        oid = f"cap{c}"
        ev = engine.evaluate("jaw", oid, (x, 0.0, -0.03), (0, 0, 0, 1))
        assert ev.status == OK, ev.message
        _bounded(ev)
        assert [p.type for p in ev.patches] == ["line", "line"], (oid, ev.message)
        for p in ev.patches:
            assert np.allclose(np.abs(p.vertices[:, 1]), 0.02, atol=2e-4)  # on the side
            assert np.ptp(p.vertices[:, 0]) == pytest.approx(0.02, abs=1e-4)  # pad width
            assert np.mean(p.vertices[:, 0]) == pytest.approx(x, abs=1e-4)
            assert np.allclose(np.abs(p.vertex_normals[:, 1]), 1.0, atol=1e-3)
        assert ev.quality.force_closure, (oid, ev.quality.reason)
        eps[c] = ev.quality.epsilon
    assert _triangles(engine, f"cap{CAPSULE_COUNTS[-1]}") >= 20000
    ref = eps[CAPSULE_COUNTS[-1]]
    for e in eps.values():
        assert e == pytest.approx(ref, rel=0.05), eps


@pytest.mark.parametrize(
    "lat, lon, radius", [(16, 64, 0.02), (32, 64, 0.02), (24, 64, 0.015), (20, 64, 0.01)]
)
def test_pads_on_a_uv_sphere_of_flat_strips_are_two_points(engine, lat, lon, radius):
    """A UV sphere of fewer rings than meridians: a pad touches one flat strip of quads, bent
    only at its border. The mesh's curvature about the contact must see that border (else the
    strip would pass for flat and the two pads for force closure)."""
    m = trimesh.creation.uv_sphere(radius=1.0, count=[lat, lon])
    m.apply_scale(radius)
    oid = f"uvstrip_{lat}_{lon}_{int(radius * 1e3)}"
    registry.register_object(object_from_mesh(oid, m.vertices, m.faces, "wood", 0.1))
    try:
        ev = _jaw(engine, oid)
        assert [p.type for p in ev.patches] == ["point", "point"], ev.message
        assert not ev.quality.force_closure
    finally:
        registry.unregister_object(oid)


def test_pads_on_a_box_are_its_faces_at_every_tessellation(engine):
    """A flat face stays the polygon of the feature pairs however finely it is triangulated."""
    first = None
    for k in BOX_SUBDIVISIONS:
        ev = _jaw(engine, f"box{k}")
        assert [p.type for p in ev.patches] == ["plane", "plane"]
        assert [len(p.vertices) for p in ev.patches] == [4, 4]
        assert all(p.normals is None for p in ev.patches)  # one normal per flat face
        if first is None:
            first = ev
            continue
        assert ev.quality.epsilon == pytest.approx(first.quality.epsilon, rel=1e-9)
        for a, b in zip(ev.patches, first.patches):
            assert np.allclose(np.sort(a.vertices, 0), np.sort(b.vertices, 0), atol=1e-9)
    assert _triangles(engine, f"box{BOX_SUBDIVISIONS[-1]}") > 20000


def test_pads_on_a_filleted_box_are_its_flat_faces_at_every_tessellation(engine):
    """A CAD part's flat face between tangent fillets is one smooth region with them; the pads
    laid on it touch the flat face (a PLANE), not a curved region that collapses to a POINT
    (which gave rank 5, not force closure, from 236 triangles up). The tolerance band on the
    fillets at the face's edge is part of that contact, not a contact of its own."""
    first = None
    for c in ROUNDED_BOX_COUNTS:
        oid = f"rbox{c}"
        mesh = registry.load_object_by_id(oid).mesh
        surf = smooth_surface(mesh, DEFAULT_SMOOTH_ANGLE)
        flat = np.flatnonzero(surf.facet_flat)
        pads = flat[np.abs(mesh_features(mesh).facet_normal[flat, 1]) > 1 - 1e-9]
        assert len(pads) == 2  # the faces the pads lie on are flat faces
        if c > 16:  # the fillets join them smoothly: one region with curved facets
            assert not surf.facet_flat[surf.facet_region == surf.facet_region[pads[0]]].all()
        ev = _jaw(engine, oid)
        _bounded(ev)
        assert [p.type for p in ev.patches] == ["plane", "plane"], oid
        for p in ev.patches:
            assert abs(p.normal[1]) == pytest.approx(1.0, abs=1e-9)  # the faces' own normals
            assert np.ptp(p.vertices[:, 0]) == pytest.approx(0.016, abs=1e-6)  # the flat face
        assert ev.quality.force_closure
        first = first or ev
        assert ev.quality.epsilon == pytest.approx(first.quality.epsilon, rel=0.05)
    assert _triangles(engine, f"rbox{ROUNDED_BOX_COUNTS[-1]}") > 10000


def _edge_filleted_box(segments):
    """A 40 x 40 x 50 mm box whose four edges along x only are rounded (5 mm, `segments` flat
    steps per 90 degrees): its y faces are 30 mm tall between two fillets."""
    half, r = np.array([0.02, 0.02, 0.025]), 0.005
    points = []
    for s in itertools.product((-1, 1), repeat=3):
        for a in np.linspace(0.0, math.pi / 2, segments + 1):
            p = np.array(s) * (half - r + r * np.array([0.0, math.cos(a), math.sin(a)]))
            p[0] = s[0] * half[0]
            points.append(p)
    return trimesh.convex.convex_hull(np.array(points))


def test_pads_overhanging_two_fillets_get_only_the_face(tmp_path, monkeypatch):
    """The jaw's 40 mm pads on a 30 mm face between two fillets: the tolerance band on each
    fillet is part of the face's contact. Both bands together spanned the face, so they were
    taken for a region of their own: a LINE inside each PLANE, four contacts for two."""
    meshes = {f"xbox{n}": _edge_filleted_box(n) for n in (4, 16, 32)}
    engine = _engine_for(tmp_path, monkeypatch, meshes)
    eps = []
    for name in meshes:
        ev = _jaw(engine, name)
        assert [p.type for p in ev.patches] == ["plane", "plane"], (name, ev.patches)
        assert ev.quality.force_closure
        eps.append(ev.quality.epsilon)
    registry.clear_caches()
    assert max(eps) == pytest.approx(min(eps), rel=0.01)


def test_a_coarse_curved_facet_is_not_a_flat_face():
    """Flat faces are facets FLAT_FACE_RATIO times wider than their smooth neighbours: none on
    spheres, cylinders, capsules or a torus, whose facets are about as wide as the next ones."""
    meshes = [
        trimesh.creation.icosphere(subdivisions=1, radius=0.03),
        trimesh.creation.uv_sphere(radius=1.0, count=[16, 16]),
        trimesh.creation.cylinder(radius=0.02, height=0.08, sections=24),
        _capsule(16),
        trimesh.creation.torus(0.028, 0.012, major_sections=48, minor_sections=24),
    ]
    for seed in range(10):  # a lone triangle among a noisy UV sphere's slivers is no face
        uv = trimesh.creation.uv_sphere(radius=0.03, count=[32, 32])
        noise = np.random.default_rng(seed).normal(0.0, 2e-4, uv.vertices.shape)
        meshes.append(trimesh.Trimesh(uv.vertices + noise, uv.faces))
    for m in meshes:
        surf = smooth_surface(m, DEFAULT_SMOOTH_ANGLE)
        assert not surf.facet_flat.any()
    surf = smooth_surface(_rounded_box(16), DEFAULT_SMOOTH_ANGLE)
    f = mesh_features(_rounded_box(16))
    flat = np.flatnonzero(surf.facet_flat)
    assert len(flat) == 6  # the box's six faces
    assert np.allclose(np.abs(f.facet_normal[flat]).max(axis=1), 1.0)


def test_smooth_angle_zero_gives_the_facets_back(engine):
    """With regions off every touched facet is its own contact (many lines on a fine sphere):
    the parameter is the user's choice of model."""
    obj = registry.load_object_by_id("cyl1024")
    hand = registry.load_hand_by_id("jaw")
    ev = _jaw(engine, "cyl1024")
    link = "left_finger"
    args = (link, hand.links[link].shapes, ev.link_poses[link], obj.mesh)
    merged, _ = find_patches(*args, mu=1.0)
    facets, _ = find_patches(*args, mu=1.0, smooth_angle=0.0)
    assert len(merged) == 1 and len(facets) > 3
    with pytest.raises(GraspInputError, match="smooth_angle"):
        find_patches(*args, mu=1.0, smooth_angle=-0.1)
    with pytest.raises(GraspInputError, match="max_region_vertices"):
        Engine(max_region_vertices=2)


@pytest.mark.parametrize(
    "mesh, point, normal, along, across",
    [
        # sphere R 20 mm: 1/R every way; cylinder R 20 mm (axis z): 0 along, 1/R across; the
        # capsule's straight side (axis x) the same, though its triangles run its whole length
        (trimesh.creation.icosphere(subdivisions=5, radius=0.02), [0, 0, 0.02], [0, 0, 1], 50, 50),
        (
            trimesh.creation.cylinder(radius=0.02, height=0.05, sections=256),
            [0.02, 0, 0],
            [1, 0, 0],
            0,
            50,
        ),
        (_capsule(64), [0, 0.02, 0], [0, 1, 0], 0, 50),
    ],
)
def test_bending_is_the_surface_curvature(mesh, point, normal, along, across):
    """The normal-cycle curvature of `SmoothSurface.bending` against the closed form (1/m),
    along the first tangent (z for the sphere and cylinder, x for the capsule) and across."""
    surf = smooth_surface(mesh, math.radians(20))
    f = mesh_features(mesh)
    region = int(np.bincount(surf.tri_region).argmax())
    radius = 0.006
    near = np.all(f.tri_lo <= np.add(point, radius), 1) & np.all(
        f.tri_hi >= np.subtract(point, radius), 1
    )
    tensor = surf.bending(
        f.tri[near & (surf.tri_region == region)], np.array(point, float), radius, region
    )
    n = np.array(normal, float)
    u = np.array([1.0, 0, 0]) if abs(n[0]) < 0.5 else np.array([0, 0, 1.0])
    if along == 50:  # the sphere: every tangent
        u = np.array([1.0, 0, 0])
    v = np.cross(n, u)
    assert curvature_along(tensor, n, u) == pytest.approx(along, rel=0.05, abs=0.5)
    assert curvature_along(tensor, n, v) == pytest.approx(across, rel=0.05, abs=0.5)


def test_simplify_polygon_keeps_the_largest_polygon_inside():
    angles = np.linspace(0, 2 * math.pi, 40, endpoint=False)
    circle = np.c_[np.cos(angles), np.sin(angles)]
    keep = simplify_polygon(circle, 8)
    assert len(keep) == 8 and np.all(np.diff(keep) > 0)  # in order
    x, y = circle[keep].T
    area = 0.5 * abs(np.sum(x * np.roll(y, -1) - y * np.roll(x, -1)))
    assert 0.85 * math.pi < area < math.pi  # inside the circle, most of it


# --- mesh loading ---------------------------------------------------------------------------


def _write(tmp_path, mesh, name="thing"):
    mesh.export(tmp_path / f"{name}.stl")
    y = tmp_path / f"{name}.yaml"
    y.write_text(f"mesh: {name}.stl\nmaterial: wood\nmass: 0.1\n")
    return y


def test_a_closed_mesh_with_a_sliver_stays_closed(tmp_path):
    """A box with an edge split at its midpoint on one side only: closed thanks to one
    zero-area triangle; dropping it would open the mesh. It loads, with the box's volume."""
    box = trimesh.creation.box((0.04, 0.04, 0.04))
    v, f = box.vertices.tolist(), box.faces.tolist()
    a, b, c = f[0]
    m = len(v)
    v.append(((np.array(v[a]) + np.array(v[b])) / 2).tolist())
    f[0:1] = [[a, m, c], [m, b, c], [a, b, m]]  # the last one has zero area
    mesh = trimesh.Trimesh(v, f, process=False)
    assert mesh.is_watertight and not np.all(mesh.nondegenerate_faces())
    obj = load_object(_write(tmp_path, mesh))
    assert obj.volume == pytest.approx(0.04**3, rel=1e-6)  # STL stores float32
    assert obj.mesh.is_watertight


def test_an_open_mesh_says_what_is_open_and_how_to_repair(tmp_path):
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    box.update_faces(np.arange(len(box.faces)) != 0)  # one triangle missing: a hole
    with pytest.raises(GraspInputError) as e:
        load_object(_write(tmp_path, box))
    msg = str(e.value)
    assert "thing.stl" in msg and "3 boundary edge(s)" in msg and "1 connected body" in msg
    assert "trimesh.repair.fill_holes" in msg and "MeshLab" in msg


def test_mesh_features_are_built_at_load(tmp_path):
    obj = load_object(_write(tmp_path, trimesh.creation.icosphere(subdivisions=3, radius=0.02)))
    assert obj.features is not None
    assert mesh_features(obj.mesh) is obj.features  # the engine's lookups find them


def test_edge_splits_on_a_capsule_side_keep_its_lines(tmp_path, monkeypatch):
    """Edges split in place (the same polyhedron) leave slivers along the capsule's side whose
    shortest sides are tens of mm: the curvature ball about a pad's band, one mesh edge past
    it, reached the caps and the pads' LINEs became POINTs (epsilon -50 % at 128 sections).
    The mesh size across a sliver is its width."""
    plain = _capsule(32)
    meshes = {"cap32": plain, "cap32split": _split_edges(plain, 300, seed=17)}
    engine = _engine_for(tmp_path, monkeypatch, meshes)
    eps = {}
    for name in meshes:
        ev = engine.evaluate("jaw", name, (0.0, 0.0, -0.03), (0, 0, 0, 1))
        assert ev.status == OK, ev.message
        assert [p.type for p in ev.patches] == ["line", "line"], (name, ev.message)
        eps[name] = ev.quality.epsilon
    registry.clear_caches()
    assert eps["cap32split"] == pytest.approx(eps["cap32"], rel=0.02)


def test_a_pad_nearly_along_a_cone_generator_is_a_line_at_every_tessellation(tmp_path, monkeypatch):
    """The jaw tilted 25.8 deg about x: its left pad 0.77 deg short of a 25 x 50 mm cone's
    side. The band is a thin wedge along the generator; its minimum-width axis runs along one
    of the wedge's long sides, 12 deg off at 2,048 sections, and the side's cross curvature
    leaked into the turning along it: the LINE collapsed to a POINT and the grasp lost force
    closure there (epsilon 0.027 at 1,024 and 6,000 sections). The band's axis is its points'
    principal direction."""
    meshes = {
        f"cone{s}": trimesh.creation.cone(0.025, 0.05, sections=s).apply_translation((0, 0, -0.025))
        for s in (1024, 2048)
    }
    engine = _engine_for(tmp_path, monkeypatch, meshes)
    a = math.radians(25.8)
    eps = {}
    for name in meshes:
        ev = engine.evaluate("jaw", name, (0, 0, -0.04), (math.sin(a / 2), 0, 0, math.cos(a / 2)))
        assert ev.status == OK, ev.message
        assert ev.quality.force_closure, (name, ev.message)
        assert "line" in [p.type for p in ev.patches if p.link == "left_finger"], name
        eps[name] = ev.quality.epsilon
    registry.clear_caches()
    assert eps["cone2048"] == pytest.approx(eps["cone1024"], rel=0.02)
