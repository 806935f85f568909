"""The fast quality method and epsilon alone against the exact method (the reference), on random
wrench sets and on the real wrench sets of the paper's grid and example grasps."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree

import grasp_quality.wrench_space.quality as quality
from grasp_quality import GraspInputError, evaluate_contacts, evaluate_wrenches
from grasp_quality.engine import Engine
from grasp_quality.experiments.paper import paper_wrench_sets

EPS_RTOL = 1e-12  # the bound on epsilon
VOL_RTOL = 1e-6  # the bound on volume
SEARCH = Path(__file__).resolve().parents[2] / "config" / "search.yaml"


def assert_same(w):
    """Fast (with and without volume) against exact on one wrench set; returns both."""
    exact = evaluate_wrenches(w, method="exact")
    fast = evaluate_wrenches(w)
    alone = evaluate_wrenches(w, volume=False)
    assert exact.method == "exact"
    for r in (fast, alone):
        assert r.force_closure == exact.force_closure, (r.reason, exact.reason)
        assert r.epsilon == pytest.approx(exact.epsilon, rel=EPS_RTOL, abs=0)
        assert r.reason.split(":")[0] == exact.reason.split(":")[0]
        if exact.force_closure:
            # the worst wrench lies on the exact hull's boundary: on a facet of it
            eq = exact.equations
            assert np.max(eq[:, :6] @ r.worst_wrench + eq[:, 6]) == pytest.approx(0, abs=1e-12)
            assert np.linalg.norm(r.worst_wrench) == pytest.approx(exact.epsilon, rel=EPS_RTOL)
        else:
            assert r.worst_wrench is None and r.epsilon == 0.0
    assert fast.volume == pytest.approx(exact.volume, rel=VOL_RTOL, abs=0)
    if np.isnan(alone.volume):  # the search answered: no hull of everything
        assert alone.equations is None and alone.method == "fast"
    else:  # small set or the search gave up: the full hull's volume
        assert alone.volume == pytest.approx(exact.volume, rel=VOL_RTOL, abs=0)
    if fast.equations is not None:
        # every original wrench inside the fast equations up to the perturbation; the exact
        # equations on request
        s = np.max(np.linalg.norm(w, axis=1))
        assert np.max(w @ fast.equations[:, :6].T + fast.equations[:, 6]) <= 1e-9 * s
        assert_same_halfspaces(fast.hull_equations(), exact.equations, s)
    return exact, fast


def assert_same_halfspaces(a, b, s, rtol=1e-9):
    """Two Qhull listings of one hull: every plane of each is a plane of the other (normal and
    offset within ``rtol``, offsets in units of ``s``). Not row for row: Qhull's merging of
    near-coplanar facets, and so how many simplices a merged facet is listed as, can differ
    between two runs on the same wrenches (seen in CI: 18,572 against 18,580 rows), and a
    facet through nearly coplanar wrenches can tilt by ~1e-11 (moves of one ulp do that here).
    The fast method's own, perturbed, equations are ~1 away by this measure."""
    scale = np.array([1.0] * 6 + [1.0 / s])
    ta, tb = cKDTree(a * scale), cKDTree(b * scale)
    assert np.max(tb.query(a * scale)[0]) <= rtol
    assert np.max(ta.query(b * scale)[0]) <= rtol


def sphere_points(rng, n):
    p = rng.normal(size=(n, 3))
    return p / np.linalg.norm(p, axis=1)[:, None]


@pytest.mark.parametrize("seed", range(40))
def test_random_point_contact_grasps(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 9))
    p = sphere_points(rng, n) * rng.uniform(0.5, 2.0, (n, 1))
    normals = -sphere_points(rng, n) * 0.3 - p / np.linalg.norm(p, axis=1)[:, None]
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    mu = rng.uniform(0.0, 1.0, n)
    edges = int(rng.integers(3, 10))
    w = np.array(evaluate_contacts(p, normals, mu, cone_edges=edges).wrenches)
    assert_same(w)


@pytest.mark.parametrize("seed", range(20))
def test_random_general_and_translated_sets(seed):
    rng = np.random.default_rng(100 + seed)
    w = rng.normal(size=(int(rng.integers(7, 80)), 6)) * rng.uniform(0.01, 100.0)
    assert_same(w)
    assert_same(w + rng.normal(size=6) * np.abs(w).max() * 0.5)  # often not force closure


def test_origin_on_the_boundary_and_a_vertex_at_the_origin():
    cross = np.vstack([np.eye(6), -np.eye(6)])
    assert not assert_same(cross + np.eye(6)[0])[0].force_closure  # -e_1 moved to the origin
    cube = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T
    assert not assert_same(cube + np.eye(6)[2])[0].force_closure  # a facet through the origin
    assert assert_same(np.vstack([cross, np.zeros((1, 6))]))[0].force_closure


def test_duplicates_and_interior_points():
    rng = np.random.default_rng(5)
    cross = np.vstack([np.eye(6), -np.eye(6)])
    inner = rng.uniform(-1, 1, (30, 6)) / 12  # inside the cross polytope (1-norm < 1)
    assert assert_same(np.vstack([cross, cross, inner]))[0].force_closure


def patch_grasp(rng, fingers, per, radius=0.2, mu=0.5, edges=8):
    """Wrenches of ``fingers`` flat patches of ``per`` contacts each on the unit sphere."""
    centres = sphere_points(rng, fingers)
    points, normals = [], []
    for c in centres:
        u = np.cross(c, [0.3, 0.5, 0.8])
        u /= np.linalg.norm(u)
        v = np.cross(c, u)
        r = radius * np.sqrt(rng.uniform(0, 1, per))
        a = rng.uniform(0, 2 * np.pi, per)
        points.append(c + r[:, None] * (np.cos(a)[:, None] * u + np.sin(a)[:, None] * v))
        normals.append(np.repeat(-c[None], per, axis=0))
    p, n = np.vstack(points), np.vstack(normals)
    return np.array(evaluate_contacts(p, n, mu, cone_edges=edges).wrenches)


@pytest.mark.parametrize("seed", range(4))
def test_epsilon_alone_search_on_patch_sets(seed, monkeypatch):
    """The expanding-polytope search (sets of >= SEARCH_MIN_WRENCHES candidate vertices; here
    lowered so that sets whose exact hull is quick take it)."""
    monkeypatch.setattr(quality, "SEARCH_MIN_WRENCHES", 60)
    rng = np.random.default_rng(200 + seed)
    w = patch_grasp(rng, 3 + seed % 2, 9 if seed % 2 == 0 else 7)
    assert len(quality._vertex_candidates(w)) >= quality.SEARCH_MIN_WRENCHES
    assert_same(w)
    alone = evaluate_wrenches(w, volume=False)
    assert alone.method == "fast" and alone.equations is None and np.isnan(alone.volume)
    shifted = w + 0.6 * np.abs(w).max() * sphere_points(rng, 1)[0].repeat(2)
    assert_same(shifted)


@pytest.mark.parametrize("seed", range(6))
def test_epsilon_alone_search_on_round_point_contact_sets(seed, monkeypatch):
    """The search where it is hardest: point contacts spread evenly over a sphere, every wrench
    a hull vertex and every facet near the nearest one (the search needs most wrenches; here
    allowed up to 95 % of them, so that it answers instead of giving up)."""
    monkeypatch.setattr(quality, "SEARCH_MIN_WRENCHES", 60)
    monkeypatch.setattr(quality, "SEARCH_MAX_FRACTION", 0.95)
    rng = np.random.default_rng(400 + seed)
    n = 16 + 4 * (seed % 3)
    z = 1 - (2 * np.arange(n) + 1) / n
    phi = np.pi * (3 - np.sqrt(5)) * np.arange(n)
    even = np.column_stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z])
    p = even @ np.linalg.qr(rng.normal(size=(3, 3)))[0].T
    w = np.array(evaluate_contacts(p, -p, 0.5, cone_edges=6 + seed % 3).wrenches)
    assert len(quality._vertex_candidates(w)) == len(w)  # nothing to set aside
    assert_same(w)
    alone = evaluate_wrenches(w, volume=False)
    assert alone.method == "fast" and alone.equations is None and np.isnan(alone.volume)


@pytest.mark.parametrize("seed", range(6))
def test_set_aside_wrenches_are_never_hull_vertices(seed):
    rng = np.random.default_rng(300 + seed)
    w = patch_grasp(rng, 3, 6 + seed)
    w = np.vstack([w, w[: 5 * seed]])  # and some duplicates
    kept = quality._vertex_candidates(w)
    assert len(kept) < len(w)  # the patches' inner points and the duplicates went
    # every wrench set aside lies in the hull of those kept (Qhull's own vertex list is no
    # reference here: it keeps points within 2e-16 of a facet that are well inside their group)
    eq = ConvexHull(w[kept], qhull_options=quality.QHULL_OPTIONS).equations
    aside = np.delete(w, kept, axis=0)
    s = np.max(np.linalg.norm(w, axis=1))
    assert np.max(aside @ eq[:, :6].T + eq[:, 6]) <= 1e-13 * s
    assert_same(w)


@pytest.fixture(scope="module")
def real_sets():
    """The wrench sets of the paper grid's valid points and of the example grasps."""
    return paper_wrench_sets(Engine(), SEARCH)


def test_real_sets_of_the_paper_grid_and_examples(real_sets):
    grid = [k for k in real_sets if k.startswith("grid")]
    assert len(grid) >= 20 and "grasp1" in real_sets
    both = {name: assert_same(w) for name, w in real_sets.items()}
    closure = [exact.force_closure for exact, _ in both.values()]
    assert any(closure) and not all(closure)
    # the fast method itself answered (no fall-back to the exact one) for most of them
    assert sum(fast.method == "fast" for _, fast in both.values()) >= 0.8 * len(both)


def test_method_is_checked():
    with pytest.raises(GraspInputError, match="method"):
        evaluate_wrenches(np.eye(6), method="joggle")
    with pytest.raises(GraspInputError, match="method"):
        evaluate_contacts(np.zeros((1, 3)), [[0, 0, 1]], 0.5, method=None)
