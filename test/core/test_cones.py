"""Friction cone edges and contact wrenches: closed-form values and input errors."""

import numpy as np
import pytest

from grasp_quality import GraspInputError, contact_wrenches, friction_cone_edges


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


NORMALS = unit([[0, 0, 1], [1, 0, 0], [0, -1, 0], [1, 2, 3], [-0.3, 0.1, -0.9]])


def test_shape_unit_normal_component_and_half_angle():
    mu = 0.4
    f = friction_cone_edges(NORMALS, mu, edges=8)
    assert f.shape == (5, 8, 3)
    normal_part = np.einsum("nmk,nk->nm", f, NORMALS)
    np.testing.assert_allclose(normal_part, 1.0, rtol=0, atol=1e-15)
    tangential = f - normal_part[..., None] * NORMALS[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=2), mu, rtol=0, atol=1e-15)
    angle = np.arccos(normal_part / np.linalg.norm(f, axis=2))
    np.testing.assert_allclose(angle, np.arctan(mu), rtol=0, atol=1e-12)


def test_edges_evenly_spaced_right_handed():
    m = 7
    f = friction_cone_edges(NORMALS, 1.0, edges=m)
    t = f - NORMALS[:, None, :]  # unit tangential parts, mu = 1
    step = np.einsum("nmk,nmk->nm", t, np.roll(t, -1, axis=1))
    np.testing.assert_allclose(step, np.cos(2 * np.pi / m), rtol=0, atol=1e-14)
    # j -> j+1 turns counter-clockwise about n: (t_j x t_j+1) . n = sin(2 pi / m)
    turn = np.einsum("nmk,nk->nm", np.cross(t, np.roll(t, -1, axis=1)), NORMALS)
    np.testing.assert_allclose(turn, np.sin(2 * np.pi / m), rtol=0, atol=1e-14)


def test_deterministic_basis_known_values():
    # n = z: least aligned axis is x (first on the tie), t1 = z x x = y, t2 = z x y = -x
    f = friction_cone_edges([[0, 0, 1]], 0.5, edges=4)
    expected = [[0, 0.5, 1], [-0.5, 0, 1], [0, -0.5, 1], [0.5, 0, 1]]
    np.testing.assert_allclose(f[0], expected, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(
        friction_cone_edges(NORMALS, 0.3), friction_cone_edges(NORMALS, 0.3)
    )


def test_frictionless_contact_repeats_its_normal():
    f = friction_cone_edges(NORMALS[:2], [0.0, 0.6], edges=8)
    assert f.shape == (2, 8, 3)
    np.testing.assert_array_equal(f[0], np.repeat(NORMALS[:1], 8, axis=0))
    assert np.ptp(f[1], axis=0).max() > 1.0  # the frictional contact's edges differ


def test_per_contact_mu_and_normalised_normals():
    f = friction_cone_edges([[0, 0, 2.0], [0, 3.0, 0]], [0.2, 0.7])
    np.testing.assert_allclose(np.linalg.norm(f[0] - [0, 0, 1], axis=1), 0.2, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(f[1] - [0, 1, 0], axis=1), 0.7, atol=1e-15)


@pytest.mark.parametrize(
    "normals, mu, edges, match",
    [
        ([[0, 0, np.nan]], 0.5, 8, "normals: contains NaN"),
        ([[0, 0, 1]], np.inf, 8, "mu: contains NaN or infinite"),
        ([[0, 0, 1]], -0.1, 8, "mu: friction coefficients must be >= 0"),
        ([[0, 0, 1]], [0.1, 0.2], 8, r"mu: expected a scalar or shape \(1,\)"),
        ([[0, 0, 0]], 0.5, 8, "normals: normal 0 has length"),
        ([0, 0, 1], 0.5, 8, r"normals: expected shape \(k, 3\)"),
        ([[0, 0, 1]], 0.5, 2, "cone_edges"),
        ([[0, 0, 1]], 0.5, 8.0, "cone_edges"),
    ],
)
def test_cone_input_errors(normals, mu, edges, match):
    with pytest.raises(GraspInputError, match=match):
        friction_cone_edges(normals, mu, edges)


def test_contact_wrenches_values_and_grouping():
    points = np.array([[2.0, 0, 0], [0, 0, 3.0]])
    normals = unit([[-1, 0, 0], [0, 0, -1]])
    edges = friction_cone_edges(normals, 0.5, edges=4)
    origin = np.array([0.0, 0.0, 1.0])
    w = contact_wrenches(points, edges, origin, 4.0)
    assert w.shape == (8, 6)
    for i in range(2):
        for j in range(4):
            row = w[4 * i + j]
            np.testing.assert_array_equal(row[:3], edges[i, j])
            np.testing.assert_allclose(
                row[3:], np.cross(points[i] - origin, edges[i, j]) / 4.0, rtol=0, atol=1e-15
            )
    # hand-computed: contact 0, edge 0 = (-1, 0, 0) + 0.5 * t1 with t1 = n x y = (0, 0, -1)
    np.testing.assert_allclose(w[0], [-1, 0, -0.5, 0, 2.0 / 4, 0], atol=1e-15)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(max_radius=0.0), "max_radius"),
        (dict(max_radius=-1.0), "max_radius"),
        (dict(max_radius=np.nan), "max_radius"),
        (dict(torque_origin=[0, 0]), "torque_origin"),
        (dict(points=[[0, 0, 1], [0, 0, 2]]), "edges: 1 contacts but points has 2"),
        (dict(points=[[0, np.inf, 1]]), "points: contains NaN"),
    ],
)
def test_contact_wrench_input_errors(kwargs, match):
    args = dict(
        points=[[0, 0, 1]],
        edges=friction_cone_edges([[0, 0, -1]], 0.5),
        torque_origin=[0, 0, 0],
        max_radius=1.0,
    )
    args.update(kwargs)
    with pytest.raises(GraspInputError, match=match):
        contact_wrenches(**args)
