"""The SearchGrasps action (grasp_search_server) across processes, against a real
grasp_analyzer: goal, feedback, result and the bag; cancel mid-search leaves a complete bag;
bad goals and a second goal while one runs are refused with a reason."""

from __future__ import annotations

import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState

from grasp_quality.defaults import MAX_GOAL_GRID_POINTS
from grasp_quality.experiments import paper
from grasp_quality_msgs.action import SearchGrasps


def _search_helpers():
    """test_search.py's grids and bag helpers (the same checks for both front ends)."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).with_name("test_search.py")
    spec = importlib.util.spec_from_file_location("_search_helpers", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_h = _search_helpers()
FINE, SEARCH_YAML, SMALL = _h.FINE, _h.SEARCH_YAML, _h.SMALL
check_records, expected_statuses, read_bag = _h.check_records, _h.expected_statuses, _h.read_bag

pytestmark = pytest.mark.ros


@pytest.fixture(scope="module")
def server(module_launcher, ros, analyzer, tmp_path_factory):
    bags_dir = tmp_path_factory.mktemp("action_bags")
    proc = module_launcher(
        "grasp_search_server",
        namespace="/act",
        params={"services": [analyzer.name_of("evaluate_grasp")], "bag_directory": str(bags_dir)},
    )
    client = ActionClient(ros.node, SearchGrasps, proc.name_of("search_grasps"))
    ros.wait_for_action(client, proc, goal(hand="no_such_hand"))
    return proc, client, bags_dir


def goal(**over):
    """The goal of config/search.yaml's grid with SMALL's range, fields overridden by `over`."""
    p = {**paper.search_params(SEARCH_YAML), **SMALL}
    g = SearchGrasps.Goal(hand=p["hand"], object=p["object"])
    g.base_pose.position.x, g.base_pose.position.y, g.base_pose.position.z = p["base_position"]
    o = g.base_pose.orientation
    o.x, o.y, o.z, o.w = p["base_orientation"]
    g.coordinates = list(p["grid.coordinates"])
    g.minimum, g.maximum, g.step = p["grid.minimum"], p["grid.maximum"], p["grid.step"]
    g.joints.name, g.joints.position = list(p["joint_names"]), list(p["joint_positions"])
    for key, value in over.items():
        setattr(g, key, value)
    return g


def send(ros, client, g, feedback=None, timeout=30):
    future = client.send_goal_async(g, feedback_callback=feedback)
    ros.spin_until(future.done, timeout)
    handle = future.result()
    assert handle is not None and handle.accepted
    return handle


def result_of(ros, handle, timeout=120):
    future = handle.get_result_async()
    ros.spin_until(future.done, timeout)
    assert future.done(), "no result"
    return future.result()


def test_goal_feedback_result_and_bag(ros, server, tmp_path):
    proc, client, _ = server
    feedback = []
    bag = tmp_path / "goal"
    handle = send(ros, client, goal(bag_path=str(bag)), lambda f: feedback.append(f.feedback))
    answer = result_of(ros, handle)
    r = answer.result
    assert answer.status == GoalStatus.STATUS_SUCCEEDED and r.success, (r.message, proc.output())
    expected = expected_statuses(SMALL)
    n_clear = sum(s == "evaluated" for s in expected.values())
    assert (r.total, r.done, r.evaluated) == (9, 9, n_clear)
    assert r.collisions == 9 - n_clear and r.errors == 0 and r.bag_path == str(bag)
    records = read_bag(bag)["/act/search_records"]
    check_records(records, expected)
    fc = [x for x in records if x.status == "evaluated" and x.quality.force_closure]
    assert r.force_closure == len(fc) and r.has_best == bool(fc)
    if fc:
        best = max(fc, key=lambda x: (x.quality.epsilon, x.quality.volume))
        assert r.best.index == best.index and r.best.quality.epsilon == best.quality.epsilon
    # feedback: SearchProgress while it runs (at most every PROGRESS_PERIOD), the last complete
    assert feedback and feedback[-1].progress.done == 9 and feedback[-1].progress.total == 9
    dones = [f.progress.done for f in feedback]
    assert dones == sorted(dones)


def test_cancel_mid_search_leaves_a_complete_bag(ros, server, tmp_path):
    proc, client, _ = server
    feedback = []
    bag = tmp_path / "cancelled"
    handle = send(
        ros,
        client,
        goal(
            minimum=FINE["grid.minimum"],
            maximum=FINE["grid.maximum"],
            step=FINE["grid.step"],
            bag_path=str(bag),
        ),
        lambda f: feedback.append(f.feedback.progress),
    )
    evaluated = lambda: feedback and feedback[-1].done - feedback[-1].collisions >= 3
    assert ros.spin_until(evaluated, 60), proc.output()
    cancel = handle.cancel_goal_async()
    ros.spin_until(cancel.done, 10)
    answer = result_of(ros, handle)
    assert answer.status == GoalStatus.STATUS_CANCELED, proc.output()
    r = answer.result
    assert not r.success and r.message == "cancelled" and r.done < r.total == 87
    topics = read_bag(bag)
    records = topics["/act/search_records"]  # complete and readable as it is
    indices = [x.index for x in records]
    assert len(indices) == len(set(indices)) == r.done
    assert topics["/act/search_progress"][-1].done == r.done  # the last progress is written
    expected = expected_statuses(FINE)
    assert all(x.status == expected[x.index] for x in records)


@pytest.mark.parametrize(
    "over, words",
    [
        ({"hand": "no_such_hand"}, ["no_such_hand"]),
        ({"minimum": [-0.015]}, ["'minimum'"]),
        ({"joints": None}, ["joint"]),
        # the fixed joints against the hand, before a bag is opened
        ({"joints": JointState(name=["sprad"], position=[0.0])}, ["'sprad'", "joint_names"]),
        (
            {"joints": JointState(name=["spread", "f1_proximal"], position=[0.0, 0.5])},
            ["'f1_proximal'", "closing joint"],
        ),
        ({"joints": JointState(name=["spread"], position=[9.0])}, ["'spread'", "limits"]),
        ({"step": [0.0, 0.015]}, ["step"]),
        ({"step": [-0.015, 0.015]}, ["step"]),
        (
            {"minimum": [-1.0, -1.0], "maximum": [1.0, 1.0], "step": [0.001, 0.001]},
            ["exceeds", str(MAX_GOAL_GRID_POINTS)],
        ),
        # the optimiser's space against the hand, before any point is spent on it
        (
            {
                "strategy": "optimize",
                "coordinates": ["spread"],
                "minimum": [-1.0],
                "maximum": [5.0],
                "step": [0.1],
                "evaluations": 10,
            },
            ["optimize", "spread", "limits"],
        ),
        (
            {
                "strategy": "optimize",
                "coordinates": ["w"],
                "minimum": [0.0],
                "maximum": [1.0],
                "step": [0.1],
                "evaluations": 10,
            },
            ["'w'", "settable joint"],
        ),
    ],
)
def test_bad_goals_are_refused_with_a_reason(ros, server, over, words):
    _, client, bags_dir = server
    if over.get("joints", 1) is None:
        g = goal()
        g.joints.name, g.joints.position = ["spread"], [0.0, 1.0]
    else:
        g = goal(**over)
    before = set(bags_dir.iterdir())
    answer = result_of(ros, send(ros, client, g))
    assert answer.status == GoalStatus.STATUS_ABORTED
    r = answer.result
    assert not r.success and r.message.startswith("goal refused")
    for word in words:
        assert word in r.message, r.message
    assert set(bags_dir.iterdir()) == before  # nothing recorded


def test_a_second_goal_while_one_runs_is_refused(ros, server, tmp_path):
    proc, client, _ = server
    running = send(
        ros,
        client,
        goal(
            minimum=FINE["grid.minimum"],
            maximum=FINE["grid.maximum"],
            step=FINE["grid.step"],
            bag_path=str(tmp_path / "first"),
        ),
    )
    second = result_of(ros, send(ros, client, goal(bag_path=str(tmp_path / "second"))))
    assert second.status == GoalStatus.STATUS_ABORTED and "busy" in second.result.message
    assert not (tmp_path / "second").exists()
    cancel = running.cancel_goal_async()
    ros.spin_until(cancel.done, 10)
    assert result_of(ros, running).status == GoalStatus.STATUS_CANCELED, proc.output()


def test_a_goal_whose_object_is_known_nowhere_is_aborted_with_the_reason(ros, server, tmp_path):
    proc, client, _ = server
    answer = result_of(ros, send(ros, client, goal(object="phnoe", bag_path=str(tmp_path / "b"))))
    r = answer.result
    assert answer.status == GoalStatus.STATUS_ABORTED and not r.success, proc.output()
    assert "unknown object id 'phnoe'" in r.message and "/gq_test/evaluate_grasp" in r.message
    assert r.done == 0 and r.errors == 0
