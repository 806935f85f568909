"""Benchmark: the quality step against the bare scipy ConvexHull on the same wrenches.

1. evaluate_wrenches (fast method, the default) and evaluate_wrenches(method="exact") against
   ``ConvexHull(W, qhull_options=QHULL_OPTIONS)`` on the real wrench sets: the valid points of
   the paper's grid (config/search.yaml, Barrett hand on the handset) and the example grasps of
   config/examples.yaml. Interleaved in one process, repeated; per set the median of each.
   Prints the ratio of the summed medians (target fast / hull <= 0.6), the largest per-set
   ratio, and the largest deviations of the fast method from the exact one (force closure must
   agree; epsilon <= 1e-12 relative, volume <= 1e-6 relative).
2. Epsilon alone (evaluate_wrenches(W, volume=False)) on 1,000-wrench sets against their bare
   hull (target <= 0.1; the full fast evaluate alongside): flat contact patches (5 fingers x 25
   contacts x 8 edges, 3 fingers x 42) and, as the hard cases, 125, 80 and 40 point contacts
   spread evenly over a sphere. There every wrench is a hull vertex and every one lies on a
   facet within 5 % of epsilon, so the search's subset must hold about half of them before its
   hull contains the epsilon ball (the vertices of the facets within 1 % of epsilon alone give a
   hull 20 % short of it): the hull of that subset alone costs about 0.13 x the bare hull at
   1,000 wrenches, the rounds that grow it add more, and below about 700 wrenches the search
   passes half of them and gives up ("gave up": the fast full hull follows, after the rounds).
3. evaluate_contacts with the sphere grasps below (the earlier table).

For 3, 6, 10 and 16 contacts (evenly spread points of a randomly rotated Fibonacci sphere of
radius 1, inward normals, mu = 0.5, 8 cone edges, torque origin the centre, r = 1) time the whole
``evaluate_contacts`` call (validation, cones, wrenches, rank test, hull, measures) and
``scipy.spatial.ConvexHull(result.wrenches, qhull_options=QHULL_OPTIONS)`` alone, interleaved in
one process, and print the medians and their ratio. Target: ratio <= 1.2 at 10 contacts.

    .venv/bin/python bench/bench_quality.py [--repeats N] [--seed S] [--check] [--quick]

``--check`` exits with status 1 when a target is missed; ``--quick`` skips part 2.
"""

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial import ConvexHull

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src" / "grasp_quality_node"))
from grasp_quality import evaluate_contacts, evaluate_wrenches
from grasp_quality.defaults import DEFAULT_CONE_EDGES
from grasp_quality.engine import Engine
from grasp_quality.experiments.paper import paper_wrench_sets
from grasp_quality.wrench_space.quality import QHULL_OPTIONS

SEARCH = Path(__file__).resolve().parents[1] / "config" / "search.yaml"
FAST_TARGET = 0.6
ALONE_TARGET = 0.1

CONTACTS = (3, 6, 10, 16)
EDGES = DEFAULT_CONE_EDGES
MU = 0.5
TARGET = 1.2


def main(argv=None):
    args = parse(argv)
    rng = np.random.default_rng(args.seed)
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"{os.cpu_count()} cpus, one process"
    )
    ok = real_sets_part(max(3, args.repeats // 8))
    if not args.quick:
        ok = epsilon_alone_part(rng) and ok
    print(f"3. evaluate_contacts, sphere grasps: {args.repeats} repeats, mu {MU}, {EDGES} edges")
    print(
        f"{'contacts':>8} {'wrenches':>8} {'facets':>7} {'hull ms':>9} {'evaluate ms':>11} "
        f"{'ratio':>6} {'fc':>3}"
    )
    ratios = {}
    for n in CONTACTS:
        points = sphere_points(n) @ random_rotation(rng).T
        hull_s, eval_s, result = measure(points, -points, args.repeats)
        ratios[n] = eval_s / hull_s
        print(
            f"{n:>8} {len(result.wrenches):>8} {len(result.equations):>7} {hull_s * 1e3:>9.3f} "
            f"{eval_s * 1e3:>11.3f} {ratios[n]:>6.3f} {'yes' if result.force_closure else 'no':>3}"
        )
    met = ratios[10] <= TARGET
    print(
        f"ratio at 10 contacts {ratios[10]:.3f} (target <= {TARGET}): {'met' if met else 'NOT met'}"
    )
    return 0 if (ok and met) or not args.check else 1


def real_wrench_sets():
    """{name: (k, 6) wrenches} of the paper grid's valid points and of the example grasps."""
    return paper_wrench_sets(Engine(), SEARCH)


def interleaved(calls, repeats):
    """Median seconds of each callable, run in turn (rotating the order) ``repeats`` times."""
    times = [[] for _ in calls]
    for i in range(repeats + 1):
        for j in range(len(calls)):
            k = (i + j) % len(calls)
            t0 = time.perf_counter()
            calls[k]()
            times[k].append(time.perf_counter() - t0)
    return [statistics.median(t[1:]) for t in times]  # the first round warms up


def real_sets_part(repeats):
    sets = real_wrench_sets()
    n_grid = sum(name.startswith("grid") for name in sets)
    print(
        f"1. real wrench sets: {n_grid} valid paper-grid points + {len(sets) - n_grid} example "
        f"grasps ({min(map(len, sets.values()))}-{max(map(len, sets.values()))} wrenches), "
        f"{repeats} repeats interleaved"
    )
    tot = np.zeros(3)
    worst_ratio, worst_name, d_eps, d_vol, fallbacks, agree = 0.0, "", 0.0, 0.0, 0, True
    for name, w in sets.items():
        hull, fast, exact = interleaved(
            [
                lambda w=w: ConvexHull(w, qhull_options=QHULL_OPTIONS),
                lambda w=w: evaluate_wrenches(w),
                lambda w=w: evaluate_wrenches(w, method="exact"),
            ],
            repeats,
        )
        tot += (hull, fast, exact)
        if fast / hull > worst_ratio:
            worst_ratio, worst_name = fast / hull, name
        f, e = evaluate_wrenches(w), evaluate_wrenches(w, method="exact")
        agree &= f.force_closure == e.force_closure
        fallbacks += f.method != "fast"
        if e.force_closure:
            d_eps = max(d_eps, abs(f.epsilon - e.epsilon) / e.epsilon)
        if e.volume > 0:
            d_vol = max(d_vol, abs(f.volume - e.volume) / e.volume)
    ratio = tot[1] / tot[0]
    met = ratio <= FAST_TARGET and agree and d_eps <= 1e-12 and d_vol <= 1e-6
    print(
        f"   summed medians: bare hull {tot[0] * 1e3:.1f} ms, fast evaluate {tot[1] * 1e3:.1f} ms, "
        f"exact evaluate {tot[2] * 1e3:.1f} ms"
    )
    print(
        f"   fast / hull {ratio:.3f} (target <= {FAST_TARGET}: {'met' if met else 'NOT met'}); "
        f"exact / hull {tot[2] / tot[0]:.3f}; largest per-set fast / hull {worst_ratio:.2f} "
        f"({worst_name})"
    )
    print(
        f"   fast vs exact: force closure {'identical' if agree else 'DIFFERS'}, epsilon "
        f"<= {d_eps:.1e} rel, volume <= {d_vol:.1e} rel; {fallbacks} of {len(sets)} fell back "
        f"to exact"
    )
    return met


def patch_grasp(rng, fingers, per, radius=0.2):
    """Wrenches of ``fingers`` flat patches of ``per`` contacts each (unit sphere, inward)."""
    points, normals = [], []
    for c in sphere_points(fingers) @ random_rotation(rng).T:
        u = np.cross(c, [0.3, 0.5, 0.8])
        u /= np.linalg.norm(u)
        v = np.cross(c, u)
        r = radius * np.sqrt(rng.uniform(0, 1, per))
        a = rng.uniform(0, 2 * np.pi, per)
        points.append(c + r[:, None] * (np.cos(a)[:, None] * u + np.sin(a)[:, None] * v))
        normals.append(np.repeat(-c[None], per, axis=0))
    p, n = np.vstack(points), np.vstack(normals)
    return np.array(evaluate_contacts(p, n, MU, cone_edges=EDGES).wrenches)


def epsilon_alone_part(rng):
    print("2. epsilon alone (volume=False) on 1,000-wrench sets, one run each (the hull takes s)")
    print(
        f"   {'set':34} {'k':>5} {'hull s':>7} {'alone s':>7} {'ratio':>6} {'search':>7} agree "
        f"{'fast s':>7} {'ratio':>6}"
    )
    cases = [
        ("patches 5 fingers x 25 contacts", patch_grasp(rng, 5, 25)),
        ("patches 3 fingers x 42 contacts", patch_grasp(rng, 3, 42)),
    ]
    for n in (125, 80, 40):  # every wrench a hull vertex, every facet near the nearest one
        p = sphere_points(n) @ random_rotation(rng).T
        hard = np.array(evaluate_contacts(p, -p, MU, cone_edges=EDGES).wrenches)
        cases.append((f"{n} point contacts on a sphere", hard))
    met = True
    for i, (name, w) in enumerate(cases):
        alone_s, hull_s, fast_s = interleaved(
            [
                lambda w=w: evaluate_wrenches(w, volume=False),
                lambda w=w: ConvexHull(w, qhull_options=QHULL_OPTIONS),
                lambda w=w: evaluate_wrenches(w),
            ],
            1,
        )
        a, e = evaluate_wrenches(w, volume=False), evaluate_wrenches(w, method="exact")
        same = a.force_closure == e.force_closure and (
            not e.force_closure or abs(a.epsilon - e.epsilon) <= 1e-12 * e.epsilon
        )
        if i < 2:
            met &= alone_s / hull_s <= ALONE_TARGET and same
        print(
            f"   {name:34} {len(w):>5} {hull_s:7.2f} {alone_s:7.3f} {alone_s / hull_s:6.3f} "
            f"{'gave up' if a.equations is not None else 'yes':>7} {'yes' if same else 'NO':>5} "
            f"{fast_s:7.3f} {fast_s / hull_s:6.3f}"
        )
    print(
        f"   patch sets: ratio <= {ALONE_TARGET} {'met' if met else 'NOT met'}; the sphere "
        f"sets: see the module docstring"
    )
    return met


def measure(points, normals, repeats):
    """Median seconds of ConvexHull(wrenches) and of evaluate_contacts, interleaved."""
    result = evaluate_contacts(points, normals, MU, cone_edges=EDGES)
    wrenches = np.array(result.wrenches)
    hull_t, eval_t = [], []
    for i in range(repeats + 2):
        for which in (0, 1) if i % 2 else (1, 0):
            t0 = time.perf_counter()
            if which == 0:
                ConvexHull(wrenches, qhull_options=QHULL_OPTIONS)
            else:
                evaluate_contacts(points, normals, MU, cone_edges=EDGES)
            (hull_t if which == 0 else eval_t).append(time.perf_counter() - t0)
    return statistics.median(hull_t[2:]), statistics.median(eval_t[2:]), result  # drop warm-up


def sphere_points(n):
    """(n, 3) evenly spread unit vectors (Fibonacci sphere)."""
    z = 1 - (2 * np.arange(n) + 1) / n
    phi = np.pi * (3 - np.sqrt(5)) * np.arange(n)
    rho = np.sqrt(1 - z * z)
    return np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])


def random_rotation(rng):
    """A random (3, 3) rotation matrix."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def parse(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=41)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    p.add_argument("--quick", action="store_true", help="skip the 1,000-wrench part")
    return p.parse_args(argv)


if __name__ == "__main__":
    sys.exit(main())
