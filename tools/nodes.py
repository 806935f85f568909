"""Running the suite's installed nodes and talking to them, for `make demo` (tools/demo.py) and
the benchmarks (bench/): the one helper module they share (the demo is not a library).

* `isolate_ros()`: a ROS domain of our own and discovery on this machine only, unless the
  environment sets them; called on import, so import this module before rclpy.
* `AnalyzerProcess`: a grasp_analyzer node in its own process group, its log in a file.
* `run_search`: a grasp_search node run to completion; `search_timeline` and
  `search_wall_time` read its log lines.
* `ExampleClient`: an rclpy node in this process calling evaluate_grasp.
* `read_search_bag`: the grid search's records from its bag (rosbags).

Installed executables are found by `grasp_quality.installed.executable`. `RunError`: a node did
not start or a request failed (not a failed comparison).
"""

from __future__ import annotations

import os
import pathlib
import re
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence

import numpy as np

from grasp_quality.installed import NotInstalledError, executable

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"


def isolate_ros() -> None:
    """A domain of our own and discovery on this machine only, unless the user set them."""
    os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    os.environ.setdefault("PYTHONUNBUFFERED", "1")


isolate_ros()  # on import: before rclpy is imported anywhere (rclpy loads lazily below)


class RunError(RuntimeError):
    """A node could not run or a request failed (not a failed comparison)."""


def _executable(name: str) -> pathlib.Path:
    try:
        return executable(name)
    except NotInstalledError as exc:
        raise RunError(str(exc)) from None


class AnalyzerProcess:
    """The grasp_analyzer node in its own process group, log in `log_path`."""

    def __init__(
        self,
        log_path: str | pathlib.Path,
        params_file: str | pathlib.Path = CONFIG / "analyzer.yaml",
        namespace: str = "",
    ) -> None:
        self.log_path = pathlib.Path(log_path)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, "wb")
        self.service = (f"/{namespace.strip('/')}" if namespace else "") + "/evaluate_grasp"
        argv = [str(_executable("grasp_analyzer")), "--ros-args", "--params-file", str(params_file)]
        if namespace:
            argv += ["-r", f"__ns:={self.service.rsplit('/', 1)[0]}"]
        self.popen = subprocess.Popen(
            argv,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )

    def alive(self) -> bool:
        return self.popen.poll() is None

    def output(self) -> str:
        return self.log_path.read_text(errors="replace")

    def stop(self, timeout: float = 10.0) -> int | None:
        """SIGINT (rclpy shuts down cleanly), then SIGTERM, then SIGKILL; returns the exit code."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            if self.popen.poll() is not None:
                break
            try:
                os.killpg(self.popen.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.popen.wait(wait)
            except subprocess.TimeoutExpired:
                continue
        self._log.close()
        return self.popen.returncode


def run_search(
    bag_path: str | pathlib.Path,
    log_path: str | pathlib.Path,
    params_file: str | pathlib.Path = CONFIG / "search.yaml",
    timeout: float = 300.0,
    services: Sequence[str] | None = None,
) -> tuple[int, float, str, list[tuple[float, str]]]:
    """Run the grasp_search node to completion.

    services : evaluate_grasp service names (None: the params file's).
    Returns (exit code, seconds, its output, [(seconds since the start, line)] as the lines
    arrived).
    """
    argv = [
        str(_executable("grasp_search")),
        "--ros-args",
        "--params-file",
        str(params_file),
        "-p",
        f"bag_path:={bag_path}",
    ]
    if services:
        argv += ["-p", "services:=[" + ", ".join(f'"{s}"' for s in services) + "]"]
    t = time.perf_counter()
    proc = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
        text=True,
        bufsize=1,
    )
    lines = []
    try:
        for line in proc.stdout:
            lines.append((time.perf_counter() - t, line.rstrip("\n")))
            if time.perf_counter() - t > timeout:
                break
        code = proc.wait(timeout=max(1.0, timeout - (time.perf_counter() - t)))
    except subprocess.TimeoutExpired:
        raise RunError(f"grasp_search did not finish within {timeout:g} s") from None
    finally:
        if proc.poll() is None:  # interrupted or timed out: let it close its bag
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    seconds = time.perf_counter() - t
    output = "\n".join(text for _, text in lines)
    pathlib.Path(log_path).write_text(output + "\n")
    return code, seconds, output, lines


def search_timeline(lines: list[tuple[float, str]]) -> dict[str, float | None]:
    """Seconds since the process start at which the search node logged its start (models
    loaded), its pre-check result and its summary (the search done), from `run_search`'s lines;
    None for one not found."""

    def first(pattern):
        return next((t for t, text in lines if re.search(pattern, text)), None)

    return {
        "started": first(r"\]: \w+ on \w+: "),
        "prechecked": first(r"\]: pre-check: "),
        "finished": first(r"^grasp_search: "),
    }


def search_wall_time(output: str) -> tuple[float, float, float | None] | None:
    """From the search node's summary: (wall time, pre-check, evaluation phase) in seconds,
    the evaluation phase (first request to last answer) None when not printed; None when the
    summary has no wall time."""
    m = re.search(r"wall time ([0-9.]+) s \(pre-check ([0-9.]+) s\)", output)
    if not m:
        return None
    phase = re.search(r"evaluation phase ([0-9.]+) s", output)
    return float(m.group(1)), float(m.group(2)), float(phase.group(1)) if phase else None


class ExampleClient:
    """An rclpy node in this process calling evaluate_grasp."""

    def __init__(self, service: str = "/evaluate_grasp") -> None:
        import rclpy

        from grasp_quality_msgs.srv import EvaluateGrasp
        from grasp_quality_node.params import service_qos

        self.rclpy = rclpy
        rclpy.init()
        self.node = rclpy.create_node("paper_demo")
        self.client = self.node.create_client(EvaluateGrasp, service, qos_profile=service_qos())
        self.request_type = EvaluateGrasp.Request

    def wait(
        self,
        timeout: float,
        analyzers: Sequence[AnalyzerProcess] = (),
        services: Sequence[str] = (),
    ) -> bool:
        """Wait until this client's service (and the other `services`) are discovered: True;
        False when an analyzer process died or time ran out."""
        from grasp_quality_msgs.srv import EvaluateGrasp

        clients = [self.client] + [self.node.create_client(EvaluateGrasp, s) for s in services]
        end = time.monotonic() + timeout
        try:
            while time.monotonic() < end:
                if any(not a.alive() for a in analyzers):
                    return False
                if all(c.wait_for_service(timeout_sec=0.1) for c in clients):
                    return True
            return False
        finally:
            for c in clients[1:]:
                self.node.destroy_client(c)

    def call(
        self,
        hand: str,
        object_id: str,
        position: Sequence[float],
        quaternion: Sequence[float],
        joints: Mapping[str, float],
        timeout: float = 60.0,
        extra=None,
    ) -> tuple[object, float]:
        """(response, round trip seconds) of one request (fingers closed as in the paper);
        `extra(request)` may set more fields (the measures)."""
        from sensor_msgs.msg import JointState

        req = self.request_type(hand=hand, object=object_id, as_given=False, cone_edges=0)
        p, q = req.hand_pose.position, req.hand_pose.orientation
        p.x, p.y, p.z = (float(v) for v in position)
        q.x, q.y, q.z, q.w = (float(v) for v in quaternion)
        req.joints = JointState(name=list(joints), position=[float(v) for v in joints.values()])
        if extra is not None:
            extra(req)
        t = time.perf_counter()
        future = self.client.call_async(req)
        self.rclpy.spin_until_future_complete(self.node, future, timeout_sec=timeout)
        rtt = time.perf_counter() - t
        if not future.done():
            raise RunError(f"evaluate_grasp: no answer within {timeout:g} s")
        return future.result(), rtt

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def read_search_bag(bag_path: str | pathlib.Path) -> list[dict]:
    """The grid search's records from its bag (rosbags): a list of dicts with index, values,
    status, message, position (3,), quaternion (4,), force_closure, epsilon, volume,
    compute_time, coordinates, strategy and iteration, ordered by index."""
    from rosbags.rosbag2 import Reader

    from grasp_quality_node.bags import typestore

    store = typestore()
    out = []
    with Reader(bag_path) as reader:
        conns = [c for c in reader.connections if c.topic.endswith("search_records")]
        for conn, _stamp, raw in reader.messages(connections=conns):
            rec = store.deserialize_cdr(raw, conn.msgtype)
            p, q = rec.hand_pose.position, rec.hand_pose.orientation
            out.append(
                {
                    "index": int(rec.index),
                    "values": [float(v) for v in rec.values],
                    "status": rec.status,
                    "message": rec.message,
                    "position": np.array([p.x, p.y, p.z]),
                    "quaternion": np.array([q.x, q.y, q.z, q.w]),
                    "force_closure": bool(rec.quality.force_closure),
                    "epsilon": float(rec.quality.epsilon),
                    "volume": float(rec.quality.volume),
                    "compute_time": float(rec.quality.compute_time),
                    "coordinates": list(rec.coordinates),
                    "strategy": rec.strategy,
                    "iteration": int(rec.iteration),
                }
            )
    return sorted(out, key=lambda r: r["index"])
