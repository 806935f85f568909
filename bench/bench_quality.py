"""Benchmark: grasp_quality.evaluate_contacts against the bare scipy ConvexHull on the same
wrenches.

For 3, 6, 10 and 16 contacts (evenly spread points of a randomly rotated Fibonacci sphere of radius
1, inward normals, mu = 0.5, 8 cone edges, torque origin the centre, r = 1) time the whole
``evaluate_contacts`` call (validation, cones, wrenches, rank test, hull, measures) and
``scipy.spatial.ConvexHull(result.wrenches, qhull_options=QHULL_OPTIONS)`` alone, interleaved in
one process, and print the medians and their ratio. Target: ratio <= 1.2 at 10 contacts.

    .venv/bin/python bench/bench_quality.py [--repeats N] [--seed S] [--check]

``--check`` exits with status 1 when the 10-contact ratio exceeds the target.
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
from grasp_quality import evaluate_contacts
from grasp_quality.defaults import DEFAULT_CONE_EDGES
from grasp_quality.wrench_space.quality import QHULL_OPTIONS

CONTACTS = (3, 6, 10, 16)
EDGES = DEFAULT_CONE_EDGES
MU = 0.5
TARGET = 1.2


def main(argv=None):
    args = parse(argv)
    rng = np.random.default_rng(args.seed)
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"{os.cpu_count()} cpus, {args.repeats} repeats, mu {MU}, {EDGES} edges"
    )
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
    ok = ratios[10] <= TARGET
    print(
        f"ratio at 10 contacts {ratios[10]:.3f} (target <= {TARGET}): {'met' if ok else 'NOT met'}"
    )
    return 0 if ok or not args.check else 1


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
    p.add_argument("--check", action="store_true", help="exit 1 if the 10-contact target is missed")
    return p.parse_args(argv)


if __name__ == "__main__":
    sys.exit(main())
