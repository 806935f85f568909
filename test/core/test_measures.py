"""Measures beyond the paper (issue 13), each against an independent computation or a closed
form: the L-infinity space against the hull of every edge sum, task_scale along the worst-case
direction against epsilon, gravity_resistance against a bisection of membership LPs, robust
measures with zero sigmas against the nominal epsilon, soft contacts against hand-built wrenches."""

import itertools

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from grasp_quality import GraspInputError, evaluate_contacts, evaluate_wrenches
from grasp_quality.defaults import MAX_ROBUST_SAMPLES, SOFT_TORSION_FACTOR
from grasp_quality.engine import Engine
from grasp_quality.experiments.paper import load_examples
from grasp_quality.robustness import evaluate_measured, robust_quality
from grasp_quality.wrench_space.contact_models import contact_wrench_groups
from grasp_quality.wrench_space.measures import MEASURES, compute, measure_request
from grasp_quality.wrench_space.measures.linf import (
    epsilon_start,
    linf_epsilon,
    linf_quality,
    linf_volume_estimate,
    minkowski_vertices,
)


def random_grasp(rng, n, mu=0.6):
    """n contacts on the unit sphere, normals inward."""
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    return p, -p, np.full(n, mu)


def groups_of(points, normals, mu, model="hard", r=1.0, edges=8):
    return contact_wrench_groups(
        points,
        normals,
        mu,
        torque_origin=np.zeros(3),
        max_radius=r,
        cone_edges=edges,
        contact_model=model,
    )


def enumerated_linf(groups):
    """Hull of every sum of one point (origin or an edge wrench) per contact."""
    cones = [np.vstack([np.zeros((1, 6)), g]) for g in groups]
    sums = np.array([np.sum(c, axis=0) for c in itertools.product(*cones)])
    hull = ConvexHull(sums)
    return -hull.equations[:, 6].max(), hull.volume


def in_l1(wrenches, x):
    """Membership LP: x = sum l_j w_j with l >= 0, sum l <= 1 (feasibility only)."""
    k = len(wrenches)
    lp = linprog(
        np.zeros(k),
        A_ub=np.ones((1, k)),
        b_ub=[1.0],
        A_eq=wrenches.T,
        b_eq=x,
        bounds=(0, None),
        method="highs",
    )
    return lp.status == 0


def bisect_reach(wrenches, d, hi=100.0, steps=60):
    lo = 0.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if in_l1(wrenches, mid * d) else (lo, mid)
    return lo


@pytest.mark.parametrize("n,seed", [(2, 0), (3, 1), (3, 2), (3, 3)])
def test_linf_matches_the_hull_of_every_edge_sum(n, seed):
    rng = np.random.default_rng(seed)
    # two point contacts never span torsion about the line joining them: soft ones do
    g = groups_of(*random_grasp(rng, n), "soft" if n == 2 else "hard", edges=4 if n == 3 else 6)
    assert np.linalg.matrix_rank(g.reshape(-1, 6)) == 6
    eps, vol = enumerated_linf(g)
    got = linf_quality(g)
    assert got.exact
    assert got.volume == pytest.approx(vol, rel=1e-9)
    assert got.epsilon == pytest.approx(max(eps, 0.0), abs=1e-9)
    l1 = evaluate_wrenches(g.reshape(-1, 6))  # exact volumes: the L1 space inside
    assert got.volume >= l1.volume and got.epsilon >= l1.epsilon


def test_support_refinement_and_volume_estimate_against_enumeration():
    """The routes used for large grasps, on a grasp small enough to enumerate."""
    for seed in range(50):  # the first force-closure one of these small random grasps
        g = groups_of(*random_grasp(np.random.default_rng(seed), 4), edges=3)
        eps, vol = enumerated_linf(g)
        if eps > 1e-3:
            break
    assert eps > 1e-3
    w = g.reshape(-1, 6)
    for start in (w[ConvexHull(w).vertices], epsilon_start(g, w[ConvexHull(w).vertices])):
        lower, upper, _, converged = linf_epsilon(g, start)
        assert converged and lower <= eps + 1e-9 and upper >= eps - 1e-9
        assert lower == pytest.approx(eps, abs=1e-8)
    est, rel, low = linf_volume_estimate(g)
    assert low <= vol * (1 + 1e-9) and abs(est - vol) <= 3 * rel * est


def test_volume_estimate_against_the_exact_sum():
    """The estimator used above LINF_EXACT_CANDIDATES, on 12 grasps whose sum is hulled exactly
    (hard and soft contacts, force closure or not): its exact lower bound lies between the L1
    volume and the exact one; the estimate is within 3 of its stated standard errors on most
    and within 5 on all (the stated error is somewhat optimistic: rho^6 has a heavy tail, and
    on 48 such grasps 2 were beyond 3 and none beyond 5); the former estimator (about the
    origin, ratio to conv(0, edges)) has standard errors several times larger."""
    z = []
    for n, edges, model in [(3, 8, "hard"), (4, 3, "hard"), (2, 6, "soft"), (3, 4, "soft")]:
        for seed in range(3):
            g = groups_of(*random_grasp(np.random.default_rng(100 + seed), n), model, edges=edges)
            assert np.linalg.matrix_rank(g.reshape(-1, 6)) == 6
            vol = ConvexHull(minkowski_vertices(g, limit=None)).volume
            est, rel, low = linf_volume_estimate(g)
            z.append((est - vol) / (rel * est))
            assert evaluate_wrenches(g.reshape(-1, 6)).volume <= low <= vol * (1 + 1e-9)
            with np.errstate(invalid="ignore", divide="ignore"):
                _, rel0, _ = linf_volume_estimate(g, whiten=0, inner=0, center=False)
            assert not rel0 < 2 * rel  # nan (the origin on the sum's boundary) or larger
    z = np.abs(np.array(z))
    assert np.all(z <= 5) and np.mean(z <= 3) >= 0.75


@pytest.mark.parametrize("name", ["grasp2", "grasp4", "grasp1"])
def test_epsilon_from_the_axis_start_equals_the_l1_start(paper, name):
    """epsilon_linf of the paper's grasps (6, 7 and 17 contacts x 8 edges) from the fast start
    equals the former route's (refinement from the L1 hull), both certified to 1e-9."""
    g = np.asarray(paper[name].wrench_groups)
    w = g.reshape(-1, 6)
    l1 = w[ConvexHull(w).vertices]
    fast, ref = linf_epsilon(g, epsilon_start(g, l1)), linf_epsilon(g, l1)
    assert fast[3] and ref[3]
    assert fast[0] == pytest.approx(ref[0], rel=1e-9)
    got = linf_quality(g, volume=False)
    assert got.epsilon == fast[0] > paper[name].quality.epsilon


def test_stacked_radial_programs_equal_one_program_per_direction():
    """radial_lps solves a block-diagonal stack of the radial programs: each direction's rho
    is the one its own program gives, and t u lies in the sum (checked by the support
    function: h(v) >= t u.v for every v) while a larger t does not hold for some v."""
    from grasp_quality.wrench_space.measures.linf import radial_lps, support, volume_directions

    g = groups_of(*random_grasp(np.random.default_rng(7), 6), edges=4)
    u = volume_directions(24, seed=3)
    stacked = radial_lps(g, u, chunk=10)  # uneven chunks on purpose
    alone = np.array([radial_lps(g, x[None, :], chunk=1)[0] for x in u])
    assert stacked == pytest.approx(alone, rel=1e-9, abs=1e-12)
    v = volume_directions(4000, seed=5)
    h, _ = support(g, v)
    for x, t in zip(u, stacked):
        assert np.all(h >= t * (v @ x) - 1e-9)


def test_linf_epsilon_alone_skips_the_volume_estimate():
    g = groups_of(*random_grasp(np.random.default_rng(1), 12), edges=8)
    full, alone = linf_quality(g), linf_quality(g, volume=False)
    assert not full.exact  # the large-grasp route
    assert alone.epsilon == full.epsilon and alone.volume == 0.0
    assert "volume not asked" in alone.note


@pytest.fixture(scope="module")
def engine():
    return Engine()


@pytest.fixture(scope="module")
def paper(engine):
    ex = load_examples()
    return {k: ex[k].evaluate(engine) for k in ("grasp1", "grasp2", "grasp4", "figure3")}


@pytest.mark.parametrize("name", ["grasp2", "grasp4", "figure3"])
def test_l1_space_inside_linf_space(paper, name):
    ev = paper[name]
    req = measure_request(["epsilon_l1", "volume_l1", "epsilon_linf", "volume_linf"])
    m = compute(req, ev.wrench_groups, ev.quality, ev.max_radius)
    assert m["epsilon_l1"].value == ev.quality.epsilon
    assert m["volume_l1"].value == ev.quality.volume
    assert m["epsilon_linf"].value >= m["epsilon_l1"].value
    assert m["volume_linf"].value >= m["volume_l1"].value
    assert "exact lower bound" in m["volume_linf"].note  # an estimate here: says so
    if ev.quality.force_closure:  # the L-inf space holds n times the L1 ball at most
        assert m["epsilon_linf"].value > m["epsilon_l1"].value


def test_linf_inside_on_random_grasps():
    for seed in range(2):
        g = groups_of(*random_grasp(np.random.default_rng(seed), 5), edges=4)
        l1 = evaluate_wrenches(g.reshape(-1, 6))
        linf = linf_quality(g)
        assert linf.epsilon >= l1.epsilon and linf.volume >= l1.volume


def test_task_scale_along_the_worst_direction_is_epsilon():
    p, n, mu = random_grasp(np.random.default_rng(4), 5)
    r = 0.7
    q = evaluate_contacts(p, n, mu, max_radius=r)
    assert q.force_closure
    u = q.worst_wrench / np.linalg.norm(q.worst_wrench)
    task = np.r_[u[:3], u[3:] * r]  # N, N m: torque times r
    req = measure_request(["task_scale"], task_wrenches=[task])
    got = compute(req, None, q, r)["task_scale"].value
    assert got == pytest.approx(q.epsilon, rel=1e-9)


@pytest.mark.parametrize("name", ["grasp2", "figure3"])
def test_gravity_resistance_against_a_linear_program(paper, name):
    ev = paper[name]
    req = measure_request(["gravity_resistance"], gravity_direction=[0, 0, -9.81])
    got = compute(req, ev.wrench_groups, ev.quality, ev.max_radius)["gravity_resistance"].value
    want = bisect_reach(np.asarray(ev.quality.wrenches), np.r_[0.0, 0.0, 1.0, 0, 0, 0])
    assert got == pytest.approx(want, abs=1e-6)
    if name == "figure3":  # not force closure, yet it holds the handset against gravity
        assert not ev.quality.force_closure and got > 0


def test_robust_with_zero_sigmas_is_the_nominal_epsilon_exactly(engine):
    ex = load_examples()["grasp2"]
    nominal = ex.evaluate(engine).quality.epsilon
    req = measure_request(
        ["robust_epsilon_mean", "robust_epsilon_p05", "force_closure_probability"], samples=3
    )
    m = evaluate_measured(
        engine, ex.hand, ex.object, ex.position, ex.quaternion, ex.joints, request=req
    ).measures
    assert m["robust_epsilon_mean"].value == nominal
    assert m["robust_epsilon_p05"].value == nominal
    assert m["force_closure_probability"].value == 1.0


def test_robust_samples_are_reproducible_for_a_seed(engine):
    ex = load_examples()["grasp2"]
    kw = dict(samples=2, translation_sigma=5e-4, rotation_sigma=0.01, friction_sigma=0.2)
    a = robust_quality(
        engine, ex.hand, ex.object, ex.position, ex.quaternion, ex.joints, seed=3, **kw
    )
    b = robust_quality(
        engine, ex.hand, ex.object, ex.position, ex.quaternion, ex.joints, seed=3, **kw
    )
    c = robust_quality(
        engine, ex.hand, ex.object, ex.position, ex.quaternion, ex.joints, seed=4, **kw
    )
    assert np.array_equal(a.epsilons, b.epsilons)
    assert not np.array_equal(a.epsilons, c.epsilons)


def test_soft_contacts_against_hand_built_wrenches():
    p = np.array([[0.02, 0.0, 0.01], [-0.01, 0.03, 0.0]])
    n = np.array([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    mu, r, a = np.array([0.5, 0.8]), 0.05, 5e-3
    g = groups_of(p, n, mu, "soft", r=r, edges=4)
    assert g.shape == (2, 6, 6)
    for i in range(2):
        gamma = SOFT_TORSION_FACTOR * mu[i] * a
        for k, sign in ((4, 1.0), (5, -1.0)):
            want = np.r_[n[i], (np.cross(p[i], n[i]) + sign * gamma * n[i]) / r]
            assert np.allclose(g[i, k], want, atol=1e-15)
    hard = groups_of(p, n, mu, "hard", r=r, edges=4)
    assert np.array_equal(g[:, :4], hard)


def test_two_pads_squeezing_a_sphere_are_force_closure_only_when_soft():
    """Two flat pads on a sphere touch at two antipodal points: no torsion about the squeeze
    axis with point contacts (rank 5, for any mu); soft fingers supply it."""
    p = np.array([[0.03, 0.0, 0.0], [-0.03, 0.0, 0.0]])
    n = -p / 0.03
    for mu in (0.3, 1.0, 3.0):
        hard = evaluate_wrenches(groups_of(p, n, [mu, mu], "hard", r=0.03).reshape(-1, 6))
        assert not hard.force_closure and "rank 5" in hard.reason
        soft = evaluate_wrenches(groups_of(p, n, [mu, mu], "soft", r=0.03).reshape(-1, 6))
        assert soft.force_closure and soft.epsilon > 0


def test_bad_measure_requests_name_the_field():
    with pytest.raises(GraspInputError, match=r"measures\[1\]"):
        measure_request(["epsilon_l1", "epsilon_l3"])
    with pytest.raises(GraspInputError, match="gravity_direction"):
        measure_request(["gravity_resistance"])
    with pytest.raises(GraspInputError, match="task_wrenches"):
        measure_request(["task_scale"])
    with pytest.raises(GraspInputError, match="samples"):
        measure_request(["robust_epsilon_mean"])
    with pytest.raises(GraspInputError, match="samples"):
        measure_request(["robust_epsilon_mean"], samples=MAX_ROBUST_SAMPLES + 1)
    with pytest.raises(GraspInputError, match="translation_sigma"):
        measure_request(["robust_epsilon_mean"], samples=1, translation_sigma=-1.0)
    assert measure_request([]).names == ("epsilon_l1", "volume_l1")
    assert set(MEASURES) == {
        "epsilon_l1",
        "volume_l1",
        "epsilon_linf",
        "volume_linf",
        "gravity_resistance",
        "task_scale",
        "robust_epsilon_mean",
        "robust_epsilon_p05",
        "force_closure_probability",
        "min_singular_value",
        "isotropy",
    }


def test_singular_values_against_numpy():
    p, n, mu = random_grasp(np.random.default_rng(5), 4)
    q = evaluate_contacts(p, n, mu)
    s = np.linalg.svd(q.wrenches, compute_uv=False)
    m = compute(measure_request(["min_singular_value", "isotropy"]), None, q, 1.0)
    assert m["min_singular_value"].value == pytest.approx(s[-1])
    assert m["isotropy"].value == pytest.approx(s[-1] / s[0])


TETRAHEDRON = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / np.sqrt(3)


@pytest.mark.parametrize("mu", [1e-3, 1e-6, 1e-7])
def test_linf_refinement_is_exact_relative_to_epsilon_at_low_friction(mu):
    """The refinement stops at LINF_EPSILON_RTOL of epsilon itself, not of the space's scale
    (the sum of |w| over contacts): at mu 1e-7 an absolute stop gave epsilon 5 % low. Against
    the hull of the exact Minkowski sum of the same cones."""
    groups = groups_of(TETRAHEDRON, -TETRAHEDRON, np.full(4, mu), edges=4)
    exact = -ConvexHull(minkowski_vertices(groups, None)).equations[:, 6].max()
    w = groups.reshape(-1, 6)
    lower, upper, _, converged = linf_epsilon(groups, epsilon_start(groups, w))
    assert converged and lower <= upper
    assert lower == pytest.approx(exact, rel=1e-8) and upper == pytest.approx(exact, rel=1e-8)


def test_linf_force_closure_is_the_l1_verdict():
    """Force closure is one property of both spaces: a grasp that the L1 evaluation finds force
    closure (with its tolerance, 1e-9 of the largest wrench) is force closure in L-infinity too,
    with epsilon_linf >= epsilon_l1 (the L1 space lies inside). At mu 1e-8 the L-infinity
    space's own, wider tolerance (1e-9 of the sum of |w|) said 'not force closure'."""
    for mu in (1e-8, 0.5):
        p, n = TETRAHEDRON, -TETRAHEDRON
        l1 = evaluate_contacts(p, n, mu, torque_origin=(0, 0, 0), max_radius=1.0)
        assert l1.force_closure
        groups = groups_of(p, n, np.full(4, mu))
        out = compute(measure_request(["epsilon_linf"]), groups, l1, 1.0)
        assert out["epsilon_linf"].value >= l1.epsilon * (1 - 1e-9), (mu, out["epsilon_linf"])
        assert linf_quality(groups, volume=False).epsilon > 0  # the same rule decided here


def test_gravity_and_task_reach_is_the_exact_hulls():
    """gravity_resistance and task_scale read the exact hull's planes (`hull_equations`), not
    the fast method's moved copy's (up to 3e-8 off relative on a 4-contact grasp): the default
    method and method="exact" agree to rounding, in many directions."""
    from grasp_quality.wrench_space.measures.gravity import gravity_resistance
    from grasp_quality.wrench_space.measures.task import task_scale

    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(40):
        p, n, mu = random_grasp(rng, int(rng.integers(3, 6)), float(rng.uniform(0.2, 1.0)))
        m = int(rng.integers(4, 13))
        fast = evaluate_contacts(p, n, mu, max_radius=1.0, cone_edges=m)
        exact = evaluate_contacts(p, n, mu, max_radius=1.0, cone_edges=m, method="exact")
        if not exact.force_closure or fast.method != "fast":
            continue
        checked += 1
        for g in rng.normal(size=(20, 3)):
            assert gravity_resistance(fast, g) == pytest.approx(
                gravity_resistance(exact, g), rel=1e-12
            )
        task = rng.normal(size=(3, 6))
        assert task_scale(fast, task, 1.0) == pytest.approx(task_scale(exact, task, 1.0), rel=1e-12)
    assert checked >= 5
