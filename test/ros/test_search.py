"""The grasp_search node across processes: it runs grids against real grasp_analyzer servers and
the MCAP bag it writes is read back with rosbags, every grid point in it exactly once; a server
killed mid-search loses nothing; a server that stalls has its requests given up and its late
answers dropped; a search killed itself leaves a recoverable bag.
"""

from __future__ import annotations

import collections
import os
import pathlib
import re
import signal
import time
import xml.etree.ElementTree as ET

import pytest
import rclpy  # noqa: F401  (the built workspace is required, not optional)
import yaml
from rosbags.highlevel import AnyReader

from grasp_quality.defaults import MAX_CONE_EDGES
from grasp_quality.engine import Engine
from grasp_quality.experiments import paper
from grasp_quality.experiments.grid import grid_from_params
from grasp_quality.installed import installed
from grasp_quality_msgs.msg import SearchRecord
from grasp_quality_msgs.srv import EvaluateGrasp
from grasp_quality_node import bags, search_node

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config"
SEARCH_YAML = CONFIG / "search.yaml"

#: 3 x 3 around the handle's middle: 6 points clear, 3 in collision (z = -15 mm: finger 3's
#: housing hits the handle)
SMALL = {"grid.minimum": [-0.015, -0.015], "grid.maximum": [0.015, 0.015]}
#: one row along the whole handset at z = 0 and one at z = +15 mm: 30 points, about 20 clear
ROWS = {"grid.minimum": [-0.105, 0.0], "grid.maximum": [0.105, 0.015]}
#: the same band at 7.5 mm steps: 87 points, about 60 clear (a search of several seconds)
FINE = {**ROWS, "grid.step": [0.0075, 0.0075]}
#: the same band at 5 mm steps along the handset: 129 points
FINER = {**ROWS, "grid.step": [0.005, 0.0075]}
#: four times FINER's points: enough work left for b after it goes on, however fast a is
FINEST = {**ROWS, "grid.step": [0.0025, 0.00375]}
#: one point, the palm 0.25 mm into the side face: in collision for a 0.1 mm contact tolerance
INTO_THE_FACE = {
    "base_position": [0.02775, 0.0, 0.0],
    "grid.minimum": [0.0, 0.0],
    "grid.maximum": [0.0, 0.0],
}


def read_bag(path):
    """{topic: [message, ...]} of a bag, messages deserialised by rosbags, in log-time order."""
    out = collections.defaultdict(list)
    with AnyReader([pathlib.Path(path)], default_typestore=bags.typestore()) as reader:
        for connection, _stamp, raw in reader.messages():
            out[connection.topic].append(reader.deserialize(raw, connection.msgtype))
    return out


def records_on_disk(bag):
    """SearchRecords already in the bag's MCAP file while the search runs (rosbags objects)."""
    path = pathlib.Path(bag) / f"{pathlib.Path(bag).name}.mcap"
    try:
        channels, messages = bags.read_unfinished_mcap(path)
    except (OSError, ValueError):  # not created yet, or still empty
        return []
    store = bags.typestore()
    return [
        store.deserialize_cdr(data, channels[cid][1])
        for cid, _t, data in messages
        if channels[cid][0] == "/search_records"
    ]


def wait_on_disk(bag, predicate, proc, timeout=30.0):
    """Poll the running search's bag until predicate(records) holds; returns the records.
    (The bag, not the records topic: a search can finish before a new subscriber matches.)"""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        records = records_on_disk(bag)
        if predicate(records):
            return records
        assert proc.alive, f"the search ended first:\n{log(proc)}"
        time.sleep(0.05)  # each look re-reads the file: leave the CPU to the search
    raise AssertionError(f"not in the bag within {timeout} s:\n{log(proc)}")


def expected_statuses(overrides):
    """index -> 'collision' or 'evaluated', from the core's pre-check of the same grid."""
    params = paper.search_params(SEARCH_YAML)
    p = {**params, **overrides}
    grid = grid_from_params(p)
    engine = Engine()
    joints = dict(zip(params["joint_names"], params["joint_positions"]))
    return {
        p.index: "collision"
        if engine.precheck("barrett", "phone", p.position, p.quaternion, joints)
        else "evaluated"
        for p in grid
    }


def log(proc):
    """The process's log so far (NodeProcess.output() fails once wait() closed the file)."""
    return proc.log_path.read_text(errors="replace")


def start_search(launch_node, bag, services, **params):
    return launch_node(
        "grasp_search",
        params_file=SEARCH_YAML,
        params={"services": services, "bag_path": str(bag), **params},
    )


def start_servers(launch_node, ros, namespaces):
    """grasp_analyzer servers in `namespaces`, their services up: (processes, service names)."""
    servers = [
        launch_node("grasp_analyzer", namespace=ns, params_file=CONFIG / "analyzer.yaml")
        for ns in namespaces
    ]
    names = [s.name_of("evaluate_grasp") for s in servers]
    for proc, name in zip(servers, names):
        ros.wait_for_service(EvaluateGrasp, name, proc=proc)
    return servers, names


def check_records(records, expected):
    """Every grid point exactly once, with the pre-check's status and a full result."""
    indices = [r.index for r in records]
    assert sorted(indices) == sorted(expected), "a grid point is missing or recorded twice"
    for r in records:
        assert r.status == expected[r.index], (r.index, r.status, r.message)
        assert list(r.coordinates) == ["y", "z"] and len(r.values) == 2
        assert r.request.hand == "barrett" and r.request.object == "phone"
        assert list(r.request.joints.name) == ["spread"]
        assert r.request.hand_pose == r.hand_pose
        if r.status == "evaluated":
            assert r.server and r.quality.status == "ok" and r.quality.contacts
            assert r.quality.epsilon >= 0.0 and r.quality.volume >= 0.0
            # the server evaluated the recorded request: its pose and its spread
            q, sent = r.quality.hand_pose, r.request.hand_pose
            for a, b in ((q.position, sent.position), (q.orientation, sent.orientation)):
                fields = ("x", "y", "z", "w") if hasattr(a, "w") else ("x", "y", "z")
                for f in fields:
                    assert getattr(a, f) == pytest.approx(getattr(b, f), abs=1e-12), (r.index, f)
            final = dict(zip(r.quality.joint_state.name, r.quality.joint_state.position))
            assert final["spread"] == pytest.approx(r.request.joints.position[0], abs=1e-12)
        else:
            assert r.server == "" and "pre-check" in r.message and not r.quality.contacts


def test_small_grid_against_a_server_every_point_once(analyzer, launch_node, tmp_path):
    bag = tmp_path / "small"
    proc = start_search(launch_node, bag, [analyzer.name_of("evaluate_grasp")], **SMALL)
    assert proc.wait(60) == 0, log(proc)
    out = log(proc)
    topics = read_bag(bag)
    records = topics["/search_records"]
    expected = expected_statuses(SMALL)
    assert len(expected) == 9
    check_records(records, expected)
    n_clear = sum(s == "evaluated" for s in expected.values())
    # progress: the last one says everything is done; best grasp: the top epsilon
    last = topics["/search_progress"][-1]
    assert (last.total, last.done) == (9, 9)
    assert last.collisions == 9 - n_clear and last.errors == 0
    fc = [r for r in records if r.status == "evaluated" and r.quality.force_closure]
    assert last.force_closure == len(fc)
    if fc:
        best = max(fc, key=lambda r: (r.quality.epsilon, r.quality.volume))
        assert topics["/best_grasp"][-1].index == best.index == last.best_index
        assert last.best_epsilon == pytest.approx(best.quality.epsilon)
        assert f"best epsilon {best.quality.epsilon:.4f}" in out
    assert f"points 9: valid {n_clear} (clear of the object), collision {9 - n_clear}" in out
    assert "wall time" in out and str(bag) in out


def test_two_servers_one_killed_mid_search_loses_nothing(launch_node, ros, tmp_path):
    servers, names = start_servers(launch_node, ros, ("/srv_a", "/srv_b"))
    bag = tmp_path / "killed"
    # a grid long enough (FINER: ~60 clear points, several seconds) that the kill lands
    # mid-search even on a loaded machine, and a timeout well above a loaded round trip
    search = start_search(launch_node, bag, names, request_timeout=5.0, **FINER)
    # kill server b (SIGKILL: no goodbye, DDS still shows its service for ~20 s) as soon as it
    # has answered once: it holds in_flight requests that it will never answer
    done = wait_on_disk(bag, lambda recs: any(r.server == names[1] for r in recs), search)
    servers[1].signal(signal.SIGKILL)
    killed_at = len(done)
    assert search.wait(120) == 0, log(search)
    records = read_bag(bag)["/search_records"]
    check_records(records, expected_statuses(FINER))
    by_server = collections.Counter(r.server for r in records if r.server)
    assert by_server[names[0]] > 0 and by_server[names[1]] > 0
    assert killed_at < len(records), "the kill came too late to matter"
    out = log(search)
    assert "re-queued" in out, out  # b's requests were retried ...
    lost = re.findall(re.escape(names[1]) + r" (\d+) answers, (\d+) lost", out)
    assert lost and int(lost[-1][1]) >= 1, out  # ... on a (the summary says so)


def test_a_stalled_server_has_its_requests_given_up_and_its_late_answers_dropped(
    launch_node, ros, tmp_path
):
    servers, names = start_servers(launch_node, ros, ("/stall_a", "/stall_b"))
    bag = tmp_path / "stalled"
    search = start_search(launch_node, bag, names, request_timeout=1.0, **FINEST)
    # stop server b (SIGSTOP: its requests wait unanswered) once it has answered: the search
    # gives its requests up after request_timeout and re-sends them to a; then b goes on and
    # answers them late, after the retries, which the search must drop
    done = wait_on_disk(bag, lambda recs: any(r.server == names[1] for r in recs), search)
    servers[1].signal(signal.SIGSTOP)
    try:
        deadline = time.monotonic() + 20
        while f"no answer from {names[1]}" not in log(search):
            assert time.monotonic() < deadline and search.alive, log(search)
            time.sleep(0.02)
    finally:
        servers[1].signal(signal.SIGCONT)
    b_before = sum(r.server == names[1] for r in records_on_disk(bag))
    assert search.alive, "the search ended before b went on"
    assert search.wait(90) == 0, log(search)
    records = read_bag(bag)["/search_records"]
    check_records(records, expected_statuses(FINEST))
    out = log(search)
    assert "re-queued" in out and "late answer" not in out, out
    assert "duplicates dropped 0" in out, out
    # b answered again after it went on (so it had answered its stale requests first: a
    # server answers in order): those stale answers reached the search and were dropped
    assert sum(r.server == names[1] for r in records) > b_before >= 1, out
    assert len(done) < len(records)


def test_contact_tolerance_is_the_prechecks(analyzer, launch_node, tmp_path):
    service = analyzer.name_of("evaluate_grasp")
    tight = start_search(launch_node, tmp_path / "tight", [service], **INTO_THE_FACE)
    loose = start_search(
        launch_node, tmp_path / "loose", [service], contact_tolerance=0.01, **INTO_THE_FACE
    )
    assert tight.wait(60) == 0, log(tight)
    assert loose.wait(60) == 0, log(loose)
    (by_precheck,) = read_bag(tmp_path / "tight")["/search_records"]
    assert by_precheck.status == "collision" and by_precheck.server == ""
    assert "pre-check" in by_precheck.message
    # 0.25 mm deep passes a 10 mm pre-check: sent, and the server (0.1 mm) finds the collision
    (by_server,) = read_bag(tmp_path / "loose")["/search_records"]
    assert by_server.status == "collision" and by_server.server == service
    assert "pre-check" not in by_server.message and "palm" in by_server.message


def test_search_killed_leaves_a_recoverable_bag(analyzer, launch_node, ros, tmp_path):
    """rosbags' MCAP writer puts nothing on disk before close (1 MiB chunks, footer and
    metadata.yaml at close); the node flushes a chunk per record, so after SIGKILL every record
    a subscriber saw is in the file and `grasp_search --recover` makes a readable bag of it."""
    seen = ros.subscribe(SearchRecord, "/search_records", qos=100)
    bag = tmp_path / "crash"
    proc = start_search(launch_node, bag, [analyzer.name_of("evaluate_grasp")], **FINE)
    on_disk = wait_on_disk(bag, lambda recs: sum(r.status == "evaluated" for r in recs) >= 3, proc)
    ros.spin_for(0.2)
    proc.signal(signal.SIGKILL)
    proc.wait(10)
    seen_indices = {r.index for r in seen} | {r.index for r in on_disk}
    assert (bag / "crash.mcap").stat().st_size > 0, log(proc)
    assert not (bag / "metadata.yaml").exists(), log(proc)
    with pytest.raises(FileNotFoundError):  # no metadata.yaml
        read_bag(bag)  # not readable as it is ...
    dst, n = bags.recover_bag(bag)  # ... but recoverable
    assert dst == tmp_path / "crash_recovered" and n > 0
    records = read_bag(dst)["/search_records"]
    indices = [r.index for r in records]
    assert len(indices) == len(set(indices)), indices
    assert seen_indices <= set(indices), (sorted(seen_indices), sorted(indices), log(proc))
    assert len(indices) < 87, "the search ended before the kill"
    expected = expected_statuses(FINE)
    assert all(r.status == expected[r.index] for r in records)


def test_search_interrupted_closes_its_bag(analyzer, launch_node, tmp_path):
    bag = tmp_path / "interrupted"
    proc = start_search(launch_node, bag, [analyzer.name_of("evaluate_grasp")], **FINE)
    on_disk = wait_on_disk(bag, lambda recs: sum(r.status == "evaluated" for r in recs) >= 2, proc)
    proc.signal(signal.SIGINT)
    assert proc.wait(15) == 130, log(proc)
    assert "INTERRUPTED" in log(proc)
    topics = read_bag(bag)
    records = topics["/search_records"]  # a complete bag, readable as is
    indices = [r.index for r in records]
    assert len(indices) == len(set(indices)) and {r.index for r in on_disk} <= set(indices)
    assert len(indices) < 87
    last = topics["/search_progress"][-1]  # progress is held back at most PROGRESS_PERIOD
    assert last.done == len(records) and last.total == 87  # ... and written at the interrupt


def test_no_server_gives_up_and_records_every_point(launch_node, tmp_path):
    bag = tmp_path / "nobody"
    t = time.monotonic()
    proc = start_search(launch_node, bag, ["/nobody/evaluate_grasp"], server_wait=1.0, **SMALL)
    assert proc.wait(30) == 1, log(proc)
    assert time.monotonic() - t < 20
    records = read_bag(bag)["/search_records"]
    expected = expected_statuses(SMALL)
    assert sorted(r.index for r in records) == sorted(expected)
    for r in records:
        want = "collision" if expected[r.index] == "collision" else "error"
        assert r.status == want and (want == "collision" or "no evaluate_grasp server" in r.message)
    assert "ABORTED" in log(proc)


def test_a_hand_without_settable_joints_searches_one_shot(launch_node, ros, tmp_path):
    """The jaw gripper (two closing joints, nothing a caller sets): joint_names unset or [] (the
    Barrett's spread was the default, and [] read as no value)."""
    models = str(ROOT / "test" / "data" / "models")
    server = launch_node(
        "grasp_analyzer",
        namespace="/jaw_search",
        params_file=CONFIG / "analyzer.yaml",
        params={"model_paths": [models]},
    )
    ros.wait_for_service(EvaluateGrasp, server.name_of("evaluate_grasp"), proc=server)
    bag = tmp_path / "jaw"
    params = {"hand": "jaw", "model_paths": [models], "joint_names": [], "joint_positions": []}
    proc = start_search(launch_node, bag, [server.name_of("evaluate_grasp")], **SMALL, **params)
    assert proc.wait(60) == 0, log(proc)
    records = read_bag(bag)["/search_records"]
    assert sorted(r.index for r in records) == list(range(9))
    assert all(r.request.hand == "jaw" and not r.request.joints.name for r in records)


def test_close_fingers_false_searches_the_joints_as_given(analyzer, launch_node, tmp_path):
    """close_fingers false with the pre-check on: the closing joints are given, and the
    pre-check takes them as the servers do (it refused them as if closing)."""
    bag = tmp_path / "as_given"
    joints = {"joint_names": ["spread", "f1_proximal", "f2_proximal", "f3_proximal"]}
    joints["joint_positions"] = [0.0, 0.3, 0.3, 0.3]
    proc = start_search(
        launch_node,
        bag,
        [analyzer.name_of("evaluate_grasp")],
        close_fingers=False,
        **SMALL,
        **joints,
    )
    assert proc.wait(60) == 0, log(proc)
    records = read_bag(bag)["/search_records"]
    assert sorted(r.index for r in records) == list(range(9))
    evaluated = [r for r in records if r.status == "evaluated"]
    assert evaluated and all(r.request.as_given for r in evaluated)


def test_bad_parameters_stop_the_node_with_a_message(launch_node, tmp_path):
    proc = start_search(launch_node, tmp_path / "bad", ["evaluate_grasp"], **{"grid.step": [0.015]})
    assert proc.wait(30) == 1
    assert "cannot start" in log(proc) and "'step'" in log(proc)


@pytest.mark.parametrize(
    "params, words",
    [
        ({"cone_edges": MAX_CONE_EDGES + 1}, ["cone_edges", "17", "16"]),
        ({"contact_tolerance": 0.0}, ["contact_tolerance", "out of range"]),
    ],
)
def test_parameters_the_servers_would_refuse_stop_the_start(launch_node, tmp_path, params, words):
    proc = start_search(launch_node, tmp_path / "refused", ["evaluate_grasp"], **params)
    assert proc.wait(30) == 1
    out = log(proc)
    assert "cannot start" in out and "Traceback" not in out, out
    for word in words:
        assert word in out, out


def _installed(*parts):
    path = installed(*parts)
    if path is None:
        pytest.fail(f"{'/'.join(parts)} not installed (run `bash tools/setup.sh`)")
    return path


def test_launch_file_names_what_is_installed():
    share = _installed("share", "grasp_quality_node")
    path = share / "launch" / "search.launch.xml"
    root = ET.parse(path).getroot()
    (node,) = root.iter("node")
    assert node.get("pkg") == "grasp_quality_node"
    exe = _installed("lib", node.get("pkg"), node.get("exec"))
    assert os.access(exe, os.X_OK)
    args = {a.get("name"): a.get("default") for a in root.iter("arg")}
    default = args["params_file"].replace("$(find-pkg-share grasp_quality_node)", str(share))
    assert pathlib.Path(default).is_file()
    assert yaml.safe_load(pathlib.Path(default).read_text()) == yaml.safe_load(
        SEARCH_YAML.read_text()
    )
    for param in node.iter("param"):
        if param.get("from"):
            assert param.get("from") == "$(var params_file)"
        else:
            assert param.get("name") in search_node.PARAMETERS
    # every parameter of the shipped file is one the node declares
    params = yaml.safe_load(SEARCH_YAML.read_text())["/**/grasp_search"]["ros__parameters"]
    assert set(params) <= set(search_node.PARAMETERS)


@pytest.mark.parametrize("where", ["under_a_file", "/proc/grasp_search_bag", "/dev/null/bag"])
def test_a_bag_path_that_cannot_be_written_is_one_line(launch_node, tmp_path, where):
    if where == "under_a_file":
        (tmp_path / "file").write_text("not a directory")
        where = str(tmp_path / "file" / "bag")
    proc = start_search(launch_node, where, ["evaluate_grasp"])
    assert proc.wait(30) == 1
    out = log(proc)
    assert "Traceback" not in out, out
    (line,) = [x for x in out.splitlines() if "cannot start" in x]
    assert "bag_path" in line and where in line and "cannot write" in line, out


def run_recover(installed, *args):
    import subprocess

    exe = installed("grasp_search")
    return subprocess.run(
        [str(exe), "--recover", *map(str, args)], capture_output=True, text=True, timeout=60
    )


def one_error_line(result, *words):
    assert result.returncode == 1, (result.returncode, result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    for word in words:
        assert str(word) in lines[0], (word, lines[0])


def test_every_recover_error_is_one_line(installed, tmp_path):
    one_error_line(run_recover(installed, tmp_path / "missing"), tmp_path / "missing", "no such")
    (tmp_path / "empty").mkdir()
    one_error_line(run_recover(installed, tmp_path / "empty"), tmp_path / "empty", "no .mcap")
    garbage = tmp_path / "garbage"
    garbage.mkdir()
    (garbage / "garbage.mcap").write_bytes(b"\x89MCAP0\r\n" + os.urandom(500))
    one_error_line(run_recover(installed, garbage), "garbage.mcap", "no readable MCAP")
    # a real (complete) bag recovers once; the second run finds its output there
    good = tmp_path / "good"
    with bags.BagWriter(good) as bag:
        bag.write("/search_records", SearchRecord(index=3), 1)
    first = run_recover(installed, good)
    assert first.returncode == 0 and "recovered 1 messages" in first.stdout, first.stderr
    assert read_bag(tmp_path / "good_recovered")["/search_records"][0].index == 3
    one_error_line(run_recover(installed, good), tmp_path / "good_recovered", "exists")
    one_error_line(run_recover(installed, good, "/dev/null/out"), "/dev/null/out", "cannot write")


def test_an_object_known_nowhere_refuses_to_start_naming_it_and_the_servers(
    analyzer, launch_node, tmp_path
):
    bag = tmp_path / "misspelt"
    service = analyzer.name_of("evaluate_grasp")
    proc = start_search(launch_node, bag, [service], object="phnoe", **SMALL)
    assert proc.wait(60) == 1, log(proc)
    out = log(proc)
    refusal = [line for line in out.splitlines() if "cannot start" in line]
    assert refusal and "unknown object id 'phnoe'" in refusal[0] and service in refusal[0], out
    assert "grid point" not in out  # no point was sent, none is an error
    assert read_bag(bag).get("/search_records", []) == []


def test_the_search_parameters_defaults_are_the_search_configs():
    """One home for the search's defaults: the nodes declare SearchConfig's, and a parameter
    set that leaves them out reads back as SearchConfig's."""
    from grasp_quality.experiments.search import SEARCH_DEFAULTS, read_config
    from grasp_quality_node import search_server

    shared = ("close_fingers", "cone_edges", "precheck", "services", "in_flight")
    shared += ("request_timeout", "retries", "server_wait", "bag_path")
    for name in shared:
        default = SEARCH_DEFAULTS[name]
        want = list(default) if isinstance(default, tuple) else default
        assert search_node.PARAMETERS[name][0] == want, name
        if name in search_server.PARAMETERS:
            assert search_server.PARAMETERS[name][0] == want, name
    params = paper.search_params(CONFIG / "search.yaml")
    config = read_config({k: v for k, v in params.items() if k not in shared})
    for name in shared:
        assert getattr(config, name) == SEARCH_DEFAULTS[name], name


@pytest.mark.parametrize(
    ("name", "args"),
    [
        ("grasp_search", ["--help"]),
        ("grasp_search_server", ["-h"]),
        ("grasp_analyzer", ["--help"]),
        ("grasp_search", ["--ros-args", "--log-level", "warn", "--", "--help"]),
    ],
)
def test_help_prints_the_usage_and_parameters_and_runs_nothing(name, args, tmp_path):
    """`NODE --help` (as `ros2 run ... --help`; also after the `--` that ends ROS arguments)
    prints what the node does and its parameters, exits 0, and starts nothing: grasp_search
    writes no bag."""
    import subprocess

    from grasp_quality.installed import executable

    done = subprocess.run(
        [str(executable(name)), *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert f"The `{name}` node" in done.stdout and "Parameters" in done.stdout, done.stdout
    assert "contact_tolerance" in done.stdout
    assert not any(tmp_path.iterdir())  # no bag, nothing written
