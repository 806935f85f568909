"""Benchmark: the grid search's overhead (issue 14, item 3), measured in one run.

For the paper grid (config/search.yaml, 25 evaluated points) and the larger grid
(config/search_large.yaml, 91 evaluated), with 1 and 2 grasp_analyzer processes:

* the action server `grasp_search_server` (already running, its servers discovered and warmed
  by a one-point goal): wall time from the goal sent to the result received (the bag is closed
  before the result is sent);
* the one-shot `grasp_search` process: wall time from the process start to its summary (printed
  after the bag is closed), start-up and discovery included.

Each against the engine time of the evaluated points divided by the servers: the sum of the
servers' GraspQuality.compute_time of the recorded answers (and, for reference, an in-process
Engine.evaluate of the same points on an idle core). Printed: the ratios (target <= 1.25 x),
the 2-vs-1 speed-up (target >= 1.8 x) and the absolute times. Also the CPU seconds of the
search node and of the servers per goal, and the least wall time that CPU allows on 2 idle
cores (`cpu_floor`): with 2 servers the search node's CPU (pre-check, records, bag, DDS) shares
the 2 cores with them, which bounds both the ratio and the speed-up from below the targets
when that CPU is a large part of the servers'. The 2 cores are shared by the two
servers, the search node, DDS and this client (and, on the project machine, other engineers'
work: the load average is printed), so the speed-up has a ceiling below 2: it is measured too,
twice: a pure Python loop, and the engine's own work (Engine.evaluate of the large grid's
points in 2 processes at once, no ROS), which also feels what the two processes share besides
the cores (caches, memory bandwidth).

    bash tools/in_env.sh python bench/bench_search.py [--repeats 3]

Needs the built workspace (bash tools/setup.sh). Its own ROS domain (unless ROS_DOMAIN_ID is
set), localhost only; bags go to a temporary directory.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import nodes  # sets the ROS isolation on import, before rclpy loads
import rclpy
from rclpy.action import ActionClient

from grasp_quality.engine import Engine
from grasp_quality.experiments import paper
from grasp_quality.experiments.grid import grid_from_params
from grasp_quality.installed import executable
from grasp_quality.status import RecordStatus
from grasp_quality_msgs.action import SearchGrasps

GRIDS = {"paper": nodes.CONFIG / "search.yaml", "large": nodes.CONFIG / "search_large.yaml"}
TARGET_RATIO, TARGET_SPEEDUP = 1.25, 1.8


def goal_of(params: dict, bag: pathlib.Path, **over) -> SearchGrasps.Goal:
    p = {**params, **over}
    g = SearchGrasps.Goal(hand=p["hand"], object=p["object"], bag_path=str(bag))
    pos, o = g.base_pose.position, g.base_pose.orientation
    pos.x, pos.y, pos.z = (float(v) for v in p["base_position"])
    o.x, o.y, o.z, o.w = (float(v) for v in p["base_orientation"])
    g.coordinates = list(p["grid.coordinates"])
    g.minimum = [float(v) for v in p["grid.minimum"]]
    g.maximum = [float(v) for v in p["grid.maximum"]]
    g.step = [float(v) for v in p["grid.step"]]
    g.joints.name = list(p["joint_names"])
    g.joints.position = [float(v) for v in p["joint_positions"]]
    return g


class SearchServerProcess(nodes.AnalyzerProcess):
    """grasp_search_server in its own process group (AnalyzerProcess's start and stop)."""

    def __init__(self, log_path, services, bag_dir):  # AnalyzerProcess's fields, its argv
        self.log_path = pathlib.Path(log_path)
        self._log = open(self.log_path, "wb")
        argv = [
            str(executable("grasp_search_server")),
            "--ros-args",
            "--params-file",
            str(nodes.CONFIG / "search_server.yaml"),
            "-p",
            "services:=[" + ", ".join(f'"{s}"' for s in services) + "]",
            "-p",
            f"bag_directory:={bag_dir}",
        ]
        self.popen = subprocess.Popen(
            argv,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of process `pid` so far (/proc)."""
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def spin_until(node, future, timeout):
    end = time.monotonic() + timeout
    while not future.done():
        rclpy.spin_once(node, timeout_sec=0.01)
        if time.monotonic() > end:
            raise nodes.RunError("no answer from the action server")
    return future.result()


def run_goal(node, client, goal, timeout=300.0):
    """(result, seconds from sending the goal to receiving the result)."""
    t = time.perf_counter()
    handle = spin_until(node, client.send_goal_async(goal), timeout)
    if not handle.accepted:
        raise nodes.RunError("goal rejected")
    result = spin_until(node, handle.get_result_async(), timeout).result
    seconds = time.perf_counter() - t
    if not result.success:
        raise nodes.RunError(f"search failed: {result.message}")
    return result, seconds


def engine_time(records) -> tuple[float, int]:
    ev = [r for r in records if r["status"] == RecordStatus.EVALUATED]
    return sum(r["compute_time"] for r in ev), len(ev)


def in_process_engine(params, records) -> float:
    """Engine.evaluate of the evaluated points, in this process (seconds)."""
    grid = grid_from_params(params)
    joints = dict(zip(params["joint_names"], (float(v) for v in params["joint_positions"])))
    engine = Engine()
    engine.load(params["hand"], params["object"])
    t = time.perf_counter()
    for r in records:
        if r["status"] == RecordStatus.EVALUATED:
            p = grid[r["index"]]
            engine.evaluate(params["hand"], params["object"], p.position, p.quaternion, joints)
    return time.perf_counter() - t


def summarize(records):
    """The search's result, to check every run gives the same: statuses and the best grasp."""
    best = max((r for r in records if r["force_closure"]), key=lambda r: r["epsilon"], default=None)
    return (
        tuple((r["index"], r["status"]) for r in records),
        None if best is None else (best["index"], round(best["epsilon"], 12)),
    )


def measure(servers, repeats, scratch, node):
    """{grid: {'action': [(wall, engine, evaluated, records)], 'oneshot': [...]}}"""
    tag = f"s{servers}"
    analyzers = [
        nodes.AnalyzerProcess(scratch / f"analyzer_{tag}_{k}.log", namespace=f"bench{tag}{k}")
        for k in range(servers)
    ]
    names = [a.service for a in analyzers]
    search_server = None
    client = None
    out = {g: {"action": [], "oneshot": []} for g in GRIDS}
    try:
        search_server = SearchServerProcess(scratch / f"server_{tag}.log", names, scratch)
        client = ActionClient(node, SearchGrasps, "/search_grasps")
        end = time.monotonic() + 60
        while not client.server_is_ready():
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() > end or not search_server.alive():
                raise nodes.RunError(
                    "grasp_search_server did not start:\n" + search_server.output()
                )
        # warm-up: a one-point goal per server (discovery of the servers, first requests)
        paper_p = paper.search_params(GRIDS["paper"])
        for k in range(2):
            one = {"grid.minimum": [0.03, 0.0], "grid.maximum": [0.03 + 0.015 * servers, 0.0]}
            run_goal(node, client, goal_of(paper_p, scratch / f"warm_{tag}_{k}", **one))
        for grid, path in GRIDS.items():
            params = paper.search_params(path)
            for k in range(repeats):
                bag = scratch / f"action_{tag}_{grid}_{k}"
                pids = [search_server.popen.pid] + [a.popen.pid for a in analyzers]
                cpu0 = [cpu_seconds(pid) for pid in pids]
                _, wall = run_goal(node, client, goal_of(params, bag))
                cpu = [cpu_seconds(pid) - c for pid, c in zip(pids, cpu0)]
                records = nodes.read_search_bag(bag)
                out[grid]["action"].append(
                    (wall, *engine_time(records), records, cpu[0], sum(cpu[1:]))
                )
            for k in range(repeats):
                bag = scratch / f"oneshot_{tag}_{grid}_{k}"
                code, seconds, output, lines = nodes.run_search(
                    bag, scratch / f"oneshot_{tag}_{grid}_{k}.log", path, services=names
                )
                if code != 0:
                    raise nodes.RunError(f"grasp_search exited with {code}:\n{output[-2000:]}")
                closed = nodes.search_timeline(lines)["finished"] or seconds
                records = nodes.read_search_bag(bag)
                out[grid]["oneshot"].append((closed, *engine_time(records), records))
    finally:
        if client is not None:
            client.destroy()
        if search_server is not None:
            search_server.stop()
        for a in analyzers:
            a.stop()
    return out


CORES = 2


def cpu_floor(servers: int, node_cpu: float, servers_cpu: float) -> float:
    """Least wall time of a search whose processes took these CPU seconds, on CORES idle
    cores: each server's share runs on one core at a time, and all of it on CORES."""
    return max(servers_cpu / servers, (node_cpu + servers_cpu) / min(CORES, servers + 1))


def parallelism(code: str | None = None):
    """Throughput of 2 CPU-bound processes at once relative to 1 (2.0 on 2 idle cores).

    code : the work of each process (Python source that prints its seconds; default a pure
    Python loop). Each process prints "ready" after its set-up and starts when told, so only
    the work itself runs side by side."""
    code = code or (
        "import sys, time\nprint('ready', flush=True)\nsys.stdin.readline()\n"
        "t = time.perf_counter()\ns = 0\nfor i in range(3 * 10**6): s += i\n"
        "print(time.perf_counter() - t)"
    )

    def run(n):
        procs = [
            subprocess.Popen(
                [sys.executable, "-c", code],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            for _ in range(n)
        ]
        for p in procs:
            if p.stdout.readline().strip() != "ready":
                raise nodes.RunError("parallelism check: a process failed to start")
        for p in procs:
            p.stdin.write("go\n")
            p.stdin.flush()
        return max(float(p.communicate()[0]) for p in procs)

    one = statistics.median([run(1), run(1)])
    two = statistics.median([run(2), run(2)])
    return 2 * one / two


#: each process evaluates the large grid's collision-free points in process (Engine.evaluate)
ENGINE_WORK = f"""
import sys, time
sys.path.insert(0, {str(ROOT / "bench")!r})
from bench_search import GRIDS
from grasp_quality.engine import Engine
from grasp_quality.experiments import paper
from grasp_quality.experiments.grid import grid_from_params
p = paper.search_params(GRIDS["large"])
grid = grid_from_params(p)
joints = dict(zip(p["joint_names"], (float(v) for v in p["joint_positions"])))
e = Engine()
e.load(p["hand"], p["object"])
points = [grid[i] for i in range(len(grid))]
points = [
    g for g in points if not e.precheck(p["hand"], p["object"], g.position, g.quaternion, joints)
]
for g in points[:5]:
    e.evaluate(p["hand"], p["object"], g.position, g.quaternion, joints)
print("ready", flush=True)
sys.stdin.readline()
t = time.perf_counter()
for g in points:
    e.evaluate(p["hand"], p["object"], g.position, g.quaternion, joints)
print(time.perf_counter() - t)
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="searches per grid, mode and servers")
    args = ap.parse_args(argv)
    load = os.getloadavg()
    print(
        f"bench_search: grid search overhead on {platform.node()} ({os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load average {load[0]:.2f} {load[1]:.2f} at start)"
    )
    scratch = pathlib.Path(tempfile.mkdtemp(prefix="bench_search_"))
    rclpy.init()
    node = rclpy.create_node("bench_search")
    try:
        runs = {n: measure(n, args.repeats, scratch, node) for n in (1, 2)}
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        shutil.rmtree(scratch, ignore_errors=True)
    ceiling = parallelism()
    engine_ceiling = parallelism(ENGINE_WORK)
    print(
        f"  machine check: 2 CPU-bound processes at once give {ceiling:.2f} x the throughput "
        f"of one (2.00 on two idle cores): the ceiling of the 2-server speed-up now; the "
        f"engine's own work (Engine.evaluate of the large grid's points, no ROS) in 2 "
        f"processes at once: {engine_ceiling:.2f} x one; load average at the end "
        f"{os.getloadavg()[0]:.2f}"
    )
    status = 0
    for grid in GRIDS:
        params = paper.search_params(GRIDS[grid])
        records = runs[1][grid]["action"][0][3]
        local = in_process_engine(params, records)
        evaluated = runs[1][grid]["action"][0][2]
        print(
            f"\n{grid} grid ({GRIDS[grid].name}: {len(records)} points, {evaluated} evaluated); "
            f"in-process Engine.evaluate of those points {local:.2f} s; median of "
            f"{args.repeats} searches each"
        )
        print(
            f"  {'':32s} {'servers':>7} {'wall s':>7} {'engine s':>8} {'engine/servers':>14} "
            f"{'ratio':>6} {'target':>6}"
        )
        walls = {}
        for mode, label in (
            ("action", "action server (goal -> result)"),
            ("oneshot", "one-shot grasp_search (process)"),
        ):
            for n in (1, 2):
                rs = runs[n][grid][mode]
                wall = statistics.median(r[0] for r in rs)
                eng = statistics.median(r[1] for r in rs)
                walls[mode, n] = wall
                ratio = wall / (eng / n)
                ok = ratio <= TARGET_RATIO
                status = status or (0 if ok else 1)
                print(
                    f"  {label:32s} {n:7d} {wall:7.2f} {eng:8.2f} {eng / n:14.2f} "
                    f"{ratio:6.2f} {'met' if ok else 'NOT met':>6}"
                )
            if mode == "action":
                for n in (1, 2):
                    rs = runs[n][grid][mode]
                    node_cpu = statistics.median(r[4] for r in rs)
                    servers_cpu = statistics.median(r[5] for r in rs)
                    eng = statistics.median(r[1] for r in rs)
                    print(
                        f"  {'':32s} {n:7d} CPU: search node {node_cpu:.2f} s, servers "
                        f"{servers_cpu:.2f} s (engine time, a wall time in the servers, "
                        f"{eng:.2f} s: above their CPU when they wait for a core)"
                    )
                    floor = cpu_floor(n, node_cpu, servers_cpu)
                    print(
                        f"  {'':32s} {n:7d} on {CORES} idle cores this CPU takes at least "
                        f"{floor:.2f} s: a ratio of at least {floor / (servers_cpu / n):.2f} "
                        f"(against the servers' CPU / servers)"
                    )
            speedup = walls[mode, 1] / walls[mode, 2]
            print(
                f"  {'':32s} 2 vs 1: {speedup:.2f} x (target {TARGET_SPEEDUP:g} x: "
                f"{'met' if speedup >= TARGET_SPEEDUP else 'NOT met'}; ceiling now "
                f"{ceiling:.2f} x)"
            )
        same = {summarize(r[3]) for n in runs.values() for m in n[grid].values() for r in m}
        print(
            f"  every search gave the same records and best grasp: "
            f"{'yes' if len(same) == 1 else f'NO ({len(same)} different results)'}"
        )
    return status


if __name__ == "__main__":
    status = main()
    sys.exit(status if "--check" in sys.argv[1:] else 0)
