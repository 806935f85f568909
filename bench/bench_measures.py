"""Benchmark: the measures beyond the paper (issue 13).

1. L-infinity quality time against the number of contacts (4 to 20, 8 pyramid edges; contacts
   at random on a sphere, normals inward, mu 0.6, one grasp per count, seeded), against the L1
   quality of the same wrenches in the same process (ratio): epsilon_linf by support
   refinement from the new start and from the former one (the L1 hull), the volume estimate
   and the former estimator, with their relative standard errors.
2. Robust quality time against samples through the grasp_search node with 1 and 2 grasp_analyzer
   servers (separate processes): a 6-point grid on the handset's side face, robust measures with
   0, 4 and 8 samples per point (1 mm, 0.01 rad, 10 % friction); the evaluation phase (first
   request to last answer, from the node's summary) and its ratio to 0 samples.

    bash tools/in_env.sh python bench/bench_measures.py [--max-contacts 20] [--no-ros]
"""

import argparse
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import bench_ros
import numpy as np
from scipy.spatial import ConvexHull

from grasp_quality.wrench_space.contact_models import contact_wrench_groups
from grasp_quality.wrench_space.measures.linf import (
    epsilon_start,
    linf_epsilon,
    linf_quality,
    linf_volume_estimate,
)
from grasp_quality.wrench_space.quality import evaluate_wrenches

GRID = {
    "grid.minimum": [0.0, 0.0],
    "grid.maximum": [0.015, 0.0075],
    "grid.step": [0.0075, 0.0075],
}


def linf_scaling(counts):
    print("1. L-infinity quality time against contacts (8 edges, random contacts on a sphere)")
    print(
        "   L1: evaluate_wrenches of the same edge wrenches. eps: epsilon_linf alone (support\n"
        "   refinement from the 12 axis support points, 8 facets per round no two nearly\n"
        "   parallel), eps before: the former route (from the L1 hull, the 8 nearest facets);\n"
        "   vol: the whitened volume estimate and its relative standard error (se); vol before:\n"
        "   the former estimator (about the origin, ratio to conv(0, edges), no whitening). x L1:\n"
        "   ratios to the L1 evaluation. One process; eps and eps before agree to 1e-9."
    )
    print(
        f"   {'contacts':>8} {'L1 ms':>7} {'eps s':>6} {'x L1':>5} {'before s':>8} {'x L1':>5}"
        f" {'vol s':>6} {'x L1':>5} {'se':>6} {'before s':>8} {'se':>6}  epsilon_linf"
    )
    for n in counts:
        rng = np.random.default_rng(n)
        p = rng.normal(size=(n, 3))
        p /= np.linalg.norm(p, axis=1)[:, None]
        g = contact_wrench_groups(
            p, -p, np.full(n, 0.6), torque_origin=np.zeros(3), max_radius=1.0, cone_edges=8
        )
        w = g.reshape(-1, 6)
        t = time.perf_counter()
        evaluate_wrenches(w)
        t1 = time.perf_counter() - t
        r = linf_quality(g, volume=False)
        if r.exact:
            t = time.perf_counter()
            linf_quality(g)
            print(f"   {n:8d} {t1 * 1e3:7.1f} exact sum {time.perf_counter() - t:.2f} s")
            continue
        start = w[ConvexHull(w).vertices]
        t = time.perf_counter()
        new = linf_epsilon(g, epsilon_start(g, start))
        t2 = time.perf_counter() - t
        t = time.perf_counter()
        old = linf_epsilon(g, start, batch=8, max_cos=2.0)
        t3 = time.perf_counter() - t
        assert new[3] and old[3] and abs(new[0] - old[0]) <= 1e-9 * max(1.0, old[0])
        t = time.perf_counter()
        _, se, _ = linf_volume_estimate(g)
        t4 = time.perf_counter() - t
        t = time.perf_counter()
        _, se0, _ = linf_volume_estimate(g, whiten=0, inner=0, center=False)
        t5 = time.perf_counter() - t
        print(
            f"   {n:8d} {t1 * 1e3:7.1f} {t2:6.2f} {t2 / t1:5.0f} {t3:8.2f} {t3 / t1:5.0f}"
            f" {t4:6.2f} {t4 / t1:5.0f} {se:6.1%} {t5:8.2f} {se0:6.1%}  {new[0]:.10g}",
            flush=True,
        )


def search(names, samples, tmp, tag):
    bag = pathlib.Path(tmp) / f"bag_{tag}"
    argv = [
        bench_ros.executable("grasp_search"),
        "--ros-args",
        "--params-file",
        str(bench_ros.SEARCH_YAML),
        "-p",
        "services:=[" + ", ".join(f'"{n}"' for n in names) + "]",
        "-p",
        "in_flight:=1",
        "-p",
        f"bag_path:={bag}",
    ]
    if samples:
        argv += [
            "-p",
            'measures:=["robust_epsilon_mean", "force_closure_probability"]',
            "-p",
            f"samples:={samples}",
            "-p",
            "translation_sigma:=0.001",
            "-p",
            "rotation_sigma:=0.01",
            "-p",
            "friction_sigma:=0.1",
        ]
    for key, value in GRID.items():
        argv += ["-p", f"{key}:=[{', '.join(repr(float(v)) for v in value)}]"]
    out = subprocess.run(
        argv,
        capture_output=True,
        text=True,
        timeout=900,
        env=dict(os.environ, RCUTILS_COLORIZED_OUTPUT="0"),
    ).stdout
    m_points = re.search(r"evaluated (\d+), errors (\d+)", out)
    m_phase = re.search(r"evaluation phase ([\d.]+) s", out)
    if not (m_points and m_phase):
        raise SystemExit(f"grasp_search summary not found:\n{out}")
    return int(m_points.group(1)), int(m_points.group(2)), float(m_phase.group(1))


def robust_scaling():
    logs = tempfile.TemporaryDirectory()
    servers = []
    try:
        for ns in ("/bench_m_a", "/bench_m_b"):
            log = open(pathlib.Path(logs.name) / f"{ns.strip('/')}.log", "wb")
            servers.append(
                bench_ros.start(
                    [
                        bench_ros.executable("grasp_analyzer"),
                        "--ros-args",
                        "-r",
                        f"__ns:={ns}",
                        "--params-file",
                        str(bench_ros.ANALYZER_YAML),
                    ],
                    log,
                )
            )
        names = ["/bench_m_a/evaluate_grasp", "/bench_m_b/evaluate_grasp"]
        print("\n2. robust quality through grasp_search: 6 grid points, 1 request in flight each")
        print(f"   {'servers':>7} {'samples':>7} {'evaluated':>9} {'phase s':>8} {'vs 0':>6}")
        for used in (names[:1], names):
            base = None
            for k, samples in enumerate((0, 4, 8)):
                done, errors, phase = search(used, samples, logs.name, f"{len(used)}_{k}")
                base = base or phase
                print(
                    f"   {len(used):7d} {samples:7d} {done:9d} {phase:8.2f} {phase / base:6.1f}"
                    + (f"  ({errors} errors)" if errors else ""),
                    flush=True,
                )
        print(f"   {os.cpu_count()} cpus shared by the servers, the search node and DDS")
    finally:
        for proc in servers:
            bench_ros.stop(proc)
        logs.cleanup()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-contacts", type=int, default=20)
    ap.add_argument("--no-ros", action="store_true", help="skip part 2")
    args = ap.parse_args(argv)
    linf_scaling(range(4, args.max_contacts + 1, 4))
    if not args.no_ros:
        robust_scaling()
    return 0


if __name__ == "__main__":
    sys.exit(main())
