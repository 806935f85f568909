"""The grasp planner (strategy 'optimize') through the servers: the grasp_search node and the
SearchGrasps action run a seeded optimisation against a real grasp_analyzer; its evaluations
are the ones the same seed gives in process through the Engine (so a seed gives the same
evaluations and the same best grasp whichever way it runs), every one recorded in the bag with
the strategy and its generation; cancelling mid-run leaves a complete bag."""

from __future__ import annotations

import math

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient

from grasp_quality.engine import Engine
from grasp_quality.experiments import paper
from grasp_quality.experiments.planner import OptimizeStrategy, evaluate_in_process, make_space
from grasp_quality_msgs.action import SearchGrasps


def _helpers(name):
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).with_name(name)
    spec = importlib.util.spec_from_file_location(f"_helpers_{name[:-3]}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_s = _helpers("test_search.py")
SEARCH_YAML, read_bag, log, start_search = _s.SEARCH_YAML, _s.read_bag, _s.log, _s.start_search

pytestmark = pytest.mark.ros

#: y and z within 15 mm of the handle's middle, the spread free: 2 generations of 12
COORDS, LOW, HIGH = ["y", "z", "spread"], [-0.015, -0.015, 0.0], [0.015, 0.015, math.pi]
BUDGET, SEED = 20, 7


def in_process(seed=SEED, budget=BUDGET):
    """The same optimisation in this process through the Engine: [(values, status, epsilon)]."""
    p = paper.search_params(SEARCH_YAML)
    space = make_space(
        p["base_position"],
        p["base_orientation"],
        COORDS,
        LOW,
        HIGH,
        joints=dict(zip(p["joint_names"], p["joint_positions"])),
    )
    s = OptimizeStrategy(space, budget, seed)
    history = evaluate_in_process(s, Engine(tolerance=p["contact_tolerance"]), "barrett", "phone")
    return [(c.values, str(o.status), o.score or 0.0) for c, o in history], s


def check_bag(records, budget):
    """Every evaluation once, in bounds, with the strategy and its generation."""
    indices = [r.index for r in records]
    assert sorted(indices) == list(range(budget)) and len(set(indices)) == budget
    for r in records:
        assert r.strategy == "optimize" and list(r.coordinates) == COORDS
        assert all(lo <= v <= hi for v, lo, hi in zip(r.values, LOW, HIGH))
        assert dict(zip(r.request.joints.name, r.request.joints.position)) == {
            "spread": r.values[2]
        }
        assert r.hand_pose.position.y == pytest.approx(r.values[0], abs=1e-12)
    iterations = [r.iteration for r in sorted(records, key=lambda r: r.index)]
    assert iterations == sorted(iterations) and iterations[0] == 0 and iterations[-1] >= 1


def test_grasp_search_node_optimizes_as_the_same_seed_in_process(analyzer, launch_node, tmp_path):
    bag = tmp_path / "optimize"
    proc = start_search(
        launch_node,
        bag,
        [analyzer.name_of("evaluate_grasp")],
        strategy="optimize",
        evaluations=BUDGET,
        seed=SEED,
        **{"optimize.coordinates": COORDS, "optimize.minimum": LOW, "optimize.maximum": HIGH},
    )
    assert proc.wait(120) == 0, log(proc)
    records = read_bag(bag)["/search_records"]
    check_bag(records, BUDGET)
    expected, strategy = in_process()
    got = [
        (tuple(r.values), r.status, r.quality.epsilon if r.status == "evaluated" else 0.0)
        for r in sorted(records, key=lambda r: r.index)
    ]
    assert [g[0] for g in got] == [e[0] for e in expected]  # the same evaluations
    assert [g[1] for g in got] == [e[1] for e in expected]
    np.testing.assert_allclose([g[2] for g in got], [e[2] for e in expected], rtol=1e-9)
    best = read_bag(bag)["/best_grasp"][-1]
    assert tuple(best.values) == strategy.best[0].values  # the same best grasp
    assert "optimize y [-0.015, 0.015]" in log(proc)


@pytest.fixture(scope="module")
def server(module_launcher, ros, analyzer, tmp_path_factory):
    proc = module_launcher(
        "grasp_search_server",
        namespace="/opt",
        params={
            "services": [analyzer.name_of("evaluate_grasp")],
            "bag_directory": str(tmp_path_factory.mktemp("optimize_bags")),
        },
    )
    client = ActionClient(ros.node, SearchGrasps, proc.name_of("search_grasps"))
    ros.wait_for_action(
        client, proc, optimize_goal(tmp_path_factory.mktemp("probe") / "bag", hand="no_such_hand")
    )
    return proc, client


def optimize_goal(bag, **over):
    p = paper.search_params(SEARCH_YAML)
    g = SearchGrasps.Goal(hand=p["hand"], object=p["object"], bag_path=str(bag))
    g.base_pose.position.x, g.base_pose.position.y, g.base_pose.position.z = p["base_position"]
    o = g.base_pose.orientation
    o.x, o.y, o.z, o.w = p["base_orientation"]
    g.coordinates, g.minimum, g.maximum = COORDS, LOW, HIGH
    g.joints.name, g.joints.position = ["spread"], [0.0]
    g.strategy, g.evaluations, g.seed = "optimize", BUDGET, SEED
    for key, value in over.items():
        setattr(g, key, value)
    return g


def run_goal(ros, client, g, feedback=None, cancel_when=None, timeout=120):
    future = client.send_goal_async(g, feedback_callback=feedback)
    ros.spin_until(future.done, 30)
    handle = future.result()
    assert handle is not None and handle.accepted, "no goal response within 30 s"
    if cancel_when is not None:
        assert ros.spin_until(cancel_when, 60)
        cancel = handle.cancel_goal_async()
        ros.spin_until(cancel.done, 10)
    result = handle.get_result_async()
    ros.spin_until(result.done, timeout)
    assert result.done(), "no result"
    return result.result()


def test_action_goal_optimizes_reproducibly(ros, server, tmp_path):
    proc, client = server
    answer = run_goal(ros, client, optimize_goal(tmp_path / "goal"))
    r = answer.result
    assert answer.status == GoalStatus.STATUS_SUCCEEDED and r.success, (r.message, proc.output())
    assert (r.total, r.done) == (BUDGET, BUDGET)
    records = read_bag(tmp_path / "goal")["/opt/search_records"]
    check_bag(records, BUDGET)
    expected, strategy = in_process()
    assert [tuple(x.values) for x in sorted(records, key=lambda x: x.index)] == [
        e[0] for e in expected
    ]
    assert r.has_best and tuple(r.best.values) == strategy.best[0].values
    assert r.best.quality.epsilon == pytest.approx(strategy.best[1].score, rel=1e-9)


def test_action_cancel_mid_optimization_leaves_a_complete_bag(ros, server, tmp_path):
    proc, client = server
    feedback = []
    bag = tmp_path / "cancelled"
    answer = run_goal(
        ros,
        client,
        optimize_goal(bag, evaluations=200),
        feedback=lambda f: feedback.append(f.feedback.progress),
        cancel_when=lambda: feedback and feedback[-1].done >= 15,
    )
    assert answer.status == GoalStatus.STATUS_CANCELED, proc.output()
    r = answer.result
    assert not r.success and 15 <= r.done < r.total == 200
    records = read_bag(bag)["/opt/search_records"]  # complete and readable as it is
    indices = [x.index for x in records]
    assert len(indices) == len(set(indices)) == r.done
    assert all(x.strategy == "optimize" for x in records)
    # the server takes the next goal: the optimiser of the cancelled one is gone
    again = run_goal(ros, client, optimize_goal(tmp_path / "after", evaluations=8))
    assert again.status == GoalStatus.STATUS_SUCCEEDED and again.result.done == 8


def test_bad_optimize_goals_are_refused_with_a_reason(ros, server, tmp_path):
    _, client = server
    for over, word in [
        ({"strategy": "anneal"}, "strategy"),
        ({"objective": "beauty"}, "objective"),
        ({"minimum": [0.01, -0.015, 0.0], "maximum": [0.0, 0.015, 1.0]}, "below minimum"),
    ]:
        answer = run_goal(ros, client, optimize_goal(tmp_path / word, **over))
        assert answer.status == GoalStatus.STATUS_ABORTED
        assert word in answer.result.message, answer.result.message
        assert not (tmp_path / word).exists()
