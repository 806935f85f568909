"""Contact location (section 3.3.1) on real geometry: trimesh meshes placed at a gap of half the
tolerance, the gap checked independently with python-fcl."""

import math
from pathlib import Path

import fcl
import numpy as np
import pytest
import trimesh
from trimesh.transformations import rotation_matrix

from grasp_quality import (
    LINE,
    PLANE,
    POINT,
    ContactPatch,
    DroppedContact,
    GraspInputError,
    box_shape,
    cylinder_shape,
    find_patches,
    sphere_shape,
)
from grasp_quality.model.shapes import Shape

TOL = 1e-4
GAP = 0.5 * TOL
A = 0.02  # half side of the cube object
CUBE = trimesh.creation.box(extents=(2 * A, 2 * A, 2 * A))
MU = 0.7
PHONE = Path(__file__).resolve().parents[2] / "src/hand_description/objects/phone/phone.stl"


def pose(rot=None, t=(0.0, 0.0, 0.0)):
    T = np.eye(4)
    if rot is not None:
        T[:3, :3] = rot
    T[:3, 3] = t
    return T


def rot(axis, degrees):
    return rotation_matrix(math.radians(degrees), axis)[:3, :3]


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def find(shapes, T, obj=CUBE, tol=TOL, name="link"):
    return find_patches(name, shapes, T, obj, mu=MU, tolerance=tol)


def _bvh(mesh):
    m = fcl.BVHModel()
    m.beginModel(len(mesh.vertices), len(mesh.faces))
    m.addSubModel(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32))
    m.endModel()
    return fcl.CollisionObject(m)


def fcl_gap(shape, T, obj=CUBE):
    """Independent distance link shape -> object (python-fcl), and no collision."""
    mesh = shape.mesh.copy()
    mesh.apply_transform(T @ shape.origin)
    a, b = _bvh(mesh), _bvh(obj)
    assert not fcl.collide(a, b, fcl.CollisionRequest(), fcl.CollisionResult())
    res = fcl.DistanceResult()
    fcl.distance(a, b, fcl.DistanceRequest(), res)
    return res.min_distance


def same_points(got, expected, atol=1e-9):
    """Same set of points (any order)."""
    got, expected = np.asarray(got), np.asarray(expected, dtype=float)
    assert got.shape == expected.shape, (got, expected)
    for p in expected:
        assert np.min(np.linalg.norm(got - p, axis=1)) <= atol, (got, p)


def plate(x_sign):
    """A 5 mm plate of 6 x 6 cm beside the cube's +-x face, at GAP."""
    return box_shape((0.005, 0.06, 0.06)), pose(t=(x_sign * (A + GAP + 0.0025), 0.0, 0.0))


FACE_X = [[A, y, z] for y in (-A, A) for z in (-A, A)]


# --- plane contacts ------------------------------------------------------------------------


def test_box_squeezed_between_two_plates():
    normals = []
    for sign in (-1, 1):
        shape, T = plate(sign)
        assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
        patches, dropped = find([shape], T)
        assert dropped == []
        assert len(patches) == 1
        p = patches[0]
        assert isinstance(p, ContactPatch) and p.type == PLANE and p.link == "link" and p.mu == MU
        assert p.vertices.shape == (4, 3)
        same_points(p.vertices, np.array(FACE_X) * [sign, 1, 1])
        np.testing.assert_allclose(p.normal, [-sign, 0, 0], atol=1e-12)
        np.testing.assert_allclose(p.position, [sign * A, 0, 0], atol=1e-12)
        normals.append(p.normal)
    assert normals[0] @ normals[1] == pytest.approx(-1.0)


def test_two_plates_as_shapes_of_one_link():
    (left, tl), (right, tr) = plate(-1), plate(1)
    shapes = [Shape("mesh", tl, left.mesh), Shape("mesh", tr, right.mesh)]
    patches, dropped = find(shapes, pose())
    assert dropped == [] and [p.type for p in patches] == [PLANE, PLANE]
    assert patches[0].position[0] < 0 < patches[1].position[0]  # sorted by position
    np.testing.assert_allclose(patches[0].normal, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(patches[1].normal, [-1, 0, 0], atol=1e-12)


def _polygon_area(points, normal):
    c = points.mean(0)
    u = unit(np.cross(normal, [1.0, 0.3, 0.1]))
    v = np.cross(normal, u)
    ang = np.arctan2((points - c) @ v, (points - c) @ u)
    xy = np.column_stack([(points - c) @ u, (points - c) @ v])[np.argsort(ang)]
    return 0.5 * abs(np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - xy[:, 1] * np.roll(xy[:, 0], -1)))


def test_partial_overlap_gives_the_clipped_rectangle():
    shape = box_shape((0.02, 0.02, 0.01))
    T = pose(t=(0.015, 0.012, A + GAP + 0.005))  # face x in [.005, .025], y in [.002, .022]
    patches, dropped = find([shape], T)
    assert dropped == [] and len(patches) == 1 and patches[0].type == PLANE
    same_points(patches[0].vertices, [[x, y, A] for x in (0.005, A) for y in (0.002, A)])
    np.testing.assert_allclose(patches[0].normal, [0, 0, -1], atol=1e-12)


def test_partial_overlap_rotated_square_gives_the_intersection_polygon():
    half = 0.012
    centre = np.array([0.016, 0.01])
    R = rot([0, 0, 1], 30)
    shape = box_shape((2 * half, 2 * half, 0.01))
    T = pose(R, (*centre, A + GAP + 0.005))
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert dropped == [] and len(patches) == 1
    p = patches[0]
    assert p.type == PLANE
    local = (p.vertices[:, :2] - centre) @ R[:2, :2]  # vertices in the link square's frame
    assert np.all(np.abs(local) <= half + 1e-9)  # inside the link face
    assert np.all(np.abs(p.vertices[:, :2]) <= A + 1e-9)  # inside the object face
    np.testing.assert_allclose(p.vertices[:, 2], A, atol=1e-12)
    same_points(p.vertices[np.all(np.isclose(np.abs(p.vertices), A), axis=1)], [[A, A, A]])
    # area against a Monte-Carlo estimate of square-in-square
    rng = np.random.default_rng(0)
    pts = rng.uniform(-A, A, size=(200_000, 2))
    inside = np.all(np.abs((pts - centre) @ R[:2, :2]) <= half, axis=1)
    assert _polygon_area(p.vertices, p.normal) == pytest.approx(inside.mean() * 4 * A * A, rel=0.02)


def tilted_plate(degrees):
    """A 3 x 3 cm plate on the cube's top, tilted about y, its low edge at GAP; and that x."""
    shape = box_shape((0.03, 0.03, 0.01))
    R = rot([0, 1, 0], degrees)
    v = shape.mesh.vertices @ R.T
    low = v[np.argmin(v[:, 2])]
    return shape, pose(R, (0.0, 0.0, A + GAP - low[2])), low[0]


def test_face_tilted_within_the_angle_tolerance_is_a_plane_clipped_to_the_tolerance_band():
    # 0.5 deg: the part of the bottom face within TOL is (TOL - GAP) / tan(0.5 deg) ~ 5.7 mm wide
    shape, T, x_low = tilted_plate(0.5)
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert dropped == [] and [p.type for p in patches] == [PLANE]
    width = (TOL - GAP) / math.tan(math.radians(0.5))
    same_points(
        patches[0].vertices,
        [[x, y, A] for x in (x_low - width, x_low) for y in (-0.015, 0.015)],
        atol=1e-8,
    )
    np.testing.assert_allclose(patches[0].normal, [0, 0, -1], atol=1e-12)


# --- point and line contacts ---------------------------------------------------------------


def test_sphere_on_a_face_is_a_point_with_the_face_normal():
    r = 0.01
    patches, dropped = find([sphere_shape(r)], pose(t=(0.003, -0.004, A + r + GAP)))
    assert dropped == [] and len(patches) == 1
    p = patches[0]
    assert p.type == POINT and p.vertices.shape == (1, 3)
    np.testing.assert_allclose(p.vertices[0], [0.003, -0.004, A], atol=1e-12)
    np.testing.assert_allclose(p.normal, [0, 0, -1], atol=1e-12)


def test_sphere_over_an_edge_touches_at_the_closest_point():
    r = 0.01
    n = unit([1, 0, 2])
    centre = np.array([A, 0.005, A]) + (r + GAP) * n
    patches, dropped = find([sphere_shape(r, origin=pose(t=centre))], pose())
    assert dropped == [] and [p.type for p in patches] == [POINT]
    np.testing.assert_allclose(patches[0].vertices[0], [A, 0.005, A], atol=1e-12)
    np.testing.assert_allclose(patches[0].normal, -n, atol=1e-9)


def test_box_corner_down_is_a_point_with_the_face_normal():
    shape = box_shape((0.01, 0.01, 0.01))
    R = trimesh.geometry.align_vectors([-1, -1, -1], [0, 0, -1])[:3, :3]
    corner = R @ [-0.005, -0.005, -0.005]
    T = pose(R, np.array([0.004, 0.002, A + GAP]) - corner)
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert dropped == [] and [p.type for p in patches] == [POINT]
    np.testing.assert_allclose(patches[0].vertices[0], [0.004, 0.002, A], atol=1e-12)
    np.testing.assert_allclose(patches[0].normal, [0, 0, -1], atol=1e-12)


@pytest.mark.parametrize("down", ["edge", "face"])
def test_cylinder_lying_on_a_face_is_a_line_over_its_length(down):
    r, length = 0.01, 0.03
    # axis along x; the vertex at local angle 0 points down; turned by half a section, a facet
    spin = 0.0 if down == "edge" else 180.0 / 24
    R = rot([0, 1, 0], 90) @ rot([0, 0, 1], spin)
    lowest = r if down == "edge" else r * math.cos(math.pi / 24)
    shape = cylinder_shape(r, length)
    T = pose(R, (0.001, 0.002, A + GAP + lowest))
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-5)
    patches, dropped = find([shape], T)
    assert dropped == [] and len(patches) == 1
    p = patches[0]
    assert p.type == LINE and p.vertices.shape == (2, 3)
    same_points(p.vertices, [[0.001 - length / 2, 0.002, A], [0.001 + length / 2, 0.002, A]])
    np.testing.assert_allclose(p.normal, [0, 0, -1], atol=1e-12)


def test_narrow_width_zero_keeps_the_thin_facet_a_plane():
    r, length = 0.01, 0.03
    R = rot([0, 1, 0], 90) @ rot([0, 0, 1], 180.0 / 24)
    T = pose(R, (0.0, 0.0, A + GAP + r * math.cos(math.pi / 24)))
    patches, _ = find_patches(
        "link", [cylinder_shape(r, length)], T, CUBE, mu=MU, tolerance=TOL, narrow_width=0.0
    )
    assert [p.type for p in patches] == [PLANE] and len(patches[0].vertices) == 4
    half = r * math.sin(math.pi / 24)  # half the facet's width
    same_points(
        patches[0].vertices,
        [[x, y, A] for x in (-length / 2, length / 2) for y in (-half, half)],
        atol=1e-9,
    )


def test_face_tilted_beyond_the_angle_tolerance_is_a_line_at_its_low_edge():
    shape, T, x_low = tilted_plate(3.0)
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert dropped == [] and [p.type for p in patches] == [LINE]
    same_points(patches[0].vertices, [[x_low, -0.015, A], [x_low, 0.015, A]])
    np.testing.assert_allclose(patches[0].normal, [0, 0, -1], atol=1e-12)


def test_object_edge_on_a_link_face_is_a_line_with_the_link_face_normal():
    ridge = CUBE.copy()
    ridge.apply_transform(pose(rot([0, 1, 0], 45)))  # top is an edge along y at z = A*sqrt2
    top = A * math.sqrt(2)
    shape = box_shape((0.06, 0.03, 0.01))
    T = pose(t=(0.0, 0.01, top + GAP + 0.005))  # face y in [-0.005, 0.025]
    patches, dropped = find([shape], T, obj=ridge)
    assert dropped == [] and [p.type for p in patches] == [LINE]
    same_points(patches[0].vertices, [[0, -0.005, top], [0, A, top]], atol=1e-9)
    np.testing.assert_allclose(patches[0].normal, [0, 0, -1], atol=1e-12)


def test_object_corner_on_a_link_face_is_a_point_with_the_link_face_normal():
    tip = CUBE.copy()
    tip.apply_transform(pose(trimesh.geometry.align_vectors([1, 1, 1], [0, 0, 1])[:3, :3]))
    top = A * math.sqrt(3)
    shape = box_shape((0.03, 0.03, 0.01))
    R = rot([0, 0, 1], 10)  # link face rotated: generic
    T = pose(R, (0.003, 0.0, top + GAP + 0.005))
    patches, dropped = find([shape], T, obj=tip)
    assert dropped == [] and [p.type for p in patches] == [POINT]
    np.testing.assert_allclose(patches[0].vertices[0], [0, 0, top], atol=1e-9)
    np.testing.assert_allclose(patches[0].normal, [0, 0, -1], atol=1e-12)


def _edge_across_edge(nu, phi_deg, gap=GAP, y=0.004):
    """A box link whose edge crosses the cube's edge (x = z = A, along y) at angle phi, in the
    plane through the edge with outward normal nu (inside the edge's normal cone)."""
    nu = unit(nu)
    w = unit(np.cross(nu, [0, 1, 0]))
    phi = math.radians(phi_deg)
    u_l = math.cos(phi) * np.array([0.0, 1.0, 0.0]) + math.sin(phi) * w
    into = -nu
    side = unit(np.cross(into, u_l))
    n1, n2 = (into + side) / math.sqrt(2), (into - side) / math.sqrt(2)  # link face normals
    R = np.column_stack([n1, n2, np.cross(n1, n2)])
    h = np.array([0.005, 0.005, 0.0])  # the link edge x = y = +h, along z
    c_o = np.array([A, y, A])
    shape = box_shape((0.01, 0.01, 0.04))
    return shape, pose(R, c_o + gap * nu - R @ h), c_o, u_l


def test_two_crossing_edges_give_a_point_with_the_cross_product_normal():
    nu = [1, 0, 2]  # not the faces' bisector
    shape, T, c_o, u_l = _edge_across_edge(nu, 60)
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert dropped == [] and [p.type for p in patches] == [POINT]
    p = patches[0]
    np.testing.assert_allclose(p.vertices[0], c_o, atol=1e-9)
    expected = unit(np.cross(u_l, [0, 1, 0]))
    expected *= -np.sign(expected @ [1, 0, 1])  # into the object
    np.testing.assert_allclose(p.normal, expected, atol=1e-9)
    np.testing.assert_allclose(p.normal, -unit(nu), atol=1e-9)
    assert abs(p.normal @ [0, 0, 1]) < 0.95 and abs(p.normal @ [1, 0, 0]) < 0.95


def _corner_towards(target, nu, spin_deg, gap=GAP):
    """A box link whose corner sits at target + gap * nu, the box extending along nu."""
    nu = unit(nu)
    R = trimesh.geometry.align_vectors([1, 1, 1], nu)[:3, :3]
    R = rot(nu, spin_deg) @ R
    shape = box_shape((0.01, 0.01, 0.01))
    corner = R @ [-0.005, -0.005, -0.005]
    return shape, pose(R, np.asarray(target) + gap * nu - corner)


def test_vertex_on_an_edge_is_dropped():
    shape, T = _corner_towards([A, 0.003, A], [1, 0, 1], 20)
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert patches == []
    assert len(dropped) == 1 and isinstance(dropped[0], DroppedContact)
    assert dropped[0].reason == "link corner on an object edge: no tangent plane"
    assert dropped[0].link == "link"
    np.testing.assert_allclose(dropped[0].position, [A, 0.003, A], atol=1e-9)


def test_vertex_on_a_vertex_is_dropped():
    shape, T = _corner_towards([A, A, A], [1, 1.2, 0.9], 25)
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert patches == [] and len(dropped) == 1
    assert "corner on an object corner" in dropped[0].reason
    np.testing.assert_allclose(dropped[0].position, [A, A, A], atol=1e-12)


def test_object_corner_on_a_link_edge_is_dropped():
    shape, T, _, _ = _edge_across_edge([1, 0, 1], 90, y=A)  # crossing over the cube's corner
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert patches == [] and len(dropped) == 1
    assert dropped[0].reason == "object corner on a link edge: no tangent plane"
    np.testing.assert_allclose(dropped[0].position, [A, A, A], atol=1e-12)


def test_parallel_edges_touching_are_dropped():
    shape, T, _, u_l = _edge_across_edge([1, 0, 2], 0)  # the link edge along the cube's edge
    np.testing.assert_allclose(u_l, [0, 1, 0], atol=1e-12)
    assert fcl_gap(shape, T) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T)
    assert patches == [] and len(dropped) == 1
    assert dropped[0].reason == "edge on a parallel edge: no tangent plane"
    np.testing.assert_allclose(dropped[0].position[[0, 2]], [A, A], atol=1e-12)


# --- nothing -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make",
    [
        lambda: (box_shape((0.005, 0.06, 0.06)), pose(t=(A + 2 * TOL + 0.0025, 0, 0))),
        lambda: (sphere_shape(0.01), pose(t=(0, 0, A + 0.01 + 2 * TOL))),
        lambda: _edge_across_edge([1, 0, 2], 60, gap=2 * TOL)[:2],
        lambda: _corner_towards([A, 0.003, A], [1, 0, 1], 20, gap=2 * TOL),
    ],
)
def test_a_link_farther_than_the_tolerance_touches_nothing(make):
    shape, T = make()
    assert find([shape], T) == ([], [])


def test_a_link_far_away_is_cheap_and_empty():
    assert find([box_shape((0.01,) * 3)], pose(t=(1.0, 0, 0))) == ([], [])


# --- non-convex object ---------------------------------------------------------------------


def l_prism(cm=0.01, height=0.01):
    """An L-shaped prism: [0,4]x[0,1] united with [0,1]x[0,4] (cm), z in [0, height]."""
    xy = np.array([(0, 0), (4, 0), (4, 1), (1, 1), (1, 4), (0, 4)], float) * cm
    n = len(xy)
    v = np.vstack([np.column_stack([xy, np.zeros(n)]), np.column_stack([xy, np.full(n, height)])])
    cap = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)]
    faces = [(n + a, n + b, n + c) for a, b, c in cap] + [(c, b, a) for a, b, c in cap]
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, n + j), (i, n + j, n + i)]
    mesh = trimesh.Trimesh(v, faces, process=True)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    assert not mesh.is_convex
    return mesh


L_PRISM = l_prism()


def test_non_convex_link_in_the_inner_corner_touches_both_walls():
    cm = 0.01
    shape = box_shape((2 * cm - GAP, 2 * cm - GAP, 0.6 * cm))
    T = pose(t=(2 * cm + GAP / 2, 2 * cm + GAP / 2, 0.5 * cm))  # x, y in [1 cm + GAP, 3 cm]
    assert fcl_gap(shape, T, L_PRISM) == pytest.approx(GAP, rel=1e-6)
    patches, dropped = find([shape], T, obj=L_PRISM)
    assert dropped == [] and [p.type for p in patches] == [PLANE, PLANE]
    by_normal = {tuple(np.round(p.normal, 9)): p for p in patches}
    assert set(by_normal) == {(-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)}
    lo, hi = cm + GAP, 3 * cm
    same_points(
        by_normal[(-1.0, 0.0, 0.0)].vertices,
        [[cm, y, z] for y in (lo, hi) for z in (0.2 * cm, 0.8 * cm)],
    )
    same_points(
        by_normal[(0.0, -1.0, 0.0)].vertices,
        [[x, cm, z] for x in (lo, hi) for z in (0.2 * cm, 0.8 * cm)],
    )


def test_non_convex_top_face_gives_the_hull_of_the_l_shaped_region():
    cm = 0.01
    shape = box_shape((2.8 * cm, 2.8 * cm, 0.5 * cm))
    T = pose(t=(1.6 * cm, 1.6 * cm, cm + GAP + 0.25 * cm))  # face x, y in [0.2, 3] cm
    patches, dropped = find([shape], T, obj=L_PRISM)
    assert dropped == [] and [p.type for p in patches] == [PLANE]
    same_points(
        patches[0].vertices,
        [
            [0.2 * cm, 0.2 * cm, cm],
            [3 * cm, 0.2 * cm, cm],
            [3 * cm, cm, cm],
            [cm, 3 * cm, cm],
            [0.2 * cm, 3 * cm, cm],
        ],
    )
    np.testing.assert_allclose(patches[0].normal, [0, 0, -1], atol=1e-12)


def test_non_convex_top_face_two_independent_regions():
    cm = 0.01
    shape = box_shape((4 * cm, 0.4 * cm, 0.5 * cm))  # a strip along x + y = 2.6 cm
    T = pose(rot([0, 0, 1], -45), (1.3 * cm, 1.3 * cm, cm + GAP + 0.25 * cm))
    patches, dropped = find([shape], T, obj=L_PRISM)
    assert dropped == [] and [p.type for p in patches] == [PLANE, PLANE]
    arms = sorted(
        (bool(np.all(p.vertices[:, 0] <= cm + 1e-9)), bool(np.all(p.vertices[:, 1] <= cm + 1e-9)))
        for p in patches
    )
    assert arms == [(False, True), (True, False)]  # one piece on each arm
    for p in patches:
        s = p.vertices[:, 0] + p.vertices[:, 1]  # inside the strip
        assert np.all(np.abs(s - 2.6 * cm) <= 0.2 * math.sqrt(2) * cm + 1e-9)


def test_sphere_in_the_inner_corner_touches_both_walls():
    cm, r = 0.01, 0.004
    c = np.array([cm + r + GAP, cm + r + GAP, 0.5 * cm])
    patches, dropped = find([sphere_shape(r, origin=pose(t=c))], pose(), obj=L_PRISM)
    assert dropped == [] and [p.type for p in patches] == [POINT, POINT]
    same_points([p.vertices[0] for p in patches], [[cm, c[1], c[2]], [c[0], cm, c[2]]])
    assert {tuple(np.round(p.normal, 12)) for p in patches} == {(-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)}


def test_palm_flat_on_the_handset_side():
    phone = trimesh.load(PHONE)
    shape = box_shape((0.01, 0.08, 0.08))
    side = phone.bounds[1, 0]
    T = pose(t=(side + GAP + 0.005, 0.0, 0.0))
    patches, dropped = find([shape], T, obj=phone)
    assert dropped == [] and [p.type for p in patches] == [PLANE]
    p = patches[0]
    np.testing.assert_allclose(p.normal, [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(p.vertices[:, 0], side, atol=1e-12)
    assert np.all(np.abs(p.vertices[:, 1:]) <= 0.04 + 1e-12)
    _, dist, _ = trimesh.proximity.closest_point(phone, p.vertices)
    np.testing.assert_allclose(dist, 0.0, atol=1e-9)  # on the handset's surface
    assert len(p.vertices) >= 4


# --- features --------------------------------------------------------------------------------


def test_features_are_the_real_ones():
    from grasp_quality.geometry.features import mesh_features

    box = mesh_features(trimesh.creation.box(extents=(1, 2, 3)), convex=True)
    assert len(box.facet_normal) == 6 and len(box.edges) == 12 and len(box.corners) == 8
    assert box.edge_convex.all() and list(box.facet_loop_len) == [4] * 6
    cyl = mesh_features(trimesh.creation.cylinder(radius=1.0, height=2.0, sections=24), True)
    assert len(cyl.facet_normal) == 26 and len(cyl.edges) == 72 and len(cyl.corners) == 48
    ell = mesh_features(L_PRISM)
    assert len(ell.facet_normal) == 8 and len(ell.edges) == 18
    assert (~ell.edge_convex).sum() == 1  # the inner vertical edge
    assert ell.facet_convex.sum() == 6  # the two L caps are not convex


def test_sharp_edges_chain_across_the_vertices_of_a_subdivided_box():
    """A box subdivided twice has 4 mesh edges along each of its 12 edges: they chain into one
    sharp edge between the box's corners, with the two faces it separates, and each of the 8
    corners has its 3 edges (the far end: the next corner) and 3 faces."""
    from grasp_quality.geometry.features import mesh_features

    mesh = trimesh.creation.box(extents=(1, 2, 3)).subdivide().subdivide()
    f = mesh_features(mesh)
    assert len(f.edges) == 12 and len(f.corners) == 8 and f.edge_convex.all()
    V = f.vertices
    assert np.all(f.edges[:, 0] < f.edges[:, 1])
    np.testing.assert_allclose(np.abs(V[f.edges]).min(axis=1), np.tile([0.5, 1.0, 1.5], (12, 1)))
    for (a, b), (fa, fb) in zip(f.edges, f.edge_facets):
        along = V[b] - V[a]
        assert np.count_nonzero(np.abs(along) > 1e-9) == 1  # along one box axis, corner to corner
        for facet in (fa, fb):
            assert abs(f.facet_normal[facet] @ along) < 1e-9
    for c, edges, facets, far in zip(f.corners, f.corner_edges, f.corner_facets, f.corner_far):
        assert sorted(edges) == sorted(i for i, e in enumerate(f.edges) if c in e)
        assert len(set(facets)) == 3 and -1 not in facets
        assert all(np.count_nonzero(np.abs(V[o] - V[c]) > 1e-9) == 1 for o in far)


# --- contract ------------------------------------------------------------------------------


def test_results_are_deterministic_and_read_only():
    (left, tl), (right, tr) = plate(-1), plate(1)
    shapes = [
        Shape("mesh", tr, right.mesh),
        Shape("mesh", tl, left.mesh),
        sphere_shape(0.005, origin=pose(t=(0, 0, A + 0.005 + GAP))),
    ]
    a, _ = find(shapes, pose())
    b, _ = find(shapes[::-1], pose())
    assert [p.type for p in a] == [POINT, PLANE, PLANE]
    for p, q in zip(a, b):
        assert p.type == q.type
        np.testing.assert_array_equal(p.vertices, q.vertices)
    with pytest.raises(ValueError):
        a[0].vertices[0, 0] = 1.0
    for p in a:
        np.testing.assert_allclose(np.linalg.norm(p.normal), 1.0)
        np.testing.assert_allclose(p.position, p.vertices.mean(0))


class _Odd:
    kind, origin, mesh, radius = "capsule", np.eye(4), None, 0.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(tolerance=0.0), "tolerance"),
        (dict(tolerance=float("nan")), "tolerance"),
        (dict(mu=-1.0), "mu"),
        (dict(pose=np.eye(3)), "4x4"),
        (dict(shapes=[_Odd()]), "capsule"),
    ],
)
def test_bad_input_is_named(kwargs, match):
    args = dict(shapes=[sphere_shape(0.01)], pose=np.eye(4), mu=MU, tolerance=TOL)
    args.update(kwargs)
    with pytest.raises(GraspInputError, match=match):
        find_patches(
            "finger", args["shapes"], args["pose"], CUBE, mu=args["mu"], tolerance=args["tolerance"]
        )


def test_clip_segments_agree_with_points_along_each_segment():
    """The vectorised clip: every sampled point of a segment is inside all its halfspaces
    exactly when its parameter lies in [t0, t1] (zero rows are padding, no constraint)."""
    from grasp_quality.geometry.polygons import clip_segments

    rng = np.random.default_rng(3)
    n, k = 200, 5
    p0, p1 = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    normals = rng.normal(size=(n, k, 3))
    normals[:, -1] = 0.0  # padding
    offsets = rng.uniform(0.0, 1.5, size=(n, k))
    offsets[:, -1] = 0.0
    t0, t1, ok = clip_segments(p0, p1, normals, offsets)
    t = np.linspace(0.0, 1.0, 2001)
    for i in range(n):
        pts = p0[i] + t[:, None] * (p1[i] - p0[i])
        inside = np.all(pts @ normals[i].T - offsets[i] <= 1e-12, axis=1)
        if not ok[i]:
            assert not inside.any(), i
            continue
        assert 0.0 <= t0[i] <= t1[i] <= 1.0
        within = (t >= t0[i] - 1e-9) & (t <= t1[i] + 1e-9)
        assert np.array_equal(inside[~within], np.zeros((~within).sum(), bool)), i
        assert inside[(t >= t0[i] + 1e-6) & (t <= t1[i] - 1e-6)].all(), i


def test_smooth_findings_group_by_facet_adjacency_like_pairwise_union():
    """The grouping of smooth findings (one vectorised pass) equals the pairwise rule: two
    findings are linked when they share a region and a facet of one is a facet of the other or
    adjacent to it; groups are the linked ones' connected components."""
    from grasp_quality.contact.patches import _linked_groups
    from grasp_quality.geometry.features import smooth_surface

    mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.03)
    surf = smooth_surface(mesh, math.radians(30.0))
    adj = surf.facet_adjacency.tocsr()
    n_facets = adj.shape[0]
    rng = np.random.default_rng(5)

    def find(parent, i):
        while parent[i] != i:
            i = parent[i]
        return i

    sizes = []
    for trial in range(20):
        n = int(rng.integers(1, 60))
        # findings on facets near one seed (4 rings): chains, clusters and loners
        near = np.array([int(rng.integers(0, n_facets))])
        for _ in range(4):
            near = np.unique(adj[near].indices)
        facets = [np.unique(rng.choice(near, size=int(rng.integers(1, 3)))) for _ in range(n)]
        region = rng.integers(0, 2, n)
        parent = list(range(n))
        for i in range(n):
            reach = set(adj[facets[i]].indices.tolist())
            for j in range(i + 1, n):
                if region[i] == region[j] and not reach.isdisjoint(facets[j].tolist()):
                    a, b = find(parent, i), find(parent, j)
                    parent[max(a, b)] = min(a, b)
        expected = np.array([find(parent, i) for i in range(n)])
        assert np.array_equal(_linked_groups(facets, region, adj), expected), trial
        sizes.append((np.bincount(expected).max(), len(np.unique(expected))))
        # without adjacency: linked by a shared element only (a finding may have none)
        facets[0] = facets[0][:0]
        parent = list(range(n))
        for i in range(n):
            for j in range(i + 1, n):
                if region[i] == region[j] and np.intersect1d(facets[i], facets[j]).size:
                    a, b = find(parent, i), find(parent, j)
                    parent[max(a, b)] = min(a, b)
        expected = np.array([find(parent, i) for i in range(n)])
        assert np.array_equal(_linked_groups(facets, region, None), expected), trial
    assert max(s for s, _ in sizes) >= 5 and max(g for _, g in sizes) >= 3  # big and many
