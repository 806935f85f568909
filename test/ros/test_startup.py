"""Start-up of the node executables (grasp_quality_node.startup): the DDS participant exists
before the core is imported, held by a hidden node that goes once the real node exists; the
start-up module itself imports nothing heavy; --help needs no ROS."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from grasp_quality_msgs.srv import EvaluateGrasp
from grasp_quality_node import startup

HEAVY = ("grasp_quality.engine", "trimesh", "scipy", "fcl")


def run_python(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=dict(os.environ),
        timeout=timeout,
    )


def test_the_startup_module_imports_nothing_heavy():
    out = run_python(
        f"""
        import sys
        import grasp_quality_node.startup
        print(",".join(m for m in {HEAVY!r} if m in sys.modules))
        """
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "", f"imported with the start-up module: {out.stdout.strip()}"


def test_start_holds_the_participant_while_the_module_imports_then_main_releases_it():
    # a stand-in node module: what its import and its main see of the context and the graph
    out = run_python(
        """
        import os, sys, types
        import rclpy
        from rclpy.node import Node
        from grasp_quality_node import startup

        def names(node):
            return sorted(n for n, _ in node.get_node_names_and_namespaces())

        seen = {}
        def main(args):
            startup.init(args)                 # a no-op: start did it
            node = Node("real")
            seen["held"] = f"{startup.HOLD_NODE}_{os.getpid()}" in names(node)
            startup.release()
            after = names(node)  # (other tests' nodes may be on the graph too)
            seen["after"] = [f"{startup.HOLD_NODE}_{os.getpid()}" in after, "renamed" in after]
            node.destroy_node()
            return 7

        mod = types.ModuleType("stand_in_node")
        mod.main = main
        sys.modules["stand_in_node"] = mod
        code = startup.start("stand_in_node", ["prog", "--ros-args", "-r", "__node:=renamed"])
        print(code, seen["held"], *seen["after"], rclpy.ok())
        """
    )
    assert out.returncode == 0, out.stderr
    code, held, still_held, renamed, ok = out.stdout.split()
    assert code == "7" and held == "True"
    # released: its hidden node is gone and the real node is there, renamed by the global
    # __node remap (which the hidden node does not take); the context is shut down after main
    assert still_held == "False" and renamed == "True" and ok == "False"


def test_help_runs_main_without_ros():
    out = run_python(
        """
        import sys, types
        import rclpy
        from grasp_quality_node import startup
        mod = types.ModuleType("stand_in_node")
        mod.main = lambda args: 3 if not rclpy.ok() else 4
        sys.modules["stand_in_node"] = mod
        print(startup.start("stand_in_node", ["prog", "--help"]),
              startup.start("stand_in_node", ["prog", "--recover", "x"], plain=("--recover",)))
        """
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["3", "3"]


def test_an_installed_node_leaves_no_hidden_node_behind(launch_node, ros):
    proc = launch_node("grasp_analyzer", name="startup_probe", namespace="/startup_test")
    ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)

    def names():
        return [n for n, _ in ros.node.get_node_names_and_namespaces()]

    def held():
        return [n for n in names() if n.startswith(startup.HOLD_NODE)]

    assert ros.spin_until(lambda: not held(), timeout=10), names()
    assert names().count("startup_probe") == 1, names()
    assert "Traceback" not in proc.output()


SLOW_NODE = """
import pathlib, time
pathlib.Path({marker!r}).write_text("importing")  # the test signals once this exists
time.sleep(30)
def main(args):
    return 0
"""


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, -signal.SIGTERM)])
def test_a_signal_during_the_imports_ends_the_process_at_once(tmp_path, sig, code):
    """Ctrl-C while the node's module imports: exit 130 at once, no traceback; SIGTERM: the
    process is terminated (rclpy's handlers, which would only shut the context down and let the
    imports run on, are installed after them)."""
    marker = tmp_path / "importing"
    (tmp_path / "slow_node.py").write_text(SLOW_NODE.format(marker=str(marker)))
    code_text = (
        "import sys\n"
        f"sys.path.insert(0, {str(tmp_path)!r})\n"
        "from grasp_quality_node import startup\n"
        "sys.exit(startup.start('slow_node', ['prog']))\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code_text], stderr=subprocess.PIPE, text=True, env=dict(os.environ)
    )
    try:
        deadline = time.monotonic() + 30
        while not marker.exists() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
        assert marker.exists(), proc.stderr.read() if proc.poll() is not None else "no import"
        t = time.monotonic()
        proc.send_signal(sig)
        assert proc.wait(10) == code
        assert time.monotonic() - t < 3.0
        assert "Traceback" not in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_ctrl_c_inside_rclpy_counts_as_a_stop():
    """Ctrl-C while rclpy's C code takes a request (a large RegisterObject) surfaces as a
    SystemError caused by KeyboardInterrupt; the mains stop cleanly on it (exit 0 / 130), not
    with a traceback and exit 1. Any other SystemError is no stop."""
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as interrupt:
            raise SystemError("service_take_request returned a result with an exception set") from (
                interrupt
            )
    except SystemError as exc:
        wrapped = exc
    assert isinstance(wrapped, startup.INTERRUPTS) and startup.is_interrupt(wrapped)
    assert startup.is_interrupt(KeyboardInterrupt())
    assert not startup.is_interrupt(SystemError("a bug"))
    assert not startup.is_interrupt(ValueError("a bug"))
