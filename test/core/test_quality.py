"""Quality measures against closed-form hulls, invariances, degenerate sets and an independent
LP."""

import dataclasses
import itertools
import math

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import QhullError

import grasp_quality.wrench_space.quality as quality
from grasp_quality import GraspInputError, QualityResult, evaluate_contacts, evaluate_wrenches

CROSS = np.vstack([np.eye(6), -np.eye(6)])  # conv{+-e_i}
CUBE = np.array(list(itertools.product([-1.0, 1.0], repeat=6)))  # [-1, 1]^6
TETRA = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / math.sqrt(3)
METHODS = ["fast", "exact"]
#: The fast method's volume is its perturbed hull's (module docstring: within about delta * area).
VOLUME_RTOL = {"exact": 1e-12, "fast": 1e-8}


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def ray_length(wrenches, u):
    """Independent LP: the largest t with t u in conv(wrenches)."""
    k = len(wrenches)
    a_eq = np.vstack([np.column_stack([wrenches.T, -u]), np.r_[np.ones(k), 0.0]])
    lp = linprog(
        np.r_[np.zeros(k), -1.0],
        A_eq=a_eq,
        b_eq=np.r_[np.zeros(6), 1.0],
        bounds=[(0, None)] * (k + 1),
        method="highs",
    )
    assert lp.status == 0, lp.message
    return lp.x[-1]


@pytest.mark.parametrize("method", METHODS)
def test_cross_polytope(method):
    r = evaluate_wrenches(CROSS, method=method)
    assert r.force_closure and r.reason == "" and r.method == method
    assert r.epsilon == pytest.approx(1 / math.sqrt(6), rel=1e-13)
    assert r.volume == pytest.approx(2**6 / math.factorial(6), rel=VOLUME_RTOL[method])
    # the nearest facet is one of the 64 facets sum(s_i x_i) = 1: worst wrench = s / 6
    np.testing.assert_allclose(np.abs(r.worst_wrench), 1 / 6, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(r.worst_force, r.worst_wrench[:3])
    np.testing.assert_array_equal(r.worst_torque, r.worst_wrench[3:])
    assert r.equations.shape[1] == 7


@pytest.mark.parametrize("method", METHODS)
def test_cube(method):
    r = evaluate_wrenches(CUBE, method=method)
    assert r.force_closure
    assert r.epsilon == pytest.approx(1.0, rel=1e-13)
    assert r.volume == pytest.approx(64.0, rel=VOLUME_RTOL[method])
    np.testing.assert_allclose(np.sort(np.abs(r.worst_wrench)), [0, 0, 0, 0, 0, 1], atol=1e-14)


@pytest.mark.parametrize("shift", [[3, 0, 0, 0, 0, 0], [0, 0, 0, 0, -1.5, 0.5]])
@pytest.mark.parametrize("method", METHODS)
def test_translated_set_not_force_closure_volume_unchanged(shift, method):
    r = evaluate_wrenches(CUBE + shift, method=method)
    assert not r.force_closure
    assert r.epsilon == 0.0 and r.worst_wrench is None and r.worst_force is None
    assert r.volume == pytest.approx(64.0, rel=VOLUME_RTOL[method])
    assert "outside the hull" in r.reason
    assert r.equations is not None


def test_origin_on_boundary_is_not_force_closure():
    r = evaluate_wrenches(CROSS + np.eye(6)[0])  # the vertex -e_1 moves to the origin
    assert not r.force_closure and r.epsilon == 0.0
    assert "boundary" in r.reason
    assert r.volume == pytest.approx(2**6 / math.factorial(6), rel=1e-12)


def unit_rows(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=1)[:, None]


def sphere_grasp(points=TETRA, mu=0.5, radius=1.0, centre=(0.0, 0.0, 0.0), **kwargs):
    centre = np.asarray(centre)
    return evaluate_contacts(
        centre + radius * points, -points, mu, torque_origin=centre, max_radius=radius, **kwargs
    )


@pytest.mark.parametrize("method", METHODS)
def test_rotation_invariance(method):
    rng = np.random.default_rng(3)
    p = rng.normal(size=(5, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    base = sphere_grasp(p, mu=0.6, method=method)
    assert base.force_closure
    for _ in range(3):
        rot = random_rotation(rng)
        w = base.wrenches
        r = evaluate_wrenches(np.hstack([w[:, :3] @ rot.T, w[:, 3:] @ rot.T]), method=method)
        assert r.epsilon == pytest.approx(base.epsilon, rel=1e-11)
        assert r.volume == pytest.approx(base.volume, rel=max(1e-11, 2 * VOLUME_RTOL[method]))
    # a map that is not a rotation of both parts changes epsilon (the test can fail)
    w = base.wrenches
    assert evaluate_wrenches(np.hstack([w[:, :3], 2 * w[:, 3:]])).epsilon != pytest.approx(
        base.epsilon, rel=1e-3
    )


@pytest.mark.parametrize("s", [1e-3, 0.37, 250.0])
def test_scale_invariance(s):
    centre = np.array([0.1, -0.2, 0.05])
    base = sphere_grasp(TETRA, mu=0.5, radius=0.04, centre=centre)
    scaled = sphere_grasp(TETRA, mu=0.5, radius=0.04 * s, centre=centre * s)
    assert base.force_closure and scaled.force_closure
    assert scaled.epsilon == pytest.approx(base.epsilon, rel=1e-12)
    assert scaled.volume == pytest.approx(base.volume, rel=1e-11)
    # default r = max |points - origin| scales too
    p = centre * s + 0.04 * s * TETRA
    assert evaluate_contacts(p, -TETRA, 0.5, torque_origin=centre * s).epsilon == pytest.approx(
        base.epsilon, rel=1e-12
    )


def test_torque_scale_is_one_over_r():
    a = sphere_grasp(radius=1.0)
    b = evaluate_contacts(TETRA, -TETRA, 0.5, max_radius=2.0)
    np.testing.assert_array_equal(b.wrenches[:, :3], a.wrenches[:, :3])
    np.testing.assert_allclose(b.wrenches[:, 3:], a.wrenches[:, 3:] / 2, rtol=0, atol=1e-16)
    assert b.epsilon < a.epsilon * 0.99  # torques halved: the hull is thinner in torque


@pytest.mark.parametrize(
    "points, normals, mu, reason",
    [
        ([[1, 0, 0], [-1, 0, 0]], [[-1, 0, 0], [1, 0, 0]], 0.8, "rank 5 < 6"),  # two hard contacts
        ([[0, 0, 1]], [[0, 0, -1]], 1.0, "rank 3 < 6"),  # one contact
        # four frictionless contacts in the xy plane, normals in the plane: only (fx, fy, tau_z)
        (
            [[1, 0.3, 0], [-1, -0.3, 0], [0.3, 1, 0], [-0.3, -1, 0]],
            [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]],
            0.0,
            "rank 3 < 6",
        ),
        ([], [], 0.5, "no contacts"),
    ],
)
def test_degenerate_contact_sets(points, normals, mu, reason):
    r = evaluate_contacts(points, normals, mu)
    assert not r.force_closure and r.epsilon == 0.0 and r.volume == 0.0
    assert r.worst_wrench is None and r.equations is None
    assert reason in r.reason
    assert r.wrenches.shape == (8 * len(points), 6)


def test_coplanar_frictional_contacts_on_one_face():
    """Contacts on one face, one normal: full linear rank, but every edge has n . f = 1, so the
    wrenches lie in a hyperplane that misses the origin (a flat hull)."""
    p = [[0.5, 0, 0], [-0.5, 0.5, 0], [-0.5, -0.5, 0], [0.1, 0.2, 0]]
    r = evaluate_contacts(p, [[0, 0, 1]] * 4, 0.5, max_radius=1.0)
    assert np.linalg.matrix_rank(r.wrenches) == 6
    assert not r.force_closure and r.epsilon == 0.0 and r.volume == 0.0
    assert "hyperplane missing the origin" in r.reason


def test_full_rank_one_sided_grasp_keeps_volume():
    """Two faces of a box pushed from the same side (+z): a 6-D hull that misses the origin."""
    p = [[0.5, 0, 0], [-0.5, 0.5, 0], [-0.5, -0.5, 0], [0, 0, 0.5], [0.2, 0.1, 0.5]]
    n = unit_rows([[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 1, 1], [1, 0, 1]])
    r = evaluate_contacts(p, n, 0.3, max_radius=1.0)
    assert not r.force_closure and r.epsilon == 0.0 and r.worst_wrench is None
    assert r.volume > 1e-6 and "outside the hull" in r.reason


@pytest.mark.parametrize(
    "wrenches, reason",
    [
        (np.zeros((0, 6)), "no wrenches"),
        (CROSS[:6], "only 6 wrenches"),
        (
            np.hstack([np.ones((10, 1)), np.vstack([np.eye(5), -np.eye(5)])]),
            "hyperplane",
        ),  # flat, misses 0
        (np.zeros((8, 6)), "rank 0 < 6"),
        # two hard contacts perturbed far below the rank tolerance
        (
            evaluate_contacts([[1, 0, 0], [-1, 0, 0]], [[-1, 0, 0], [1, 0, 0]], 0.8).wrenches
            + 1e-13 * np.random.default_rng(0).normal(size=(16, 6)),
            "rank 5 < 6",
        ),
    ],
)
def test_degenerate_wrench_sets(wrenches, reason):
    r = evaluate_wrenches(wrenches)
    assert not r.force_closure and r.epsilon == 0.0 and r.volume == 0.0 and r.worst_wrench is None
    assert reason in r.reason


def test_qhull_error_becomes_degenerate_result(monkeypatch):
    def fail(points, **options):
        raise QhullError("QH6154 Qhull precision error: Initial simplex is flat\nmore")

    monkeypatch.setattr(quality, "ConvexHull", fail)
    r = evaluate_wrenches(CUBE)
    assert not r.force_closure and r.epsilon == 0.0 and r.volume == 0.0
    assert (
        r.reason
        == "not force closure: Qhull failed: QH6154 Qhull precision error: Initial simplex is flat"
    )


@pytest.mark.parametrize(
    "points, normals, mu, origin, radius",
    [
        (TETRA, -TETRA, 0.5, (0, 0, 0), 1.0),  # four contacts on a sphere
        (
            np.vstack([np.eye(3), -np.eye(3)]),
            -np.vstack([np.eye(3), -np.eye(3)]),  # cube face centres
            0.3,
            (0, 0, 0),
            math.sqrt(3),
        ),
        (
            [[1, 0, 0], [-0.5, 0.866, 0.0], [-0.5, -0.866, 0.0]],  # three on a sphere's equator
            [[-1, 0, 0], [0.5, -0.866, 0.0], [0.5, 0.866, 0.0]],
            0.6,
            (0, 0, 0),
            1.0,
        ),
    ],
)
def test_classic_force_closure_grasp_against_lp(points, normals, mu, origin, radius):
    r = evaluate_contacts(points, normals, mu, torque_origin=origin, max_radius=radius)
    assert r.force_closure and r.reason == ""
    w = r.wrenches
    # each wrench checked independently: a force on its contact's cone boundary (unit normal
    # component, tangential part of length mu) and its torque (d x f) / r by np.cross
    n = np.asarray(normals, float) / np.linalg.norm(normals, axis=1)[:, None]
    m = len(w) // len(n)
    f, tau = w[:, :3], w[:, 3:]
    n_rows = np.repeat(n, m, axis=0)
    d_rows = np.repeat(np.asarray(points, float) - np.asarray(origin, float), m, axis=0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", f, n_rows), 1.0, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(f - n_rows, axis=1), mu, rtol=1e-12)
    np.testing.assert_allclose(tau, np.cross(d_rows, f) / radius, atol=1e-12)
    u = r.worst_wrench / np.linalg.norm(r.worst_wrench)
    assert np.linalg.norm(r.worst_wrench) == pytest.approx(r.epsilon, rel=1e-13)
    # the hull touches the ball along u: support function and the LP ray length both equal epsilon
    assert np.max(w @ u) == pytest.approx(r.epsilon, rel=1e-10)
    assert ray_length(w, u) == pytest.approx(r.epsilon, rel=1e-7)
    # every other direction reaches at least epsilon; +-e_i all reach > 0 (force closure)
    rng = np.random.default_rng(1)
    for v in np.vstack([np.eye(6), -np.eye(6), rng.normal(size=(20, 6))]):
        assert ray_length(w, v / np.linalg.norm(v)) >= r.epsilon * (1 - 1e-7)


@pytest.mark.parametrize("method", METHODS)
def test_frictionless_contact_contributes_its_normal_alone(method):
    p = np.vstack([TETRA, [[0, 0, 1]]])
    n = -p
    mu = [0.5, 0.5, 0.5, 0.5, 0.0]
    r = evaluate_contacts(p, n, mu, method=method)
    assert r.wrenches.shape == (40, 6)
    single = evaluate_wrenches(r.wrenches[:33], method=method)  # 4 x 8 cone wrenches + the normal
    assert r.epsilon == pytest.approx(single.epsilon, rel=1e-12)
    assert r.volume == pytest.approx(single.volume, rel=2 * VOLUME_RTOL[method])
    np.testing.assert_array_equal(r.wrenches[32:], np.repeat(r.wrenches[32:33], 8, axis=0))


def test_rows_grouped_by_contact_in_input_order():
    p = np.vstack([TETRA, [[0, 0, 1]]])
    r = evaluate_contacts(p, -p, 0.4, cone_edges=5, max_radius=2.0)
    assert r.wrenches.shape == (25, 6)
    for i in range(5):
        alone = evaluate_contacts(p[i : i + 1], -p[i : i + 1], 0.4, cone_edges=5, max_radius=2.0)
        np.testing.assert_array_equal(r.wrenches[5 * i : 5 * i + 5], alone.wrenches)


def test_result_is_frozen_and_read_only():
    w = CROSS.copy()
    r = evaluate_wrenches(w)
    assert isinstance(r, QualityResult)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.epsilon = 2.0
    for a in (r.wrenches, r.equations, r.worst_wrench):
        with pytest.raises(ValueError):
            a[0] = 1.0
    assert w.flags.writeable  # the caller's array is left alone
    assert "epsilon=0.408" in repr(r) and "equations" not in repr(r)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: evaluate_wrenches(np.full((8, 6), np.nan)), "wrenches: contains NaN or infinite"),
        (
            lambda: evaluate_wrenches(np.ones((8, 5))),
            r"wrenches: expected shape \(k, 6\), got \(8, 5\)",
        ),
        (lambda: evaluate_wrenches("abc"), "wrenches: not a numeric array"),
        (lambda: evaluate_contacts([[0, 0, np.nan]], [[0, 0, -1]], 0.5), "points: contains NaN"),
        (lambda: evaluate_contacts([[0, 0, 1]], [[0, np.inf, -1]], 0.5), "normals: contains NaN"),
        (lambda: evaluate_contacts([[0, 0, 1]], [[0, 0, -1]], np.nan), "friction: contains NaN"),
        (
            lambda: evaluate_contacts([[0, 0, 1]], [[0, 0, -1]], [0.5, 0.5]),
            r"friction: expected a scalar or shape \(1,\)",
        ),
        (
            lambda: evaluate_contacts([[0, 0, 1]], [[0, 0, -1]], -0.5),
            "friction: friction coefficients must be >= 0",
        ),
        (
            lambda: evaluate_contacts([[0, 0, 1]], [[0, 0, -1]], 0.5, torque_origin=[0, np.nan, 0]),
            "torque_origin: contains NaN",
        ),
        (
            lambda: evaluate_contacts([[0, 0, 1]], [[0, 0, -1]], 0.5, max_radius=np.inf),
            "max_radius",
        ),
        (
            lambda: evaluate_contacts([[0, 0, 1]], [[0, 0, -1], [0, 0, 1]], 0.5),
            "normals: 2 rows but points has 1",
        ),
        (lambda: evaluate_contacts([[0, 0, 1]], [[0, 0, -1]], 0.5, cone_edges=2), "cone_edges"),
    ],
)
def test_bad_input_raises_named_error(call, match):
    with pytest.raises(GraspInputError, match=match):
        call()
