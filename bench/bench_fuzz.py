"""Benchmark: what one message of the fuzz corpus (test/ros/fuzz_corpus.py) costs a
grasp_analyzer, against a normal request.

For every corpus message (evaluate_grasp requests, hand_pose / joint_states messages) sent
alone to a grasp_analyzer in its own process, measured from /proc:

* CPU: the server's CPU time (every thread, /proc/PID/task/*/schedstat, nanoseconds) from
  sending the message until its answer (requests) or its warning in the log (topic messages);
* peak memory: the rise of the server's peak RSS (VmHWM, reset before each message through
  /proc/PID/clear_refs) above its RSS before the message;
* kept memory: RSS once settled after the message, minus RSS before it.

Each is shown as a multiple of a normal request's (the good Barrett grasp of the handset,
fingers closed, median of several). Also: the server's idle CPU for 2 s with a 1024-joint
joint_states held (the topic timer must not look at an unchanged input).

Then the Fast DDS profile the analyzer uses (config/fastdds.xml, history memory DYNAMIC) against
rmw_fastrtps's default (PREALLOCATED_WITH_REALLOC, a second server started with
RMW_FASTRTPS_USE_QOS_FROM_XML=0): round trips of a small refused request and of the normal
request, interleaved, and the RSS each server keeps after two bursts of the corpus's largest
requests, all in flight at once.

    bash tools/in_env.sh python bench/bench_fuzz.py [--repeats 3]

Needs the built workspace (bash tools/setup.sh). Uses its own ROS domain, localhost only.
"""

import argparse
import os
import pathlib
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time

os.environ["ROS_DOMAIN_ID"] = os.environ.get("BENCH_ROS_DOMAIN_ID", str(random.randint(120, 200)))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)

import rclpy

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test" / "ros"))
import fuzz_corpus as corpus

from grasp_quality.defaults import MAX_JOINTS
from grasp_quality_msgs.srv import EvaluateGrasp
from grasp_quality_node.params import service_qos

ANALYZER_YAML = ROOT / "config" / "analyzer.yaml"


def executable(name):
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        path = pathlib.Path(prefix, "lib", "grasp_quality_node", name)
        if prefix and path.is_file():
            return str(path)
    raise SystemExit(f"{name} not installed: run bash tools/setup.sh")


def cpu_ns(pid):
    """CPU time of every thread of `pid`, nanoseconds."""
    total = 0
    for task in pathlib.Path(f"/proc/{pid}/task").iterdir():
        try:
            total += int((task / "schedstat").read_text().split()[0])
        except (OSError, ValueError, IndexError):
            pass  # a thread that just ended
    return total


def status_kb(pid, key):
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    raise SystemExit(f"no {key} for {pid}")


def reset_peak(pid):
    pathlib.Path(f"/proc/{pid}/clear_refs").write_text("5")  # VmHWM := VmRSS


def settled_rss(pid, quiet=0.5, timeout=5.0):
    last, deadline = status_kb(pid, "VmRSS"), time.monotonic() + timeout
    while time.monotonic() < deadline:
        time.sleep(quiet)
        now = status_kb(pid, "VmRSS")
        if now >= last:
            return now
        last = now
    return last


class Server:
    def __init__(self, log_dir, namespace="/bench_fuzz", **env):
        self.namespace = namespace
        self.log_path = pathlib.Path(log_dir) / f"analyzer{namespace.replace('/', '_')}.log"
        self.log = open(self.log_path, "wb")
        self.proc = subprocess.Popen(
            [
                executable("grasp_analyzer"),
                "--ros-args",
                "-r",
                f"__ns:={namespace}",
                "--params-file",
                str(ANALYZER_YAML),
            ],
            stdout=self.log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
            env=dict(os.environ, PYTHONUNBUFFERED="1", RCUTILS_COLORIZED_OUTPUT="0", **env),
        )
        self.pid = self.proc.pid

    def lines(self):
        self.log.flush()
        return self.log_path.read_text(errors="replace").splitlines()

    def stop(self):
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)


class Probe:
    """Measures the server while one message is handled."""

    def __init__(self, server):
        self.server = server

    def __enter__(self):
        pid = self.server.pid
        self.rss0 = settled_rss(pid, quiet=0.2)
        reset_peak(pid)
        self.cpu0 = cpu_ns(pid)
        return self

    def __exit__(self, *exc):
        pid = self.server.pid
        self.cpu = (cpu_ns(pid) - self.cpu0) * 1e-9
        self.peak = max(status_kb(pid, "VmHWM") - self.rss0, 0) / 1024
        self.kept = (settled_rss(pid) - self.rss0) / 1024


def spin_until(node, predicate, timeout):
    deadline = time.monotonic() + timeout
    while not predicate():
        rclpy.spin_once(node, timeout_sec=0.01)
        if time.monotonic() > deadline:
            raise SystemExit("timed out waiting for the analyzer")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="normal requests measured")
    parser.add_argument(
        "--rounds", type=int, default=20, help="round trips per request kind and profile"
    )
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("bench_fuzz")
    with tempfile.TemporaryDirectory() as tmp:
        server = Server(tmp)
        try:
            run(node, server, args.repeats)
        finally:
            server.stop()
        servers = [
            Server(tmp, "/bench_fuzz_dynamic"),
            Server(tmp, "/bench_fuzz_realloc", RMW_FASTRTPS_USE_QOS_FROM_XML="0"),
        ]
        try:
            compare_profiles(node, servers, args.rounds)
        finally:
            for s in servers:
                s.stop()
    node.destroy_node()
    rclpy.try_shutdown()


def calling(node, server):
    """call(request) -> response, for the evaluate_grasp of `server` (once it is up)."""
    client = node.create_client(
        EvaluateGrasp, f"{server.namespace}/evaluate_grasp", qos_profile=service_qos()
    )
    spin_until(node, client.service_is_ready, 60)

    def call(request):
        future = client.call_async(request)
        spin_until(node, future.done, 60)
        return future.result()

    def burst(requests):
        """All `requests` in flight at once; their answers."""
        futures = [client.call_async(r) for r in requests]
        spin_until(node, lambda: all(f.done() for f in futures), 120)
        return [f.result() for f in futures]

    call.burst = burst
    return call


def compare_profiles(node, servers, rounds):
    calls = [calling(node, s) for s in servers]
    small = next(c for c in corpus.service_cases() if c.name == "cone_edges 2").make()
    valid = corpus.valid_request()
    for call in calls:
        for _ in range(3):
            call(valid)
    times = {(k, kind): [] for k in range(len(servers)) for kind in ("small", "valid")}
    for _ in range(rounds):
        for k, call in enumerate(calls):
            for kind, request in (("small", small), ("valid", valid)):
                t = time.perf_counter()
                call(request)
                times[k, kind].append(time.perf_counter() - t)
    big = [
        c
        for c in corpus.service_cases()
        if c.name in ("1M joint names, 0 positions", "joint name of 10 MB", "hand id of 1 MB")
    ]
    kept = []
    for server, call in zip(servers, calls):
        before = settled_rss(server.pid)
        for _ in range(2):  # the large requests 3 times over, all in flight at once; twice
            call.burst([case.make() for case in big for _ in range(3)])
        kept.append((settled_rss(server.pid) - before) / 1024)
    print(
        f"\nFast DDS profile of the analyzer (config/fastdds.xml, DYNAMIC) vs rmw_fastrtps's "
        f"default (PREALLOCATED_WITH_REALLOC): {rounds} round trips each, interleaved; RSS kept "
        f"after 2 bursts of {3 * len(big)} large requests in flight at once "
        f"({', '.join(c.name for c in big)}, 3 of each)"
    )
    print(f"   {'profile':30s} {'refused ms':>10} {'normal ms':>10} {'kept MB':>8}")
    labels = ("DYNAMIC (config/fastdds.xml)", "PREALLOCATED_WITH_REALLOC")
    for k, label in enumerate(labels):
        print(
            f"   {label:30s} {statistics.median(times[k, 'small']) * 1e3:10.2f} "
            f"{statistics.median(times[k, 'valid']) * 1e3:10.2f} {kept[k]:8.1f}"
        )
    print(
        "   ratio DYNAMIC / default, medians: refused "
        f"{statistics.median(times[0, 'small']) / statistics.median(times[1, 'small']):.3f}, "
        f"normal {statistics.median(times[0, 'valid']) / statistics.median(times[1, 'valid']):.3f}"
    )


def run(node, server, repeats):
    call = calling(node, server)
    pose_pub = node.create_publisher(corpus.PoseStamped, "/bench_fuzz/hand_pose", 1)
    joints_pub = node.create_publisher(corpus.JointState, "/bench_fuzz/joint_states", 1)
    spin_until(
        node,
        lambda: pose_pub.get_subscription_count() and joints_pub.get_subscription_count(),
        30,
    )

    for _ in range(3):  # warm-up
        call(corpus.valid_request())
    normal = []
    for _ in range(max(repeats, 1)):
        with Probe(server) as p:
            response = call(corpus.valid_request())
        if not response.success:
            raise SystemExit(f"the valid request failed: {response.message}")
        normal.append(p)
    base_cpu = statistics.median(p.cpu for p in normal)
    base_peak = max(statistics.median(p.peak for p in normal), 0.1)  # floor: 0.1 MB
    print(
        f"\nfuzz corpus, one message at a time, against a normal request (the good Barrett "
        f"grasp, fingers closed: server CPU {base_cpu * 1e3:.1f} ms, peak RSS rise "
        f"{statistics.median(p.peak for p in normal):.1f} MB, median of {len(normal)}; "
        f"memory ratios against max(that, 0.1 MB))"
    )
    print(
        f"   {'message':44s} {'CPU ms':>8} {'x normal':>8} {'peak MB':>8} {'x normal':>8} "
        f"{'kept MB':>8}"
    )
    rows = []
    for case in corpus.service_cases():
        request = case.make()
        with Probe(server) as p:
            response = call(request)
        del request
        if response.success or case.word not in response.message:
            raise SystemExit(f"{case.name}: unexpected answer {response.message[:200]!r}")
        rows.append(("request: " + case.name, p))
    stamps = iter(range(1, 10**6))
    for case in corpus.topic_cases():
        pose, joints = case.make()
        s = (next(stamps), 0)
        for msg in (pose, joints):
            if msg is not None:
                msg.header.stamp.sec, msg.header.stamp.nanosec = s
        start = len(server.lines())
        with Probe(server) as p:
            if joints is not None:
                joints_pub.publish(joints)
            if pose is not None:
                pose_pub.publish(pose)
            spin_until(
                node,
                lambda start=start, word=case.word: any(
                    "WARN" in line and word in line for line in server.lines()[start:]
                ),
                30,
            )
        del pose, joints
        rows.append(("topic: " + case.name, p))
        # a good pair between cases: the next warning is not a repeat
        g = (next(stamps), 0)
        joints_pub.publish(corpus.joints_msg(stamp=g))
        pose_pub.publish(corpus.pose_msg(stamp=g))
        rclpy.spin_once(node, timeout_sec=0.3)
    for name, p in rows:
        print(
            f"   {name[:44]:44s} {p.cpu * 1e3:8.1f} {p.cpu / base_cpu:8.2f} {p.peak:8.1f} "
            f"{p.peak / base_peak:8.1f} {p.kept:8.1f}"
        )
    worst_cpu = max(rows, key=lambda r: r[1].cpu)
    worst_mem = max(rows, key=lambda r: r[1].peak)
    print(
        f"   worst CPU: {worst_cpu[0]} {worst_cpu[1].cpu / base_cpu:.2f} x a normal request; "
        f"worst peak memory: {worst_mem[0]} {worst_mem[1].peak:.1f} MB "
        f"({worst_mem[1].peak / base_peak:.1f} x)"
    )

    # the topic timer with an unchanged, large input: idle
    g = (next(stamps), 0)
    names = [f"extra_{k}" for k in range(MAX_JOINTS - 1)] + ["spread"]
    joints_pub.publish(corpus.joints_msg(names=names, positions=[0.0] * MAX_JOINTS, stamp=g))
    pose_pub.publish(corpus.pose_msg(stamp=g))
    rclpy.spin_once(node, timeout_sec=0.5)
    time.sleep(0.5)
    c0, t0 = cpu_ns(server.pid), time.monotonic()
    time.sleep(2.0)
    idle = (cpu_ns(server.pid) - c0) * 1e-9 / (time.monotonic() - t0)
    print(
        f"   server CPU while holding an unchanged {MAX_JOINTS}-joint joint_states (10 Hz "
        f"timer): {idle * 100:.1f} % of a core"
    )


if __name__ == "__main__":
    main()
