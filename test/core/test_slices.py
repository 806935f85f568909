"""3-D slices of closed-form hulls, empty slices and the four standard slices."""

import itertools
import math

import numpy as np
import pytest

from grasp_quality import (
    GraspInputError,
    Slice,
    evaluate_contacts,
    evaluate_wrenches,
    slice_hull,
    standard_slices,
)

CROSS = np.vstack([np.eye(6), -np.eye(6)])
CUBE = np.array(list(itertools.product([-1.0, 1.0], repeat=6)))
CUBE3 = np.array(list(itertools.product([-1.0, 1.0], repeat=3)))
TETRA = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / math.sqrt(3)


def signed_volume(s):
    """Volume enclosed by the triangles (positive only with outward winding)."""
    v = s.vertices[s.triangles]
    return np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6


def assert_outward(s):
    v = s.vertices[s.triangles]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    assert np.all(np.linalg.norm(normal, axis=1) > 1e-12)  # no degenerate triangles
    away = np.einsum("ij,ij->i", normal, v.mean(axis=1) - s.vertices.mean(axis=0))
    assert np.all(away > 0)


def same_points(a, b):
    a, b = np.round(a, 9), np.round(b, 9)
    return sorted(map(tuple, a)) == sorted(map(tuple, b))


@pytest.mark.parametrize(
    "space, fixed",
    [
        ("force", [0, 0, 0]),
        ("torque", [0, 0, 0]),
        ("force", [0.5, -0.25, 0.9]),
        ("torque", [-1.0, 0, 0]),
    ],
)
def test_cube_slice_is_the_3d_cube(space, fixed):
    s = slice_hull(evaluate_wrenches(CUBE), space, fixed)
    assert isinstance(s, Slice) and not s.empty and s.reason == ""
    assert s.space == space
    np.testing.assert_array_equal(s.fixed, fixed)
    assert same_points(s.vertices, CUBE3)
    assert s.triangles.shape == (12, 3) and s.triangles.dtype.kind == "i"
    assert signed_volume(s) == pytest.approx(8.0, rel=1e-12)
    assert_outward(s)


@pytest.mark.parametrize(
    "fixed, scale", [([0, 0, 0], 1.0), ([0.25, 0, 0], 0.75), ([0.1, -0.2, 0.3], 0.4)]
)
def test_cross_polytope_slice_is_an_octahedron(fixed, scale):
    s = slice_hull(evaluate_wrenches(CROSS), "force", fixed)
    assert not s.empty
    assert same_points(s.vertices, scale * np.vstack([np.eye(3), -np.eye(3)]))
    assert s.triangles.shape == (8, 3)
    assert signed_volume(s) == pytest.approx(4 / 3 * scale**3, rel=1e-12)
    assert_outward(s)


@pytest.mark.parametrize(
    "wrenches, space, fixed, reason",
    [
        (CUBE, "force", [2.0, 0, 0], "lies outside the hull"),  # a facet's constant constraint
        (CROSS, "force", [0.5, 0.5, 0.5], "lies outside the hull"),  # infeasible interior-point LP
        (CROSS, "torque", [0, -3, 0], "lies outside the hull"),
        (CROSS, "force", [1.0, 0, 0], "no interior"),  # touches the hull in one point
    ],
)
def test_slice_through_outside_point_is_empty(wrenches, space, fixed, reason):
    s = slice_hull(evaluate_wrenches(wrenches), space, fixed)
    assert s.empty and reason in s.reason
    assert s.vertices.shape == (0, 3) and s.triangles.shape == (0, 3)


def test_standard_slices_of_a_grasp():
    r = evaluate_contacts(TETRA, -TETRA, 0.5, max_radius=1.0)
    slices = standard_slices(r)
    assert [s.name for s in slices] == [
        "force_at_zero_torque",
        "torque_at_zero_force",
        "force_at_worst_torque",
        "torque_at_worst_force",
    ]
    assert [s.space for s in slices] == ["force", "torque", "force", "torque"]
    np.testing.assert_array_equal(slices[2].fixed, r.worst_torque)
    np.testing.assert_array_equal(slices[3].fixed, r.worst_force)
    for s in slices:
        assert not s.empty, s.reason
        assert_outward(s)
        # every slice vertex, put back into 6-D, lies in the hull and on its boundary
        free, fixed = (
            (slice(0, 3), slice(3, 6)) if s.space == "force" else (slice(3, 6), slice(0, 3))
        )
        x = np.zeros((len(s.vertices), 6))
        x[:, free], x[:, fixed] = s.vertices, s.fixed
        inside = x @ r.equations[:, :6].T + r.equations[:, 6]
        assert inside.max() < 1e-9
        np.testing.assert_allclose(inside.max(axis=1), 0, atol=1e-9)
    # the worst-case wrench lies on the boundary of both worst slices
    for s, point in ((slices[2], r.worst_force), (slices[3], r.worst_torque)):
        v = s.vertices[s.triangles]
        normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        normal /= np.linalg.norm(normal, axis=1)[:, None]
        assert np.max(np.einsum("ij,ij->i", normal, point - v[:, 0])) == pytest.approx(0, abs=1e-9)


def test_standard_slices_without_worst_wrench():
    translated = standard_slices(evaluate_wrenches(CUBE + [3, 0, 0, 0, 0, 0]))
    force = translated[0]
    assert not force.empty
    assert same_points(force.vertices, CUBE3 + [3, 0, 0])  # [2, 4] x [-1, 1]^2 at tau = 0
    assert (
        translated[1].empty and "outside the hull" in translated[1].reason
    )  # f1 = 0 not in [2, 4]
    for s in translated[2:]:
        assert s.empty and "no worst-case wrench" in s.reason
    flat = standard_slices(evaluate_contacts([[0, 0, 1]], [[0, 0, -1]], 0.5))
    assert all(s.empty and "rank 3 < 6" in s.reason for s in flat)
    assert [s.reason.split(" (")[0] for s in flat] == ["no hull"] * 2 + ["no worst-case wrench"] * 2


def test_slice_input_errors():
    r = evaluate_wrenches(CUBE)
    with pytest.raises(GraspInputError, match="space"):
        slice_hull(r, "wrench", [0, 0, 0])
    with pytest.raises(GraspInputError, match="fixed: contains NaN"):
        slice_hull(r, "force", [0, np.nan, 0])
    with pytest.raises(GraspInputError, match=r"fixed: expected shape \(3,\)"):
        slice_hull(r, "force", [0, 0])
