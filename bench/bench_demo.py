"""Benchmark: the whole `make demo` workload, timed by phase.

The workload: the grid search of config/search.yaml (the grasp_search node, every request through
the evaluate_grasp service of a grasp_analyzer node in another process) plus the paper's example
grasps of config/examples.yaml through the same service; no figures. Printed:

* per phase: closing and contacts, quality, the rest of the engine (configuration, pre-check),
  from an in-process `Engine.evaluate` of the same configurations (its `timings`), and the ROS
  overhead = service round trip minus the server's engine time (GraspQuality.compute_time):
  per example call, and for the grid the search node's wall time minus its pre-check and the
  server's engine time;
* grid points per second, and the time the paper's 82 valid positions would take at that rate
  (target: under 5 s of wall time here);
* the speed-up over the paper's 1 h 28 min for its 82 positions (on 1999 hardware).

    bash tools/in_env.sh python bench/bench_demo.py

Needs the built workspace (bash tools/setup.sh). Its own ROS domain (unless ROS_DOMAIN_ID is
set), localhost only; the bag goes to a temporary directory.
"""

import os
import pathlib
import platform
import shutil
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import nodes  # sets the ROS isolation on import, before rclpy loads

from grasp_quality.engine import Engine
from grasp_quality.experiments import paper
from grasp_quality.experiments.grid import grid_from_params
from grasp_quality.status import RecordStatus

TARGET_SECONDS = 5.0  # the paper's 82-position grid, wall time


def search_params():
    """config/search.yaml's ros__parameters, dotted names."""
    return paper.search_params(nodes.CONFIG / "search.yaml")


def in_process_phases(records, examples):
    """Engine.evaluate of the grid's evaluated points and the examples, in this process:
    (phase -> seconds summed, evaluations, seconds of the whole loop)."""
    p = search_params()
    grid = grid_from_params(p)
    joints = dict(zip(p["joint_names"], (float(v) for v in p["joint_positions"])))
    engine = Engine()
    engine.load(p["hand"], p["object"])
    for ex in examples.values():
        engine.load(ex.hand, ex.object)
    jobs = [
        (p["hand"], p["object"], grid[r["index"]].position, grid[r["index"]].quaternion, joints)
        for r in records
        if r["status"] == RecordStatus.EVALUATED
    ]
    jobs += [
        (ex.hand, ex.object, ex.position, ex.quaternion, ex.joints) for ex in examples.values()
    ]
    phases = {}
    t = time.perf_counter()
    for job in jobs:
        ev = engine.evaluate(*job)
        for k, v in ev.timings.items():
            phases[k] = phases.get(k, 0.0) + v
    return phases, len(jobs), time.perf_counter() - t


def run_workload(servers, examples, scratch, *, with_examples=True):
    """The grid search over `servers` grasp_analyzer processes (and the examples through the
    first one's service): a dict of the measurements."""
    out = {"servers": servers}
    t0 = time.perf_counter()
    analyzers = [
        nodes.AnalyzerProcess(
            scratch / f"analyzer{k}.log", namespace=f"bench{k}" if servers > 1 else ""
        )
        for k in range(servers)
    ]
    names = [a.service for a in analyzers]
    client = None
    try:
        client = nodes.ExampleClient(names[0])
        if not client.wait(60.0, analyzers, names[1:]):
            raise nodes.RunError("grasp_analyzer did not start:\n" + analyzers[0].output()[-2000:])
        out["setup"] = time.perf_counter() - t0
        bag = scratch / f"bag{servers}"
        code, out["process"], output, lines = nodes.run_search(
            bag, scratch / f"search{servers}.log", services=names
        )
        out["timeline"] = nodes.search_timeline(lines)
        if code != 0:
            raise nodes.RunError(f"grasp_search exited with {code}:\n{output[-2000:]}")
        out["calls"] = []
        for ex in examples.values() if with_examples else ():
            response, rtt = client.call(ex.hand, ex.object, ex.position, ex.quaternion, ex.joints)
            if not response.success:
                raise nodes.RunError(f"{ex.name}: {response.message}")
            out["calls"].append((ex.name, rtt, response.quality.compute_time))
    finally:
        if client is not None:
            client.close()
        for a in analyzers:
            a.stop()
    out["records"] = nodes.read_search_bag(bag)
    own = nodes.search_wall_time(output)
    if not own or own[2] is None:
        raise nodes.RunError(
            "the search node's summary has no wall time or evaluation phase:\n" + output[-2000:]
        )
    out["wall"], out["precheck"], out["phase"] = own
    evaluated = [r for r in out["records"] if r["status"] == RecordStatus.EVALUATED]
    out["evaluated"] = len(evaluated)
    out["engine"] = sum(r["compute_time"] for r in evaluated)
    return out


def main():
    examples = paper.load_examples(nodes.CONFIG / "examples.yaml")
    scratch = pathlib.Path(tempfile.mkdtemp(prefix="bench_demo_"))
    try:
        one = run_workload(1, examples, scratch)
        two = run_workload(2, examples, scratch, with_examples=False)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    records = one["records"]
    phases, n_jobs, loop = in_process_phases(records, examples)
    engine_total = sum(phases.values())

    def share(x):
        return f"{x:7.3f} s  {100 * x / engine_total:5.1f} %"

    print(
        f"bench_demo: the `make demo` workload on {platform.node()} ({os.cpu_count()} cores, "
        f"Python {platform.python_version()})"
    )
    print(
        f"  workload: the grid of config/search.yaml ({len(records)} points, "
        f"{one['evaluated']} valid and evaluated, {len(records) - one['evaluated']} skipped by "
        f"the pre-check) + {len(examples)} example grasps through evaluate_grasp"
    )
    print(
        f"  set-up: analyzer start until its service is up {one['setup']:.2f} s (1 server), "
        f"{two['setup']:.2f} s (2 servers)"
    )
    print()
    print(
        f"Engine phases (in-process Engine.evaluate of the same {n_jobs} configurations, summed):"
    )
    print(
        f"  closing and contacts  {share(phases.get('closing', 0) + phases.get('contacts', 0))}"
        f"   (closing {phases.get('closing', 0):.3f} s, contacts "
        f"{phases.get('contacts', 0):.3f} s)"
    )
    print(f"  quality               {share(phases.get('quality', 0))}")
    other = engine_total - sum(phases.get(k, 0) for k in ("closing", "contacts", "quality"))
    print(f"  configuration + pre-check {other:5.3f} s  {100 * other / engine_total:5.1f} %")
    print(
        f"  engine total          {engine_total:7.3f} s  ({1000 * engine_total / n_jobs:.1f} ms "
        "per configuration)"
    )
    print()
    print("ROS overhead (service round trip minus the server's engine time):")
    calls = one["calls"]
    overhead = [rtt - engine for _, rtt, engine in calls]
    print(
        f"  examples: {len(calls)} calls, round trips {sum(c[1] for c in calls):.3f} s, server "
        f"engine {sum(c[2] for c in calls):.3f} s -> overhead {sum(overhead):.3f} s (median "
        f"{1000 * statistics.median(overhead):.1f} ms per call)"
    )
    for name, rtt, engine in calls:
        print(
            f"    {name:<8} round trip {1000 * rtt:7.1f} ms, engine {1000 * engine:7.1f} ms, "
            f"overhead {1000 * (rtt - engine):6.1f} ms"
        )
    grid_overhead = one["phase"] - one["engine"]
    print(
        f"  grid, 1 server: evaluation phase {one['phase']:.2f} s (first request to last "
        f"answer) - server engine {one['engine']:.2f} s = {grid_overhead:.2f} s for "
        f"{one['evaluated']} requests ({1000 * grid_overhead / max(one['evaluated'], 1):.1f} ms "
        "each)"
    )
    print()
    print("Grid search wall time (the search node's process, from its log and summary):")
    per_paper = paper.PAPER_SEARCH_SECONDS / paper.PAPER_GRID_VALID
    status = 1
    for run in (one, two):
        tl = run["timeline"]
        start = tl["started"] if tl["started"] is not None else 0.0
        finished = tl["finished"] if tl["finished"] is not None else run["process"]
        waiting = max(finished - (tl["prechecked"] or start) - run["phase"], 0.0)
        exit_ = run["process"] - finished
        fixed = run["process"] - run["phase"]
        rate = run["evaluated"] / run["phase"]
        projected = fixed + paper.PAPER_GRID_VALID / rate
        ok = projected < TARGET_SECONDS
        status = 0 if ok else status
        print(
            f"  {run['servers']} server{'s' if run['servers'] > 1 else ''}: start-up (imports, "
            f"models, bag) {start:.2f} s + pre-check {run['precheck']:.2f} s + waiting for "
            f"the server{'s' if run['servers'] > 1 else ''} (discovery) {waiting:.2f} s + "
            f"evaluation {run['phase']:.2f} s + exit {exit_:.2f} s = {run['process']:.2f} s "
            f"(the node's own wall time {run['wall']:.2f} s)"
        )
        print(
            f"     {run['evaluated']} positions evaluated at {rate:.1f} positions/s; "
            f"{len(run['records']) / run['process']:.1f} grid points/s over the whole process "
            f"({len(run['records'])} points, pre-checked collisions included)"
        )
        print(
            f"     the paper's {paper.PAPER_GRID_VALID} positions: "
            f"{paper.PAPER_GRID_VALID / rate:.2f} s of evaluation + this run's "
            f"{fixed:.2f} s of fixed costs = {projected:.2f} s wall (target < "
            f"{TARGET_SECONDS:g} s: {'PASS' if ok else 'FAIL'})"
        )
        print(
            f"     speed-up over the paper (1 h 28 min for {paper.PAPER_GRID_VALID} positions, "
            f"on 1999 hardware): {per_paper * rate:,.0f} x per position "
            f"({per_paper:.1f} s vs {1000 / rate:.0f} ms), "
            f"{paper.PAPER_SEARCH_SECONDS / projected:,.0f} x for the whole 82-position search"
        )
    print("Search overhead (issue 14: wall <= 1.25 x engine / servers; 2 servers >= 1.8 x one):")
    for run in (one, two):
        per_server = run["engine"] / run["servers"]
        closed = run["timeline"]["finished"] or run["process"]
        print(
            f"  {run['servers']} server{'s' if run['servers'] > 1 else ' '}: engine time of the "
            f"evaluated points {run['engine']:.2f} s / {run['servers']} = {per_server:.2f} s; "
            f"process start to bag closed {closed:.2f} s = {closed / per_server:.2f} x (target "
            f"1.25 x: {'met' if closed <= 1.25 * per_server else 'NOT met'}); the node's own "
            f"wall {run['wall']:.2f} s = {run['wall'] / per_server:.2f} x; evaluation phase "
            f"{run['phase']:.2f} s = {run['phase'] / per_server:.2f} x"
        )
    speedup = (one["timeline"]["finished"] or one["process"]) / (
        two["timeline"]["finished"] or two["process"]
    )
    print(
        f"  2 servers vs 1: start to bag closed {speedup:.2f} x, evaluation phase "
        f"{one['phase'] / two['phase']:.2f} x (target 1.8 x: "
        f"{'met' if speedup >= 1.8 else 'NOT met'}; other engineers' processes share the 2 cores)"
    )
    return status


if __name__ == "__main__":
    # a benchmark reports; with --check it also fails (exit 1) when the 5 s target is missed
    status = main()
    sys.exit(status if "--check" in sys.argv[1:] else 0)
