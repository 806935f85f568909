"""Search strategies (grasp_quality.experiments.planner): the grid as a strategy, the optimiser
(scipy's differential evolution behind ask/tell) on a problem whose optimum is known (the jaw
gripper on a box, best when centred) and on the paper's set-up, against the real Engine."""

import math
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_quality import GraspInputError
from grasp_quality.engine import Engine
from grasp_quality.experiments.grid import make_grid
from grasp_quality.experiments.planner import (
    GridStrategy,
    OptimizeStrategy,
    Outcome,
    best_so_far,
    evaluate_in_process,
    make_space,
    rotation_rpy,
)
from grasp_quality.geometry.transforms import quaternion_to_matrix
from grasp_quality.model import registry
from grasp_quality.status import RecordStatus

TOL = 1e-4
USER_MODELS = Path(__file__).resolve().parents[1] / "data" / "models"
# config/search.yaml: palm flat against the handset's +x side face
PAPER_BASE = ((0.02805, 0.0, 0.0), (0.5, -0.5, -0.5, 0.5))
PAPER_BOUNDS = (["y", "z"], [-0.105, -0.045], [0.105, 0.045])


def sphere_strategy(seed, evaluations=40, **kw):
    space = make_space((0, 0, 0), (0, 0, 0, 1), ["x", "y"], [-1.0, -0.5], [1.0, 0.5])
    return OptimizeStrategy(space, evaluations, seed, **kw)


def sphere_score(c):
    """A smooth test objective with its maximum at (0.3, -0.2); points with x < -0.6 'collide'."""
    x, y = c.values
    if x < -0.6:
        return Outcome(c.index, RecordStatus.COLLISION)
    return Outcome(c.index, RecordStatus.EVALUATED, 1.0 - (x - 0.3) ** 2 - (y + 0.2) ** 2)


def drive(strategy, score, chunk=None, reverse=False):
    """Ask/tell to the end; outcomes told in chunks of `chunk` (reversed when asked)."""
    while not strategy.finished:
        batch = strategy.ask(chunk)
        assert batch, "a strategy that is not finished must have something to ask"
        outcomes = [score(c) for c in batch]
        strategy.tell(outcomes[::-1] if reverse else outcomes)
    return [c.values for c, _ in strategy.history]


# ----------------------------------------------------------------------------- the space
def test_space_applies_offsets_rotations_and_joints():
    base_q = (0.5, -0.5, -0.5, 0.5)
    space = make_space(
        (0.02805, 0.0, 0.0),
        base_q,
        ["y", "yaw", "spread"],
        [-0.1, -1.0, 0.0],
        [0.1, 1.0, 3.0],
        joints={"spread": 0.0},
    )
    c = space.candidate([0.03, 0.4, 1.2], index=7, iteration=2)
    assert (c.index, c.iteration, c.coordinates) == (7, 2, ("y", "yaw", "spread"))
    np.testing.assert_allclose(c.position, [0.02805, 0.03, 0.0])
    assert dict(c.joints) == {"spread": 1.2}
    R0 = quaternion_to_matrix(base_q)
    R = quaternion_to_matrix(c.quaternion)
    # yaw turns the hand about its own z (the approach direction): that axis stays put
    np.testing.assert_allclose(R[:, 2], R0[:, 2], atol=1e-12)
    np.testing.assert_allclose(R0.T @ R, rotation_rpy(0.0, 0.0, 0.4), atol=1e-12)
    assert math.isclose(float(np.dot(R[:, 0], R0[:, 0])), math.cos(0.4), abs_tol=1e-12)
    # 'hand' frame: offsets along the base link's own axes
    hand_space = make_space((0, 0, 0), base_q, ["z"], [0.0], [0.1], frame="hand")
    np.testing.assert_allclose(hand_space.candidate([0.05], 0, 0).position, 0.05 * R0[:, 2])


def test_rotation_rpy_is_rz_ry_rx():
    def rx(a):
        return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    np.testing.assert_allclose(rotation_rpy(0.3, -0.7, 1.1), rz(1.1) @ ry(-0.7) @ rx(0.3))


@pytest.mark.parametrize(
    "coords, lo, hi, words",
    [
        (["y", "y"], [0, 0], [1, 1], "twice"),
        (["y"], [0, 0], [1], "one per coordinate"),
        (["y"], [1.0], [0.0], "below minimum"),
        (["y"], [0.0], [float("inf")], "finite"),
        ([], [], [], "no coordinates"),
        (["f1_prox"], [0.0], [1.0], "settable joint"),
        (["spread"], [0.0], [4.0], "limits"),
    ],
)
def test_space_rejects_bad_bounds_naming_them(coords, lo, hi, words):
    hand = registry.load_hand_by_id("barrett")
    with pytest.raises(GraspInputError, match=words):
        make_space(*PAPER_BASE, coords, lo, hi, hand=hand)


@pytest.mark.parametrize(
    "kw, words",
    [({"evaluations": 0}, "evaluations"), ({"evaluations": 2.5}, "evaluations"),
     ({"seed": -1}, "seed"), ({"seed": True}, "seed")],
)  # fmt: skip
def test_optimizer_rejects_bad_budget_and_seed(kw, words):
    space = make_space((0, 0, 0), (0, 0, 0, 1), ["x"], [0.0], [1.0])
    args = {"evaluations": 10, "seed": 0, **kw}
    with pytest.raises(GraspInputError, match=words):
        OptimizeStrategy(space, args["evaluations"], args["seed"])


# -------------------------------------------------------------------------- the grid
def test_grid_strategy_proposes_the_grid_in_index_order():
    grid = make_grid(*PAPER_BASE, ["y", "z"], [-0.03, -0.015], [0.03, 0.015], [0.015, 0.015])
    s = GridStrategy(grid, {"spread": 0.0})
    first = s.ask(4)
    assert [c.index for c in first] == [0, 1, 2, 3]
    rest = s.ask()
    assert [c.index for c in rest] == list(range(4, len(grid)))
    assert s.ask() == [] and not s.proposing and not s.finished
    for c in first + rest:
        p = grid[c.index]
        assert c.values == p.values and c.iteration == 0 and dict(c.joints) == {"spread": 0.0}
        np.testing.assert_array_equal(c.position, p.position)
        np.testing.assert_array_equal(c.quaternion, p.quaternion)
    s.tell([Outcome(c.index, RecordStatus.EVALUATED, float(c.index % 5)) for c in rest])
    s.tell([Outcome(c.index, RecordStatus.COLLISION) for c in first])
    assert s.finished and s.best[0].index == 4  # first of the ties at score 4
    with pytest.raises(GraspInputError, match="twice"):
        s.tell([Outcome(0, RecordStatus.COLLISION)])


# -------------------------------------------------------------------------- the optimiser
def test_optimizer_spends_exactly_its_budget_within_bounds():
    s = sphere_strategy(3, evaluations=37, population=8)
    drive(s, sphere_score)
    history = s.history
    assert [c.index for c, _ in history] == list(range(37))
    assert all(o is not None for _, o in history)
    # generations of 8 candidates, the last cut short: 4 full + 5 of the fifth
    iterations = [c.iteration for c, _ in history]
    assert iterations == sorted(iterations)
    assert [iterations.count(i) for i in range(max(iterations) + 1)] == [8, 8, 8, 8, 5]
    lo, hi = s.space.minimum, s.space.maximum
    assert all(np.all(lo <= c.values) and np.all(np.array(c.values) <= hi) for c, _ in history)
    # collisions were scored as failures, not crashes; the best is near the known maximum
    assert any(o.status == RecordStatus.COLLISION for _, o in history)
    best, outcome = s.best
    assert outcome.score > 0.95 and abs(best.values[0] - 0.3) < 0.25
    assert s.finished and not s.proposing and s.ask(5) == []


def test_optimizer_waits_for_the_whole_generation():
    s = sphere_strategy(0, evaluations=30, population=10)
    first = s.ask(4)
    assert len(first) == 4 and len(s.ask(100)) == 6  # the rest of generation 0
    assert s.ask(100) == []  # nothing new until every outcome is in
    s.tell([sphere_score(c) for c in first])
    assert s.ask(100) == [] and s.pending == 6
    s.tell([sphere_score(c) for c, o in s.history if o is None])
    second = s.ask(100)
    assert len(second) == 10 and {c.iteration for c in second} == {1}
    s.close()  # cancelled mid-run: the optimiser's thread ends
    assert not s.proposing and s._thread is None


def test_same_seed_same_evaluations_whatever_the_order_of_answers():
    a = drive(sphere_strategy(11), sphere_score)
    b = drive(sphere_strategy(11), sphere_score, chunk=3, reverse=True)
    c = drive(sphere_strategy(12), sphere_score)
    assert a == b  # bit-identical values, answers told in another order and grouping
    assert a != c
    assert sphere_strategy(11).ask(3)[0].values == a[0]


def test_base_configuration_is_in_the_first_generation():
    space = make_space((0, 0, 0), (0, 0, 0, 1), ["x", "spread"], [-0.2, 0.0], [0.1, 1.0])
    s = OptimizeStrategy(space, 10, 0, population=5)
    values = [c.values for c in s.ask()]
    assert (0.0, 0.0) in values
    s.close()


def test_best_so_far_is_the_running_maximum():
    s = sphere_strategy(1, evaluations=20, population=5)
    drive(s, sphere_score)
    curve = best_so_far(s.history)
    scores = [o.score if o.scored else -np.inf for _, o in s.history]
    assert len(curve) == 20 and np.all(np.diff(curve) >= 0)
    assert curve[-1] == max(scores) == s.best[1].score


# --------------------------------------------------------------- against the real Engine
@pytest.fixture()
def jaw_and_box(tmp_path, monkeypatch):
    """The jaw gripper of test/data/models and a 30 x 40 x 50 mm wooden box, as files."""
    d = tmp_path / "objects" / "box"
    d.mkdir(parents=True)
    trimesh.creation.box((0.03, 0.04, 0.05)).export(d / "box.stl")
    (d / "box.yaml").write_text("mesh: box.stl\nmaterial: wood\nmass: 0.06\n")
    monkeypatch.setenv(
        "GRASP_QUALITY_MODEL_PATH", os.pathsep.join([str(USER_MODELS), str(tmp_path)])
    )
    registry.clear_caches()
    yield Engine(tolerance=TOL)
    registry.clear_caches()


def test_seeded_optimizer_finds_the_centred_jaw_grasp(jaw_and_box):
    """The jaws close on the box's 40 mm faces; sliding the gripper along x (the jaws' width,
    the box is 30 mm wide) moves the contacts off the centre of gravity, so epsilon is highest
    when centred (x = 0), by symmetry; z (how deep the jaws reach) matters less."""
    engine = jaw_and_box
    z0 = -0.027  # the base 2 mm below the box
    space = make_space((0.0, 0.0, z0), (0, 0, 0, 1), ["x", "z"], [-0.02, -0.01], [0.02, 0.0])

    def eps(x, z=0.0):
        return engine.evaluate("jaw", "box", (x, 0.0, z0 + z), (0, 0, 0, 1)).quality.epsilon

    centred = eps(0.0)
    assert eps(-0.01) < centred and eps(0.01) < centred  # the optimum is in the middle
    assert eps(0.01) == pytest.approx(eps(-0.01), rel=1e-6)

    runs = []
    for _ in range(2):
        s = OptimizeStrategy(space, 40, seed=5, population=8, start_at_base=False)
        history = evaluate_in_process(s, engine, "jaw", "box", batch=3)
        runs.append((s, history))
    (s, history), (s2, history2) = runs
    assert len(history) == 40
    for c, o in history:
        assert np.all(space.minimum <= c.values) and np.all(np.array(c.values) <= space.maximum)
        assert o.status == RecordStatus.EVALUATED
    best, outcome = s.best
    assert abs(best.values[0]) < 0.003, best.values
    assert outcome.score >= 0.97 * centred
    # the same seed: the same evaluations and the same best grasp
    assert [c.values for c, _ in history] == [c.values for c, _ in history2]
    assert [o.score for _, o in history] == [o.score for _, o in history2]
    assert s2.best[0].values == best.values


def test_collisions_and_refused_inputs_are_failures_not_crashes():
    """Points where the open hand penetrates the handset are collisions (pre-checked), a
    joint value the hand refuses is an error; the optimiser scores them low and runs on."""
    engine = Engine(tolerance=TOL)
    space = make_space(
        (0.0, 0.0, 0.0),  # the palm at the handset's centre: most of the box collides
        PAPER_BASE[1],
        ["x", "spread"],
        [0.0, 0.0],
        [0.06, 3.3],  # spread's upper limit is pi: values above are refused by the engine
    )
    s = OptimizeStrategy(space, 16, seed=2, population=8)
    history = evaluate_in_process(s, engine, "barrett", "phone")
    statuses = {o.status for _, o in history}
    assert len(history) == 16 and RecordStatus.COLLISION in statuses
    assert RecordStatus.ERROR in statuses or any(c.values[1] <= math.pi for c, _ in history)


def test_paper_setup_optimizer_matches_the_grid_within_its_budget():
    """The paper's set-up (config/search.yaml): palm against the side face, y and z free within
    the grid's bounds, spread 0. With no more evaluations than the grid's 105 points, the
    seeded optimiser (the default seed) finds an epsilon at least as high as the grid's best."""
    engine = Engine(tolerance=TOL)
    grid = make_grid(*PAPER_BASE, *PAPER_BOUNDS, [0.015, 0.015])
    g = GridStrategy(grid, {"spread": 0.0})
    evaluate_in_process(g, engine, "barrett", "phone")
    space = make_space(*PAPER_BASE, *PAPER_BOUNDS, joints={"spread": 0.0})
    s = OptimizeStrategy(space, len(grid))
    history = evaluate_in_process(s, engine, "barrett", "phone", batch=4)
    assert len(history) == len(grid) == 105
    assert s.best[1].score >= g.best[1].score


@pytest.mark.parametrize("objective", ["min_singular_value", "gravity_resistance"])
def test_seeded_optimizer_maximises_a_measure_of_the_registry(jaw_and_box, objective):
    """Any measure the service returns is an objective: each score is that measure of the
    evaluated grasp, computed apart (the smallest singular value of the wrench matrix by numpy's
    SVD; gravity resistance from the registry's compute with gravity along -z), the best is the
    largest of them, and the same seed gives the same run."""
    from grasp_quality.wrench_space.measures import compute, measure_request

    engine = jaw_and_box
    z0 = -0.027
    space = make_space((0.0, 0.0, z0), (0, 0, 0, 1), ["x", "z"], [-0.02, -0.01], [0.02, 0.0])
    request = measure_request([objective], gravity_direction=[0.0, 0.0, -1.0])

    def measured(c):
        ev = engine.evaluate("jaw", "box", c.position, c.quaternion, dict(c.joints))
        if objective == "min_singular_value":
            return float(np.linalg.svd(np.asarray(ev.quality.wrenches), compute_uv=False)[-1])
        return compute(request, ev.wrench_groups, ev.quality, ev.max_radius)[objective].value

    runs = []
    for _ in range(2):
        s = OptimizeStrategy(space, 16, seed=3, population=8, start_at_base=False)
        history = evaluate_in_process(
            s, engine, "jaw", "box", batch=4, objective=objective, measures=request
        )
        runs.append((s, history))
    (s, history), (_, history2) = runs
    assert len(history) == 16
    scores = [o.score for _, o in history]
    assert all(o.status == RecordStatus.EVALUATED for _, o in history)
    for c, o in history:
        assert o.score == pytest.approx(measured(c), rel=1e-9, abs=1e-12)
    assert max(scores) > min(scores)  # the measure varies over the box: a real objective
    assert s.best[1].score == max(scores)
    assert scores == [o.score for _, o in history2]


def test_unknown_objective_is_refused_naming_it(jaw_and_box):
    s = OptimizeStrategy(
        make_space((0, 0, -0.027), (0, 0, 0, 1), ["x"], [-0.01], [0.01]), 4, seed=0
    )
    with pytest.raises(GraspInputError, match="objective"):
        evaluate_in_process(s, jaw_and_box, "jaw", "box", objective="beauty")


def test_check_space_names_joints_the_hand_lacks_or_bounds_outside_its_limits():
    """The searches check a goal's space against the hand they load (planner.check_space):
    the ROS front ends built it without the hand, and spent the budget on points the pre-check
    then refused."""
    from grasp_quality.engine import Engine
    from grasp_quality.errors import GraspInputError
    from grasp_quality.experiments.planner import check_space, make_space

    hand, _ = Engine().load("barrett", "phone")
    base = ((0.02805, 0, 0), (0.5, -0.5, -0.5, 0.5))
    ok = make_space(*base, ["y", "spread"], [-0.01, 0.0], [0.01, 1.0])
    assert check_space(ok, hand) is ok
    for coords, lo, hi, words in (
        (["spread"], [-1.0], [5.0], "leave the joint's limits"),
        (["w"], [0.0], [1.0], "neither a pose coordinate .* nor a settable joint"),
        (["f1_proximal"], [0.0], [1.0], "settable joint"),
    ):
        space = make_space(*base, coords, lo, hi)  # no hand: not checked here
        with pytest.raises(GraspInputError, match=words):
            check_space(space, hand)


def test_an_optimize_search_without_coordinates_names_both_parameters():
    from grasp_quality.errors import GraspInputError
    from grasp_quality.experiments.planner import space_from_params

    params = {"base_position": [0.02805, 0, 0], "base_orientation": [0.5, -0.5, -0.5, 0.5]}
    with pytest.raises(GraspInputError, match="optimize.coordinates and grid.coordinates"):
        space_from_params(params)
