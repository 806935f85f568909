"""Shared fixtures of the ROS tests: installed nodes in their own processes, and an rclpy node in
the test process to talk to them.

Fixtures
--------
``launch_node`` (function scope) and ``module_launcher`` / ``session_launcher``: start an
installed console script as a separate process, stopped (SIGINT, then harder) at teardown::

    proc = launch_node("grasp_analyzer", namespace="/a", params={"max_rate": 5.0},
                       params_file=CONFIG / "analyzer.yaml", remap={"hand_pose": "pose"})
    proc.name_of("evaluate_grasp")      # -> "/a/evaluate_grasp"
    proc.stop()                         # -> exit code; proc.output() is its log so far

``ros`` (session): a `RosClient` (one rclpy node and executor in the test process)::

    client = ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    response = ros.call(client, request)
    got = ros.subscribe(GraspQuality, "/a/grasp_quality")       # a list that fills while spinning
    ros.spin_until(lambda: got, timeout=5)

``make_request`` / ``barrett_grasp``: `grasp_request(...)` (an EvaluateGrasp.Request, unset
arguments from BARRETT_PHONE_GRASP) and the good Barrett grasp of the handset itself.

``installed``: `find_executable(name, package)`, the path of an installed console script.

``analyzer`` (session): one grasp_analyzer started with the shipped config/analyzer.yaml in the
namespace ``/gq_test``, its service up. Tests that need other parameters start their own.

Every process inherits the environment, so the per-session ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST of test/conftest.py isolate it.
"""

from __future__ import annotations

import itertools
import json
import os
import pathlib
import signal
import subprocess
import time

import pytest
import rclpy

from grasp_quality import installed as installed_files

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config"
PACKAGE = "grasp_quality_node"
# a test resends a topic input that got no answer after this long (s): see send_until
TOPIC_RESEND_AFTER = 2.0

#: A good Barrett grasp of the handset (the paper's section 4.1.1 set-up): palm facing the back of
#: the handset (object +z), palm +z along object -z, palm y across the handset (object x), so
#: fingers 1 and 2 close round one long edge and finger 3 round the other; spread 0.
#: Palm face 13 mm above the back face (z = 0.02136 m): the knuckle housings rise 12.8 mm.
BARRETT_PHONE_GRASP = {
    "hand": "barrett",
    "object": "phone",
    "position": (0.0, 0.0, 0.0344),
    "quaternion": (0.7071067811865476, 0.7071067811865476, 0.0, 0.0),  # (x, y, z, w)
    "joints": {"spread": 0.0},
}


def find_executable(name, package=PACKAGE):
    """<prefix>/lib/<package>/<name> of the first prefix holding it (where `ros2 run` looks)."""
    try:
        return installed_files.executable(name, package)
    except installed_files.NotInstalledError as exc:
        pytest.fail(str(exc))


def find_share(package=PACKAGE):
    path = installed_files.installed("share", package, "package.xml", kind="file")
    if path is None:
        pytest.fail(
            f"package {package} not installed in AMENT_PREFIX_PATH (run `bash tools/setup.sh`)"
        )
    return path.parent


def _param_text(value):
    """A -p value in the YAML syntax rcl parses (json is YAML)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(json.dumps(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


class NodeProcess:
    """An installed node running in its own process (and process group); log in a file."""

    def __init__(self, argv, log_path, namespace="/", name=None, env=None):
        self.argv = [str(a) for a in argv]
        self.log_path = pathlib.Path(log_path)
        self.namespace = namespace or "/"
        self.name = name
        self._log = open(self.log_path, "wb")
        env = dict(os.environ if env is None else env)
        env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
        env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
        env.setdefault("PYTHONUNBUFFERED", "1")
        self.popen = subprocess.Popen(
            self.argv,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=env,
            start_new_session=True,
        )
        self.returncode = None

    def name_of(self, relative):
        """Fully qualified name of a relative topic or service of this node."""
        ns = self.namespace.rstrip("/")
        return f"{ns}/{relative}"

    @property
    def alive(self):
        return self.popen.poll() is None

    def output(self):
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")

    def wait_for_output(self, text, timeout=10.0):
        """Wait until `text` appears in the log; returns the log (AssertionError on timeout)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            out = self.output()
            if text in out:
                return out
            if not self.alive:
                break
            time.sleep(0.05)
        raise AssertionError(
            f"{text!r} not in the output of {self.argv[0]} (alive {self.alive}):\n{self.output()}"
        )

    def signal(self, sig):
        if self.alive:
            os.killpg(self.popen.pid, sig)

    def stop(self, timeout=10.0):
        """SIGINT (Ctrl-C), then SIGTERM, then SIGKILL; returns the exit code."""
        if self.returncode is None:
            for sig, wait in (
                (signal.SIGINT, timeout),
                (signal.SIGTERM, 3.0),
                (signal.SIGKILL, 3.0),
            ):
                try:
                    self.signal(sig)
                except ProcessLookupError:
                    pass
                try:
                    self.returncode = self.popen.wait(wait)
                    break
                except subprocess.TimeoutExpired:
                    continue
            self._log.close()
        return self.returncode

    def wait(self, timeout):
        """Wait for the process to exit on its own; returns the exit code."""
        self.returncode = self.popen.wait(timeout)
        self._log.close()
        return self.returncode


class NodeLauncher:
    """Starts installed nodes; `stop_all()` stops every one it started."""

    _ids = itertools.count()

    def __init__(self, log_dir):
        self.log_dir = pathlib.Path(log_dir)
        self.processes = []

    def __call__(
        self,
        executable="grasp_analyzer",
        *,
        package=PACKAGE,
        name=None,
        namespace=None,
        params=None,
        params_file=None,
        remap=None,
        args=(),
        log_level=None,
    ):
        """Start `package`'s console script `executable`.

        name / namespace: remap the node name (__node) and namespace (__ns);
        params: {name: value} (-p, applied after params_file); params_file: a YAML file
        (--params-file); remap: {from: to}; args: arguments before --ros-args.
        """
        argv = [find_executable(executable, package), *args, "--ros-args"]
        if name:
            argv += ["-r", f"__node:={name}"]
        if namespace:
            namespace = "/" + namespace.strip("/")
            argv += ["-r", f"__ns:={namespace}"]
        for old, new in (remap or {}).items():
            argv += ["-r", f"{old}:={new}"]
        if params_file:
            argv += ["--params-file", str(params_file)]
        for key, value in (params or {}).items():
            argv += ["-p", f"{key}:={_param_text(value)}"]
        if log_level:
            argv += ["--log-level", log_level]
        log = self.log_dir / f"{executable}-{next(self._ids)}.log"
        proc = NodeProcess(argv, log, namespace=namespace, name=name or executable)
        self.processes.append(proc)
        return proc

    def stop_all(self):
        codes = [p.stop() for p in self.processes]
        self.processes = []
        return codes


@pytest.fixture
def launch_node(tmp_path):
    launcher = NodeLauncher(tmp_path)
    yield launcher
    launcher.stop_all()


@pytest.fixture(scope="module")
def module_launcher(tmp_path_factory):
    launcher = NodeLauncher(tmp_path_factory.mktemp("nodes"))
    yield launcher
    launcher.stop_all()


@pytest.fixture(scope="session")
def session_launcher(tmp_path_factory):
    launcher = NodeLauncher(tmp_path_factory.mktemp("nodes"))
    yield launcher
    launcher.stop_all()


class RosClient:
    """One rclpy node and executor in the test process."""

    def __init__(self):
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node(f"test_client_{os.getpid()}")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._clients = {}

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown()

    def spin_until(self, predicate, timeout=10.0, step=0.02):
        """Spin until predicate() is true; returns its last value (falsy on timeout)."""
        deadline = time.monotonic() + timeout
        value = predicate()
        while not value and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=step)
            value = predicate()
        return value

    def spin_for(self, seconds):
        self.spin_until(lambda: False, timeout=seconds)

    def send_until(self, send, predicate, timeout=30.0, every=TOPIC_RESEND_AFTER):
        """Call send(attempt) (attempt 0, 1, ...) and spin until predicate() is true, sending
        again every `every` seconds; returns the predicate's last value (falsy on timeout).

        A topic message published right after `wait_for_subscribers` can be lost: our writer
        has matched the node's reader but the reader may not have matched our writer yet (and
        a volatile subscriber of ours can miss the node's answer the same way), so a test that
        waits for the answer to its first message sends it again, as a robot stack's stream
        would. The node evaluates only a pair that differs from the last, so send(attempt)
        should make each attempt new (a new stamp)."""
        deadline = time.monotonic() + timeout
        attempt = 0
        while True:
            send(attempt)
            value = self.spin_until(predicate, min(every, max(0.0, deadline - time.monotonic())))
            attempt += 1
            if value or time.monotonic() >= deadline:
                return value

    def client(self, srv_type, name):
        key = (srv_type, name)
        if key not in self._clients:
            # the service QoS, as real clients use (the default queue of 10 can drop answers
            # of a burst of more requests)
            from grasp_quality_node.params import service_qos

            self._clients[key] = self.node.create_client(srv_type, name, qos_profile=service_qos())
        return self._clients[key]

    def wait_for_service(self, srv_type, name, timeout=30.0, proc=None):
        """A client of service `name`, once the service is up (AssertionError on timeout,
        with the log of `proc` if given)."""
        client = self.client(srv_type, name)
        deadline = time.monotonic() + timeout
        while not client.wait_for_service(timeout_sec=0.1):
            if proc is not None and not proc.alive:
                raise AssertionError(
                    f"{proc.argv[0]} exited ({proc.popen.returncode}) before "
                    f"serving {name}:\n{proc.output()}"
                )
            if time.monotonic() > deadline:
                raise AssertionError(
                    f"service {name} not available after {timeout} s"
                    + (f":\n{proc.output()}" if proc is not None else "")
                )
        self.settle()
        return client

    def settle(self):
        """Let a just-discovered server finish matching (grasp_quality_node.clients.settle)."""
        from grasp_quality_node.clients import settle

        settle(self._spin_once)

    def wait_for_action(self, client, proc, probe, timeout=60.0):
        """Wait until action `client`'s server (process `proc`) answers goals: it is ready,
        and a `probe` goal (one the server refuses at once) gets its response and result; the
        probe is sent again every 5 s without a response, and its result asked again every
        5 s without one (the response to a goal or a result request sent just after discovery
        can be lost, as a service's can: grasp_quality_node.clients; the server keeps a
        goal's result, so asking again is safe)."""
        ok = self.spin_until(lambda: client.server_is_ready() or not proc.alive, timeout)
        assert ok and proc.alive, proc.output()
        self.settle()
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            future = client.send_goal_async(probe)
            if self.spin_until(future.done, 5.0):
                handle = future.result()
                if handle is not None and handle.accepted:
                    while True:
                        result = handle.get_result_async()
                        if self.spin_until(result.done, 5.0):
                            break
                        assert time.monotonic() < deadline, proc.output()
                return
        raise AssertionError(f"the action server never answered a goal:\n{proc.output()}")

    def _spin_once(self, timeout_s):
        self.executor.spin_once(timeout_sec=timeout_s)

    def call(self, client, request, timeout=30.0):
        """The answer to `request`, sent again after 5 s without one (a response lost to the
        service discovery race: grasp_quality_node.clients.call_service)."""
        from grasp_quality_node.clients import call_service

        answer = call_service(client, request, timeout, self._spin_once)
        assert answer is not None, f"no answer from {client.srv_name} within {timeout} s"
        return answer

    def subscribe(self, msg_type, topic, qos=10):
        """Subscribe to `topic`; returns the list the messages are appended to."""
        got = []
        self.node.create_subscription(msg_type, topic, got.append, qos)
        return got

    def publisher(self, msg_type, topic, qos=10):
        return self.node.create_publisher(msg_type, topic, qos)

    def wait_for_subscribers(self, publisher, count=1, timeout=10.0):
        ok = self.spin_until(lambda: publisher.get_subscription_count() >= count, timeout)
        assert ok, f"no subscriber on {publisher.topic_name} within {timeout} s"


@pytest.fixture(scope="session")
def ros():
    rclpy.init()
    client = RosClient()
    yield client
    client.close()
    rclpy.try_shutdown()


@pytest.fixture(scope="session")
def analyzer(session_launcher, ros):
    """A grasp_analyzer with the shipped parameters in namespace /gq_test, its service up."""
    from grasp_quality_msgs.srv import EvaluateGrasp

    proc = session_launcher(
        "grasp_analyzer", namespace="/gq_test", params_file=CONFIG / "analyzer.yaml"
    )
    ros.wait_for_service(EvaluateGrasp, proc.name_of("evaluate_grasp"), proc=proc)
    return proc


def grasp_request(
    hand=None,
    object=None,
    position=None,
    quaternion=None,
    joints=None,
    as_given=False,
    cone_edges=0,
):
    """An EvaluateGrasp.Request; unset arguments come from BARRETT_PHONE_GRASP."""
    from grasp_quality_msgs.srv import EvaluateGrasp

    g = BARRETT_PHONE_GRASP
    req = EvaluateGrasp.Request()
    req.hand = g["hand"] if hand is None else hand
    req.object = g["object"] if object is None else object
    fill_pose(
        req.hand_pose,
        g["position"] if position is None else position,
        g["quaternion"] if quaternion is None else quaternion,
    )
    joints = g["joints"] if joints is None else joints
    if isinstance(joints, dict):
        req.joints.name, req.joints.position = list(joints), [float(v) for v in joints.values()]
    else:  # (names, positions): may differ in length
        req.joints.name, req.joints.position = list(joints[0]), [float(v) for v in joints[1]]
    req.as_given = as_given
    req.cone_edges = cone_edges
    return req


def fill_pose(pose, position, quaternion):
    pose.position.x, pose.position.y, pose.position.z = map(float, position)
    (pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w) = map(
        float, quaternion
    )
    return pose


@pytest.fixture(scope="session")
def make_request():
    """`grasp_request(hand=, object=, position=, quaternion=, joints=, as_given=, cone_edges=)`."""
    return grasp_request


@pytest.fixture(scope="session")
def barrett_grasp():
    """The good Barrett grasp of the handset (a dict: hand, object, position, quaternion,
    joints)."""
    return dict(BARRETT_PHONE_GRASP)


@pytest.fixture(scope="session")
def installed():
    """`find_executable(name, package="grasp_quality_node")`: an installed console script."""
    return find_executable
