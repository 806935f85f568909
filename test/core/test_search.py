"""Pose grids and the exactly-once dispatcher of the grid search (grasp_quality.search)."""
import math
import random

import numpy as np
import pytest

from grasp_quality.errors import GraspInputError
from grasp_quality.search import Dispatcher, axis_values, grid_from_mapping, make_grid

# palm flat against the +x side of the handset (config/search.yaml): palm +z -> object -x,
# palm +y -> object +z, palm +x -> object -y
PALM_ON_X_SIDE = (0.5, -0.5, -0.5, 0.5)


def test_axis_values_inclusive_and_exact():
    assert axis_values(-0.03, 0.03, 0.015) == (-0.03, -0.015, 0.0, 0.015, 0.03)
    assert axis_values(0.0, 0.1, 0.015) == tuple(round(0.015 * i, 12) for i in range(7))
    assert axis_values(0.2, 0.2, 0.0) == (0.2,)
    assert axis_values(0.2, 0.2, 0.01) == (0.2,)
    # a range end that float arithmetic puts a hair beyond the last step still counts
    assert len(axis_values(0.0, 0.3, 0.1)) == 4
    assert axis_values(-0.0, 0.0, 1.0) == (0.0,)
    assert math.copysign(1, axis_values(-0.0, 0, 1)[0]) > 0          # no -0.0 in a grid


@pytest.mark.parametrize("args, words", [
    ((0.1, 0.0, 0.01), "below minimum"),
    ((0.0, 0.1, 0.0), "step"),
    ((0.0, 0.1, -0.01), "step"),
    ((0.0, float("nan"), 0.01), "finite"),
    ((0.0, 1e3, 1e-9), "exceed"),
])
def test_axis_values_rejects(args, words):
    with pytest.raises(GraspInputError, match=words):
        axis_values(*args, name="y")


def test_grid_is_row_major_and_deterministic():
    base = (0.02805, 0.0, 0.0)
    g = make_grid(base, PALM_ON_X_SIDE, ["y", "z"], [-0.015, -0.015], [0.015, 0.015],
                  [0.015, 0.015])
    assert g.shape == (3, 3) and len(g) == 9 and g.coordinates == ("y", "z")
    points = list(g)
    assert [p.index for p in points] == list(range(9))
    assert [p.values for p in points][:4] == [(-0.015, -0.015), (-0.015, 0.0),
                                              (-0.015, 0.015), (0.0, -0.015)]
    for p in points:
        np.testing.assert_allclose(p.position, [0.02805, p.values[0], p.values[1]])
        np.testing.assert_allclose(p.quaternion, PALM_ON_X_SIDE)
        np.testing.assert_allclose(p.pose[:3, 3], p.position)
    # same definition, same points (and bit-identical numbers)
    again = make_grid(base, PALM_ON_X_SIDE, ["y", "z"], [-0.015, -0.015], [0.015, 0.015],
                      [0.015, 0.015])
    assert [(p.values, p.position.tobytes()) for p in again] == \
        [(p.values, p.position.tobytes()) for p in points]
    assert g[8].values == (0.015, 0.015)
    with pytest.raises(IndexError):
        g[9]


def test_order_of_coordinates_sets_the_fast_axis():
    g = make_grid((0, 0, 0), (0, 0, 0, 1), ["z", "y"], [0, 0], [0.01, 0.02], [0.01, 0.01])
    assert g.shape == (2, 3)
    assert [tuple(p.position[1:]) for p in g][:3] == [(0.0, 0.0), (0.01, 0.0), (0.02, 0.0)]


def test_palm_orientation_of_the_shipped_search():
    """The quaternion of config/search.yaml puts the palm normal along -x (into the +x face)
    and the finger 3 -> fingers 1, 2 direction (palm +y) along the handset's depth (+z)."""
    g = make_grid((0.02805, 0, 0), PALM_ON_X_SIDE)
    R = g[0].pose[:3, :3]
    np.testing.assert_allclose(R[:, 2], [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(R[:, 1], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(R[:, 0], [0, -1, 0], atol=1e-12)
    assert len(g) == 1 and g[0].values == () and g.coordinates == ()


def test_hand_frame_offsets_follow_the_base_orientation():
    g = make_grid((0.02805, 0, 0), PALM_ON_X_SIDE, ["z", "y"], [-0.01, 0.0], [0.0, 0.02],
                  [0.01, 0.02], frame="hand")
    # hand z (approach) is object -x: backing off by 1 cm moves the palm to +x
    first = g[0]
    assert first.values == (-0.01, 0.0)
    np.testing.assert_allclose(first.position, [0.03805, 0, 0], atol=1e-12)
    # hand y is object +z
    np.testing.assert_allclose(g[1].position, [0.03805, 0, 0.02], atol=1e-12)
    assert "hand frame" in g.describe()


@pytest.mark.parametrize("kwargs, words", [
    (dict(coordinates=["w"], minimum=[0], maximum=[1], step=[1]), "one of x, y, z"),
    (dict(coordinates=["y", "y"], minimum=[0, 0], maximum=[1, 1], step=[1, 1]), "twice"),
    (dict(coordinates=["y"], minimum=[0, 0], maximum=[1], step=[1]), "'minimum'"),
    (dict(coordinates=["y"], minimum=[0], maximum=[1], step=[]), "'step'"),
    (dict(position=(0, 0), coordinates=[]), "base position"),
    (dict(position=(0, float("nan"), 0)), "base position"),
    (dict(orientation=(0, 0, 0, 0)), "base orientation"),
    (dict(orientation=(0, 0, 0, 2)), "norm"),
    (dict(frame="palm"), "frame"),
    (dict(coordinates=["x", "y", "z"], minimum=[0] * 3, maximum=[1] * 3, step=[0.001] * 3),
     "exceeds"),
])
def test_bad_grids_name_the_problem(kwargs, words):
    with pytest.raises(GraspInputError, match=words):
        grid_from_mapping(kwargs)


# ------------------------------------------------------------------------------ the dispatcher
def _run(dispatcher, answer, *, steps=10_000, ready=None):
    """Drive `dispatcher` with `answer(attempt, now) -> 'ok' | 'drop' | 'lost' | 'late'`."""
    now = 0.0
    late = []
    recorded = []
    for _ in range(steps):
        if dispatcher.finished:
            break
        for a in dispatcher.assign(now, ready(now) if ready else None):
            kind = answer(a, now)
            if kind == "ok":
                if dispatcher.answered(a.id, now):
                    recorded.append(a.index)
            elif kind == "lost":
                dispatcher.lost(a.id, now)
            elif kind == "late":
                late.append(a)
            # 'drop': never answered: the timeout must catch it
        now += 1.0
        dispatcher.expire(now)
        for a in late[:]:      # late answers arrive after their deadline
            if now > a.deadline + 0.5:
                late.remove(a)
                if dispatcher.answered(a.id, now):
                    recorded.append(a.index)
    return recorded


def test_every_point_once_across_servers_least_loaded():
    d = Dispatcher(range(10), ["a", "b"], in_flight=2, timeout=5, retries=2)
    first = d.assign(0.0)
    assert [(a.index, a.server) for a in first] == [(0, "a"), (1, "b"), (2, "a"), (3, "b")]
    assert d.assign(0.0) == []          # both servers full
    assert d.answered(first[1].id)      # b answers: b gets the next point
    assert [(a.index, a.server) for a in d.assign(0.0)] == [(4, "b")]
    recorded = [1] + _run(d, lambda a, now: "ok")   # 0, 2, 3 never answered: timed out, resent
    assert d.finished and not d.failed
    assert sorted(recorded) == list(range(10)) == sorted(d.results)


def test_a_dead_server_loses_nothing_and_records_nothing_twice():
    d = Dispatcher(range(30), ["a", "b"], in_flight=2, timeout=3, retries=3)
    dead_after = 4.0
    recorded = _run(d, lambda a, now: "drop" if a.server == "b" and now >= dead_after else "ok")
    assert d.finished and not d.failed
    assert sorted(recorded) == list(range(30))
    assert sorted(d.results) == list(range(30))
    assert d.servers["b"].lost >= 1


def test_late_answers_are_recorded_once():
    d = Dispatcher(range(12), ["a", "b"], in_flight=1, timeout=2, retries=3)
    recorded = _run(d, lambda a, now: "late" if a.server == "a" else "ok")
    assert sorted(recorded) == list(range(12))      # each exactly once ...
    assert d.duplicates >= 1                         # ... although some came twice


def test_server_gone_requeues_at_once():
    d = Dispatcher(range(4), ["a", "b"], in_flight=2, timeout=100, retries=1)
    sent = d.assign(0.0)
    gone = d.server_gone("b", 0.5)
    assert {a.index for a in gone} == {1, 3}
    again = d.assign(0.5, ready=["a"])
    assert again == []                               # a is full
    for a in sent:
        if a.server == "a":
            assert d.answered(a.id)
    assert sorted(a.index for a in d.assign(0.6, ready=["a"])) == [1, 3]
    assert sorted(d.results) == [0, 2]


def test_retries_exhausted_gives_one_failure_per_point():
    d = Dispatcher(range(3), ["a"], in_flight=3, timeout=1, retries=1)
    recorded = _run(d, lambda a, now: "lost")
    assert recorded == [] and sorted(d.failed) == [0, 1, 2] and d.finished
    assert all("2 attempts" in why for why in d.failed.values())


def test_randomised_chaos_keeps_exactly_once():
    rng = random.Random(5)
    for trial in range(20):
        n = rng.randint(1, 40)
        d = Dispatcher(range(n), ["a", "b", "c"], in_flight=rng.randint(1, 3), timeout=2,
                       retries=50)
        kinds = ["ok"] * 6 + ["drop", "lost", "late"]
        recorded = _run(d, lambda a, now: rng.choice(kinds))
        assert d.finished, trial
        assert sorted(recorded) == sorted(d.results) and len(set(recorded)) == len(recorded)
        assert sorted(list(d.results) + list(d.failed)) == list(range(n))


def test_fail_and_bad_arguments():
    d = Dispatcher([5, 6], ["a"])
    d.fail(5, "bad input")
    assert [a.index for a in d.assign(0.0)] == [6]
    assert d.failed == {5: "bad input"}
    for kwargs in (dict(servers=[]), dict(servers=["a", "a"]), dict(in_flight=0),
                   dict(timeout=0), dict(retries=-1)):
        args = dict(servers=["a"]) | kwargs
        with pytest.raises(GraspInputError):
            Dispatcher(range(2), args.pop("servers"), **args)
    with pytest.raises(GraspInputError, match="twice"):
        Dispatcher([1, 1], ["a"])


def test_fail_all_settles_everything_once():
    d = Dispatcher(range(5), ["a"], in_flight=2)
    sent = d.assign(0.0)
    assert d.answered(sent[0].id)
    assert sorted(d.fail_all("no server")) == [1, 2, 3, 4]
    assert d.finished and d.assign(1.0) == [] and d.fail_all("again") == []
    assert not d.answered(sent[1].id)                # a late answer cannot record it twice


# --------------------------------------------------------------- the shipped search vs the models
def _shipped_search():
    import pathlib
    import yaml
    path = pathlib.Path(__file__).resolve().parents[2] / "config" / "search.yaml"
    (params,) = [v["ros__parameters"] for v in yaml.safe_load(path.read_text()).values()]
    return params, make_grid(params["base_position"], params["base_orientation"],
                             params["grid.coordinates"], params["grid.minimum"],
                             params["grid.maximum"], params["grid.step"],
                             frame=params["grid.frame"])


def test_shipped_search_is_the_papers():
    params, grid = _shipped_search()
    assert grid.coordinates == ("y", "z") and grid.frame == "object"
    assert all(a.step == 0.015 for a in grid.axes)                   # 15 mm increments
    assert dict(zip(params["joint_names"], params["joint_positions"])) == {"spread": 0.0}
    np.testing.assert_allclose(params["base_orientation"], PALM_ON_X_SIDE)
    # every value in the file that a ROS double parameter reads is written as a float
    for key in ("base_position", "base_orientation", "joint_positions"):
        assert all(isinstance(v, float) for v in params[key]), key
    for key in ("grid.minimum", "grid.maximum", "grid.step"):
        assert all(isinstance(v, float) for v in params[key]), key


def test_shipped_base_pose_puts_the_palm_flat_on_the_side_face():
    """At the base pose the open hand is clear of the handset, 0.2 mm closer the palm
    penetrates it: the palm face lies within the contact tolerance of the side face."""
    from grasp_quality.engine import Engine
    params, grid = _shipped_search()
    engine = Engine()
    joints = dict(zip(params["joint_names"], params["joint_positions"]))
    base = grid.base_position
    assert engine.precheck("barrett", "phone", base, grid.base_quaternion, joints) == ()
    closer = base - [0.0002, 0.0, 0.0]
    assert "palm" in engine.precheck("barrett", "phone", closer, grid.base_quaternion, joints)
    clear = [p for p in grid
             if not engine.precheck("barrett", "phone", p.position, p.quaternion, joints)]
    assert 10 <= len(clear) < len(grid)


def test_a_lost_point_goes_to_another_server_and_a_dead_one_backs_off():
    d = Dispatcher(range(6), ["a", "b"], in_flight=1, timeout=2, retries=5)
    sent = d.assign(0.0)
    assert [(a.index, a.server) for a in sent] == [(0, "a"), (1, "b")]
    d.expire(2.0)                                    # both lost: each to the other server
    again = d.assign(2.0)
    assert again == []                               # both blocked for 2 s
    again = d.assign(4.0)
    assert sorted((a.index, a.server) for a in again) == [(0, "b"), (1, "a")]
    assert d.answered(again[0].id) and d.answered(again[1].id)
    # b times out again and again: blocked 2, then 4, then 8 s
    now = 4.0
    blocks = []
    for _ in range(3):
        (a,) = [x for x in d.assign(now, ready=["b"])]
        d.expire(a.deadline)
        blocks.append(d.servers["b"].blocked_until - a.deadline)
        now = d.servers["b"].blocked_until
    assert blocks == [2.0, 4.0, 8.0]
