"""The exactly-once dispatcher of the grid search (grasp_quality.experiments.dispatch): every point
gets one result across servers that answer, answer late, lose requests or go away."""

import random

import pytest

from grasp_quality.errors import GraspInputError
from grasp_quality.experiments.dispatch import Dispatcher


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
        for a in late[:]:  # late answers arrive after their deadline
            if now > a.deadline + 0.5:
                late.remove(a)
                if dispatcher.answered(a.id, now):
                    recorded.append(a.index)
    return recorded


def test_every_point_once_across_servers_least_loaded():
    d = Dispatcher(range(10), ["a", "b"], in_flight=2, timeout=5, retries=2)
    first = d.assign(0.0)
    assert [(a.index, a.server) for a in first] == [(0, "a"), (1, "b"), (2, "a"), (3, "b")]
    assert d.assign(0.0) == []  # both servers full
    assert d.answered(first[1].id)  # b answers: b gets the next point
    assert [(a.index, a.server) for a in d.assign(0.0)] == [(4, "b")]
    recorded = [1] + _run(d, lambda a, now: "ok")  # 0, 2, 3 never answered: timed out, resent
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
    assert sorted(recorded) == list(range(12))  # each exactly once ...
    assert d.duplicates >= 1  # ... although some came twice


def test_server_gone_requeues_at_once():
    d = Dispatcher(range(4), ["a", "b"], in_flight=2, timeout=100, retries=1)
    sent = d.assign(0.0)
    gone = d.server_gone("b", 0.5)
    assert {a.index for a in gone} == {1, 3}
    again = d.assign(0.5, ready=["a"])
    assert again == []  # a is full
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
        d = Dispatcher(
            range(n), ["a", "b", "c"], in_flight=rng.randint(1, 3), timeout=2, retries=50
        )
        kinds = ["ok"] * 6 + ["drop", "lost", "late"]
        recorded = _run(d, lambda a, now, kinds=kinds: rng.choice(kinds))
        assert d.finished, trial
        assert sorted(recorded) == sorted(d.results) and len(set(recorded)) == len(recorded)
        assert sorted(list(d.results) + list(d.failed)) == list(range(n))


def test_fail_and_bad_arguments():
    d = Dispatcher([5, 6], ["a"])
    d.fail(5, "bad input")
    assert [a.index for a in d.assign(0.0)] == [6]
    assert d.failed == {5: "bad input"}
    for kwargs in (
        dict(servers=[]),
        dict(servers=["a", "a"]),
        dict(in_flight=0),
        dict(timeout=0),
        dict(retries=-1),
    ):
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
    assert not d.answered(sent[1].id)  # a late answer cannot record it twice


def test_a_lost_point_goes_to_another_server_and_a_dead_one_backs_off():
    d = Dispatcher(range(6), ["a", "b"], in_flight=1, timeout=2, retries=5)
    sent = d.assign(0.0)
    assert [(a.index, a.server) for a in sent] == [(0, "a"), (1, "b")]
    d.expire(2.0)  # both lost: each to the other server
    again = d.assign(2.0)
    assert again == []  # both blocked for 2 s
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
