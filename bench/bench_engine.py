"""Benchmark: the whole engine (configuration -> pre-check -> closing -> contacts -> quality) for
the Barrett hand on the handset, over the valid points of the paper's grid (config/search.yaml).

Prints the median milliseconds per grasp, the split between closing/contacts and quality, and,
as the in-process baseline, the bare scipy ConvexHull of the same wrench matrices (the part no
implementation of the paper's measures can skip). The paper took 64 s per grasp (1 h 28 min for
82 positions on 1999 hardware), 90 % of it locating contacts. Target: <= 50 ms per grasp.

    bash tools/in_env.sh python bench/bench_engine.py [--repeats N]
"""

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

from scipy.spatial import ConvexHull

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src" / "grasp_quality_node"))
from grasp_quality.engine import OK, Engine
from grasp_quality.experiments.grid import grid_from_params
from grasp_quality.experiments.paper import search_params
from grasp_quality.wrench_space.quality import QHULL_OPTIONS

CONFIG = Path(__file__).resolve().parents[1] / "config" / "search.yaml"
PAPER_S_PER_GRASP = (88 * 60) / 82


def grid_points():
    p = search_params(CONFIG)
    grid = grid_from_params(p)
    return grid, dict(zip(p["joint_names"], p["joint_positions"]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    engine = Engine()
    grid, joints = grid_points()
    points = [
        g for g in grid if not engine.precheck("barrett", "phone", g.position, g.quaternion, joints)
    ]
    engine.evaluate("barrett", "phone", points[0].position, points[0].quaternion, joints)  # warm
    total, closing_contacts, quality, hull = [], [], [], []
    for _ in range(args.repeats):
        for g in points:
            t = time.perf_counter()
            ev = engine.evaluate("barrett", "phone", g.position, g.quaternion, joints)
            total.append(time.perf_counter() - t)
            assert ev.status == OK
            closing_contacts.append(ev.timings["closing"] + ev.timings["contacts"])
            quality.append(ev.timings["quality"])
            if len(ev.quality.wrenches) >= 7:
                t = time.perf_counter()
                ConvexHull(ev.quality.wrenches, qhull_options=QHULL_OPTIONS)
                hull.append(time.perf_counter() - t)
    ms = lambda xs: 1e3 * statistics.median(xs)
    print(
        f"python {platform.python_version()}, {os.cpu_count()} cpus, {len(points)} grid grasps "
        f"(of {len(grid)} points; the rest in collision) x {args.repeats} repeats, one thread"
    )
    print(
        f"  whole evaluate, median        {ms(total):7.1f} ms per grasp  (target <= 50 ms: "
        f"{'met' if ms(total) <= 50 else 'NOT met'})"
    )
    print(
        f"  closing + contacts, median    {ms(closing_contacts):7.1f} ms "
        f"({100 * sum(closing_contacts) / sum(total):.0f} % of the total)"
    )
    print(
        f"  quality (hull + measures)     {ms(quality):7.1f} ms "
        f"({100 * sum(quality) / sum(total):.0f} % of the total)"
    )
    print(
        f"  baseline: bare ConvexHull     {ms(hull):7.1f} ms; evaluate / hull = "
        f"{statistics.median(total) / statistics.median(hull):.2f}"
    )
    print(
        f"  the paper: {PAPER_S_PER_GRASP:.0f} s per grasp on 1999 hardware -> speed-up "
        f"{PAPER_S_PER_GRASP / statistics.median(total):.0f} x"
    )


if __name__ == "__main__":
    main()
