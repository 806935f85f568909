"""Benchmark: the ROS layer's cost and the grid search's scale-out.

1. evaluate_grasp round trip (a client here, a grasp_analyzer server in another process)
   against the in-process Engine.evaluate of the same configuration (the Barrett hand on the
   handset's side face, grid point y = +30 mm, z = 0 of config/search.yaml, fingers closed),
   interleaved call by call; medians and their ratio. Also shown: the server's own engine time
   (GraspQuality.compute_time) and, in-process, evaluate + conversion to the GraspQuality message.
2. Grid points per second of the grasp_search node (its own process, every request through
   DDS) with 1 server (1 and 2 requests in flight) and 2 server processes (2 in flight each),
   over a grid on the side face that is mostly clear of the handset. "answers/s" counts the
   evaluated points over the evaluation phase (first request to last answer, from the node's
   summary); "wall" is the whole process, start-up and pre-check included.

    bash tools/in_env.sh python bench/bench_ros.py [--repeats 30] [--no-grid]

Needs the built workspace (bash tools/setup.sh). Uses its own ROS domain, localhost only.
"""

import argparse
import os
import pathlib
import platform
import random
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time

os.environ["ROS_DOMAIN_ID"] = os.environ.get("BENCH_ROS_DOMAIN_ID", str(random.randint(120, 200)))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)

import numpy as np
import rclpy

from grasp_quality.engine import Engine
from grasp_quality.experiments import paper
from grasp_quality.experiments.grid import grid_from_params
from grasp_quality.installed import executable
from grasp_quality_msgs.srv import EvaluateGrasp
from grasp_quality_node import convert

ROOT = pathlib.Path(__file__).resolve().parents[1]
SEARCH_YAML = ROOT / "config" / "search.yaml"
ANALYZER_YAML = ROOT / "config" / "analyzer.yaml"
OFFSET = (0.03, 0.0)  # the configuration of part 1 (a force-closure grasp)
#: part 2's grid: offsets y over the whole face, z over the band where the hand is clear
GRID = {
    "grid.minimum": [-0.105, 0.0],
    "grid.maximum": [0.105, 0.015],
    "grid.step": [0.0075, 0.0075],
}


def start(argv, log):
    return subprocess.Popen(
        argv,
        stdout=log,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
        env=dict(os.environ, PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0"),
    )


def stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5)


def search_params():
    return paper.search_params(SEARCH_YAML)


def configuration():
    p = search_params()
    point = grid_from_params({**p, "grid.minimum": OFFSET, "grid.maximum": OFFSET})[0]
    return point, dict(zip(p["joint_names"], p["joint_positions"]))


def call(node, client, request, timeout=30.0):
    future = client.call_async(request)
    deadline = time.monotonic() + timeout
    while not future.done():
        rclpy.spin_once(node, timeout_sec=0.01)
        if time.monotonic() > deadline:
            raise SystemExit("no answer from evaluate_grasp")
    return future.result()


def wait_for(node, client, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not client.service_is_ready():
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise SystemExit(f"service {client.srv_name} did not come up")


def ms(values):
    return statistics.median(values) * 1e3


def p90(values):
    return float(np.percentile(values, 90)) * 1e3


def round_trip(node, client, repeats):
    point, joints = configuration()
    engine = Engine()
    request = EvaluateGrasp.Request(hand="barrett", object="phone")
    request.hand_pose.position.x, request.hand_pose.position.y, request.hand_pose.position.z = map(
        float, point.position
    )
    (
        request.hand_pose.orientation.x,
        request.hand_pose.orientation.y,
        request.hand_pose.orientation.z,
        request.hand_pose.orientation.w,
    ) = map(float, point.quaternion)
    request.joints.name, request.joints.position = list(joints), list(map(float, joints.values()))

    def local():
        return engine.evaluate("barrett", "phone", point.position, point.quaternion, joints)

    for _ in range(3):  # warm-up: model loading, caches
        local()
        call(node, client, request)
    t_local, t_convert, t_rpc, t_server = [], [], [], []
    eps = None
    for _ in range(repeats):
        t = time.perf_counter()
        ev = local()
        t_local.append(time.perf_counter() - t)
        convert.quality_msg(ev, "object")
        t_convert.append(time.perf_counter() - t)
        t = time.perf_counter()
        response = call(node, client, request)
        t_rpc.append(time.perf_counter() - t)
        t_server.append(response.quality.compute_time)
        if not response.success or abs(response.epsilon - ev.quality.epsilon) > 1e-9:
            raise SystemExit(f"server and engine disagree: {response.message} vs {ev.message}")
        eps = response.epsilon
    print(
        f"\n1. evaluate_grasp round trip vs in-process Engine.evaluate: barrett on phone, grid "
        f"point y={OFFSET[0]:+.3f} z={OFFSET[1]:+.3f} (epsilon {eps:.4f}, "
        f"{len(ev.patches)} contact patches), fingers closed, {repeats} calls each, "
        f"interleaved"
    )
    print(f"   {'':44s} {'median ms':>9} {'p90 ms':>8}")
    rows = [
        ("in-process Engine.evaluate", t_local),
        ("in-process evaluate + GraspQuality message", t_convert),
        ("server engine time (quality.compute_time)", t_server),
        ("evaluate_grasp round trip (other process)", t_rpc),
    ]
    for name, values in rows:
        print(f"   {name:44s} {ms(values):9.2f} {p90(values):8.2f}")
    print(f"   {'round trip - in-process evaluate':44s} {ms(t_rpc) - ms(t_local):9.2f}")
    print(f"   overhead ratio (round trip / in-process, medians): {ms(t_rpc) / ms(t_local):.3f}")


_SPIN = (
    "import time\nt = time.perf_counter()\ns = 0\nfor i in range(3 * 10**6): s += i\n"
    "print(time.perf_counter() - t)"
)


def parallelism():
    """Throughput of 2 CPU-bound processes at once relative to 1 (2.0 on 2 idle cores; less
    when other work shares the machine): the ceiling of the 2-server speed-up."""

    def run(n):
        procs = [
            subprocess.Popen([sys.executable, "-c", _SPIN], stdout=subprocess.PIPE, text=True)
            for _ in range(n)
        ]
        return [float(p.communicate()[0]) for p in procs]

    one = statistics.median(run(1) + run(1) + run(1))
    two = statistics.median(run(2) + run(2))
    return 2 * one / two


def grid_search(names, in_flight, tmp, tag):
    bag = pathlib.Path(tmp) / f"bag_{tag}"
    argv = [
        str(executable("grasp_search")),
        "--ros-args",
        "--params-file",
        str(SEARCH_YAML),
        "-p",
        "services:=[" + ", ".join(f'"{n}"' for n in names) + "]",
        "-p",
        f"in_flight:={in_flight}",
        "-p",
        f"bag_path:={bag}",
    ]
    for key, value in GRID.items():
        argv += ["-p", f"{key}:=[{', '.join(repr(float(v)) for v in value)}]"]
    t = time.monotonic()
    out = subprocess.run(
        argv,
        capture_output=True,
        text=True,
        timeout=600,
        env=dict(os.environ, RCUTILS_COLORIZED_OUTPUT="0"),
    ).stdout
    wall = time.monotonic() - t
    m_points = re.search(r"points (\d+): valid (\d+) .* evaluated (\d+), errors (\d+)", out)
    m_phase = re.search(r"evaluation phase ([\d.]+) s .*: ([\d.]+) answers/s", out)
    if not (m_points and m_phase):
        raise SystemExit(f"grasp_search summary not found:\n{out}")
    points, valid, evaluated, errors = map(int, m_points.groups())
    return {
        "points": points,
        "valid": valid,
        "evaluated": evaluated,
        "errors": errors,
        "phase": float(m_phase.group(1)),
        "rate": float(m_phase.group(2)),
        "wall": wall,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30, help="calls per timing of part 1")
    ap.add_argument("--no-grid", action="store_true", help="skip part 2")
    args = ap.parse_args(argv)
    print(
        f"python {platform.python_version()}, {os.cpu_count()} cpus, ROS_DOMAIN_ID "
        f"{os.environ['ROS_DOMAIN_ID']} (localhost), Fast DDS, rclpy "
        f"{getattr(rclpy, '__version__', 'jazzy')}"
    )
    logs = tempfile.TemporaryDirectory()
    servers = []
    rclpy.init()
    node = rclpy.create_node("bench_ros")
    try:
        for ns in ("/bench_a", "/bench_b"):
            log = open(pathlib.Path(logs.name) / f"{ns.strip('/')}.log", "wb")
            servers.append(
                start(
                    [
                        str(executable("grasp_analyzer")),
                        "--ros-args",
                        "-r",
                        f"__ns:={ns}",
                        "--params-file",
                        str(ANALYZER_YAML),
                    ],
                    log,
                )
            )
        names = ["/bench_a/evaluate_grasp", "/bench_b/evaluate_grasp"]
        clients = [node.create_client(EvaluateGrasp, n) for n in names]
        for c in clients:
            wait_for(node, c)
        round_trip(node, clients[0], args.repeats)
        if args.no_grid:
            return 0
        runs = [("1 server", names[:1], 1), ("1 server", names[:1], 2), ("2 servers", names, 2)]
        results = []
        for k, (label, used, in_flight) in enumerate(runs):
            results.append(
                (label, len(used), in_flight, grid_search(used, in_flight, logs.name, k))
            )
        ceiling = parallelism()
        r0 = results[0][3]
        print(
            f"\n2. grid points per second, grasp_search node against separate server "
            f"processes: {r0['points']} points ({r0['valid']} clear after the pre-check), "
            f"y and z steps {GRID['grid.step'][0] * 1e3:g} mm"
        )
        print(
            f"   {'servers':>7} {'in flight':>9} {'evaluated':>9} {'phase s':>8} "
            f"{'answers/s':>9} {'speed-up':>8} {'wall s':>7}"
        )
        base = results[1][3]["rate"]
        for _label, n, in_flight, r in results:
            print(
                f"   {n:7d} {in_flight:9d} {r['evaluated']:9d} {r['phase']:8.2f} "
                f"{r['rate']:9.2f} {r['rate'] / base:8.2f} {r['wall']:7.1f}"
            )
        print(
            "   speed-up relative to 1 server with 2 in flight; "
            f"{os.cpu_count()} cpus shared by the servers, the search node and DDS"
        )
        print(
            f"   machine check: 2 CPU-bound processes at once run {ceiling:.2f}x the throughput "
            f"of one (2.00 on two idle cores): the ceiling of the 2-server speed-up now"
        )
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for proc in servers:
            stop(proc)
        logs.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
