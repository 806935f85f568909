"""The ROS-free search: its config reader, tally and run, driven in-process by the real Engine
(the role the evaluate_grasp servers play over ROS)."""

from __future__ import annotations

import dataclasses
import pathlib

import pytest

from grasp_quality.engine import Engine
from grasp_quality.errors import GraspInputError
from grasp_quality.experiments import paper
from grasp_quality.experiments.grid import grid_from_params
from grasp_quality.experiments.search import (
    GridStrategy,
    Outcome,
    SearchRun,
    default_bag_path,
    read_config,
)
from grasp_quality.experiments.tally import SearchTally
from grasp_quality.status import RecordStatus, Status

SEARCH_YAML = pathlib.Path(__file__).resolve().parents[2] / "config" / "search.yaml"
#: 3 x 3 around the handle's middle (as test/ros/test_search.py's SMALL)
SMALL = {"grid.minimum": [-0.015, -0.015], "grid.maximum": [0.015, 0.015]}


@pytest.fixture(scope="module")
def engine():
    e = Engine()
    e.load("barrett", "phone")
    return e


def small_config(**over):
    return read_config({**paper.search_params(SEARCH_YAML), **SMALL, **over})


def test_read_config_reads_the_shipped_file():
    c = read_config(paper.search_params(SEARCH_YAML))
    assert (c.hand, c.object, c.object_frame) == ("barrett", "phone", "object")
    assert len(c.grid) == len(grid_from_params(paper.search_params(SEARCH_YAML))) == 105
    assert dict(c.joints) == {"spread": 0.0} and c.cone_edges == 0 and c.precheck
    assert c.services == ("evaluate_grasp",) and c.in_flight == 2 and c.retries == 3
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.hand = "dlr"  # frozen


@pytest.mark.parametrize(
    "over, words",
    [
        ({"hand": "../x"}, "hand"),
        ({"cone_edges": 17}, "cone_edges"),
        ({"cone_edges": 2}, "cone_edges"),
        ({"in_flight": 0}, "in_flight"),
        ({"retries": -1}, "retries"),
        ({"request_timeout": 0.0}, "request_timeout"),
        ({"server_wait": -1.0}, "server_wait"),
        ({"contact_tolerance": 0.0}, "contact_tolerance"),
        ({"services": ["", ""]}, "services"),
        ({"joint_names": ["spread", "x"]}, "joint_names"),
        ({"grid.step": [0.0, 0.015]}, "step"),
        ({"grid.step": [-0.015, 0.015]}, "step"),
    ],
)
def test_read_config_names_the_bad_parameter(over, words):
    with pytest.raises(GraspInputError, match=words):
        small_config(**over)


def test_read_config_caps_the_grid():
    with pytest.raises(GraspInputError, match="cap of 5 points"):
        read_config({**paper.search_params(SEARCH_YAML), **SMALL}, max_points=5)


def test_default_bag_path_never_exists(tmp_path):
    first = default_bag_path("barrett", "phone", tmp_path)
    first.mkdir()
    second = default_bag_path("barrett", "phone", tmp_path)
    assert second != first and not second.exists() and second.parent == tmp_path


def test_tally_counts_best_and_summary():
    grid = small_config().grid
    t = SearchTally(len(grid), ["a", "b"], started=0.0)
    assert not t.add(0, RecordStatus.COLLISION)
    assert t.add(1, RecordStatus.EVALUATED, force_closure=True, epsilon=0.1, volume=1.0, server="a")
    assert not t.add(2, RecordStatus.EVALUATED, force_closure=True, epsilon=0.1, volume=0.5)
    assert t.add(3, RecordStatus.EVALUATED, force_closure=True, epsilon=0.1, volume=2.0, server="b")
    assert not t.add(4, RecordStatus.EVALUATED, force_closure=False, epsilon=0.0, server="b")
    assert not t.add(5, RecordStatus.ERROR)
    assert t.done == 6 and t.force_closure == 3 and t.best.index == 3
    assert t.counts[RecordStatus.EVALUATED] == 4 and t.per_server == {"a": 1, "b": 2}
    text = t.summary(
        "title", grid, lost={"a": 0, "b": 1}, duplicates=0, bag="b (1 messages)", now=2.0
    )
    point = grid[3]
    assert "points 9: valid 7 (clear of the object), collision 1, evaluated 4, errors 1" in text
    assert f"best epsilon 0.1000, volume 2.0000 at grid point 3 (y={point.values[0]:+.4f}" in text
    assert "a 1 answers, 0 lost; b 2 answers, 1 lost; duplicates dropped 0" in text
    assert "wall time 2.0 s" in text and "bag: b (1 messages)" in text
    interrupted = t.summary("title", grid, interrupted=True, now=2.0)
    assert "INTERRUPTED: 6 of 9 points settled" in interrupted and "servers" not in interrupted


def test_the_best_grasp_is_the_objectives():
    """With objective volume the best grasp is the force-closure point of largest volume (the
    result, the best_grasp topic and the summary reported the highest epsilon instead)."""
    grid = small_config().grid
    t = SearchTally(len(grid), ["a"], started=0.0, objective="volume")
    assert t.add(0, RecordStatus.EVALUATED, force_closure=True, epsilon=0.3, volume=1.0, score=1.0)
    assert t.add(1, RecordStatus.EVALUATED, force_closure=True, epsilon=0.1, volume=2.0, score=2.0)
    assert not t.add(
        2, RecordStatus.EVALUATED, force_closure=True, epsilon=0.4, volume=0.5, score=0.5
    )
    assert not t.add(3, RecordStatus.EVALUATED, force_closure=False, volume=9.0, score=9.0)
    assert t.best.index == 1 and t.best.score == 2.0
    assert "best volume 2: best epsilon 0.1000, volume 2.0000 at grid point 1" in t.summary(
        "title", grid, now=1.0
    )


def test_a_run_ranks_its_points_by_its_objective(engine):
    config = small_config(objective="volume")
    records = []
    run = SearchRun(config, ["local"], engine, on_record=records.append)
    run_in_process(run, engine, config)
    closed = [r for r in records if r.outcome.force_closure]
    assert len(closed) >= 2
    assert run.tally.best.index == max(closed, key=lambda r: r.outcome.volume).index
    best = [r for r in records if r.best]
    assert best and best[-1].index == run.tally.best.index


def run_in_process(run, engine, config, answer_limit=None):
    """Drive `run` as the ROS driver does, with the Engine as the one server 'local'."""
    now, answered, records = 0.0, 0, []
    while not run.finished:
        sends = run.tick(now, {"local"})
        while sends:
            a = sends.pop(0)
            if answer_limit is not None and answered >= answer_limit:
                run.cancel()
                break
            point = config.grid[a.index]
            ev = engine.evaluate(
                config.hand, config.object, point.position, point.quaternion, dict(config.joints)
            )
            if ev.status == Status.OK:
                q = ev.quality
                outcome = Outcome(RecordStatus.EVALUATED, q.force_closure, q.epsilon, q.volume)
            else:
                outcome = Outcome(RecordStatus.COLLISION, message=ev.message)
            answered += 1
            if run.answered(a.id, now, outcome):
                sends += run.dispatch(now, {"local"})
        now += 0.02
    return records


def test_grid_run_settles_every_point_once_with_the_prechecks_status(engine):
    config = small_config()
    records = []
    run = SearchRun(config, ["local"], engine, on_record=records.append)
    run_in_process(run, engine, config)
    assert sorted(r.index for r in records) == list(range(9))
    for r in records:
        point = config.grid[r.index]
        hit = engine.precheck("barrett", "phone", point.position, point.quaternion, {"spread": 0})
        assert (r.outcome.status == RecordStatus.COLLISION) == bool(hit), r
        assert (r.server == "local") == (not hit)
    fc = [r for r in records if r.outcome.force_closure]
    assert run.tally.force_closure == len(fc)
    if fc:
        best = max(fc, key=lambda r: (r.outcome.epsilon, r.outcome.volume))
        assert run.tally.best.index == best.index and [r for r in records if r.best][-1] == best
    assert not run.aborted and not run.cancelled


def test_cancel_stops_dispatching_and_keeps_what_was_settled(engine):
    config = small_config(in_flight=1)
    records, forgotten = [], []
    run = SearchRun(config, ["local"], engine, on_record=records.append, on_forget=forgotten.append)
    run_in_process(run, engine, config, answer_limit=2)
    assert run.cancelled and run.finished
    evaluated = [r for r in records if r.server]
    assert len(evaluated) == 2 and len({r.index for r in records}) == len(records) < 9
    assert run.dispatch(0.0, {"local"}) == [] and run.tick(1.0, {"local"}) == []
    assert "CANCELLED" in run.summary("t")


def test_no_server_for_server_wait_records_the_rest_as_errors(engine):
    config = small_config(server_wait=1.0)
    records = []
    run = SearchRun(config, ["gone"], engine, on_record=records.append)
    now = 0.0
    while not run.finished:
        assert run.tick(now, set()) == []
        now += 0.5
    assert sorted(r.index for r in records) == list(range(9))
    assert all(r.outcome.status in (RecordStatus.COLLISION, RecordStatus.ERROR) for r in records)
    assert "no evaluate_grasp server" in run.aborted


def test_a_strategy_proposes_in_steps_and_observes_every_result(engine):
    config = small_config()

    class TwoSteps:
        """First the corners, then (after their results) the centre: an optimiser's shape."""

        def __init__(self):
            self.seen, self.step = [], 0

        def propose(self):
            self.step += 1
            if self.step == 1:
                return [0, 2, 6, 8]
            if len(self.seen) == 4 and 4 not in self.seen:
                return [4, 0]  # 0 again: ignored by the run
            return []

        def observe(self, index, outcome):
            self.seen.append(index)

        @property
        def exhausted(self):
            return 4 in self.seen or self.step > 50

    strategy = TwoSteps()
    records = []
    run = SearchRun(config, ["local"], engine, strategy=strategy, on_record=records.append)
    run_in_process(run, engine, config)
    assert sorted(strategy.seen) == [0, 2, 4, 6, 8] == sorted(r.index for r in records)


def test_grid_strategy_proposes_everything_once():
    g = GridStrategy(small_config().grid)
    assert not g.exhausted and g.propose() == list(range(9)) and g.exhausted and g.propose() == []


def test_a_bad_first_point_means_the_search_cannot_start(engine):
    config = small_config(joint_names=["no_such_joint"])
    run = SearchRun(config, ["local"], engine)
    with pytest.raises(GraspInputError, match="pre-check of grid point 0"):
        run.tick(0.0, {"local"})


def test_the_runs_prechecker_gives_what_precheck_gives(engine):
    """The run looks the models up once (Engine.prechecker): the same links at every point of
    the paper grid as Engine.precheck, collisions and clear points both present."""
    p = paper.search_params(SEARCH_YAML)
    grid = grid_from_params(p)
    check = engine.prechecker(p["hand"], p["object"])
    results = []
    for point in grid:
        joints = {"spread": 0.0}
        links = check(point.position, point.quaternion, joints)
        assert links == engine.precheck(
            p["hand"], p["object"], point.position, point.quaternion, joints
        )
        results.append(bool(links))
    assert any(results) and not all(results)


def test_clear_points_are_dispatched_before_the_whole_precheck_ends(engine):
    """A free server gets the first clear point while later points still wait for their
    pre-check (the servers do not wait for the whole pre-check)."""
    p = paper.search_params(SEARCH_YAML)
    config = read_config(p)
    run = SearchRun(config, ["local"], engine)
    now, sends = 0.0, []
    while not sends and not run.finished:
        sends = run.tick(now, {"local"})
        now += 0.02
    assert sends and run.prechecking


def test_a_measure_objective_is_added_to_the_requested_measures():
    """objective: any measure of the registry; the search then asks for it with every point
    (after the paper's two when no measures are listed, after the listed ones otherwise)."""
    c = small_config(strategy="optimize", objective="min_singular_value")
    assert c.objective == "min_singular_value"
    assert c.measures.names == ("epsilon_l1", "volume_l1", "min_singular_value")
    c = small_config(
        strategy="optimize",
        objective="gravity_resistance",
        measures=["isotropy"],
        gravity_direction=[0.0, 0.0, -1.0],
    )
    assert c.measures.names == ("isotropy", "gravity_resistance")
    c = small_config(strategy="optimize", objective="isotropy", measures=["isotropy"])
    assert c.measures.names == ("isotropy",)
    assert small_config(strategy="optimize").measures.names == ("epsilon_l1", "volume_l1")


@pytest.mark.parametrize(
    "over, words",
    [
        ({"objective": "beauty"}, "objective.*min_singular_value"),
        # a measure objective that needs an input the search does not give: refused by name
        ({"objective": "gravity_resistance"}, "gravity_direction"),
        ({"objective": "robust_epsilon_p05"}, "samples"),
        ({"objective": "task_scale"}, "task_wrenches"),
    ],
)
def test_a_measure_objective_without_its_inputs_is_refused(over, words):
    with pytest.raises(GraspInputError, match=words):
        small_config(strategy="optimize", **over)
