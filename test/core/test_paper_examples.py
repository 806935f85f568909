"""The paper's example grasps (config/examples.yaml) through the Engine, in-process: the
comparisons Miller & Allen draw must hold for our models
(grasp_quality.experiments.paper.paper_checks), and each preset must show the contacts the paper
describes."""

import numpy as np
import pytest

from grasp_quality.engine import Engine
from grasp_quality.experiments import paper
from grasp_quality.experiments.grid import grid_from_params
from grasp_quality.wrench_space.quality import evaluate_wrenches

CONFIG = paper._SOURCE_CONFIG.parent
NAMES = ("grasp1", "figure3", "grasp2", "grasp3", "grasp4")


@pytest.fixture(scope="module")
def engine():
    return Engine()


@pytest.fixture(scope="module")
def examples():
    return paper.load_examples(CONFIG / "examples.yaml")


@pytest.fixture(scope="module")
def evaluations(engine, examples):
    return {name: ex.evaluate(engine) for name, ex in examples.items()}


def test_presets_are_the_papers_examples(examples):
    assert tuple(examples) == NAMES
    for name, ex in examples.items():
        assert ex.quote.startswith('"') and ex.note, name
        np.testing.assert_allclose(np.linalg.norm(ex.quaternion), 1.0, atol=1e-9)
        assert (ex.paper is not None) == name.startswith("grasp"), name
    assert {ex.hand for ex in examples.values()} == {"barrett", "dlr"}


def test_every_preset_is_evaluated(evaluations):
    for name, ev in evaluations.items():
        assert ev.status == "ok", f"{name}: {ev.message}"
        assert ev.quality is not None


def test_the_papers_comparisons_hold(evaluations):
    checks = paper.paper_checks({n: ev.quality for n, ev in evaluations.items()})
    assert len(checks) == 7
    failed = [f"{c.name}: {c.detail}" for c in checks if not c.passed]
    assert not failed, "\n".join(failed)


def _links(ev, kind=None):
    return sorted(p.link for p in ev.patches if kind is None or p.type == kind)


def test_contacts_as_the_paper_describes(evaluations):
    g1, f3, g2, g3, g4 = (evaluations[n] for n in NAMES)
    # grasp 1 and 3: the palm flat against the side face (a plane contact), fingers around
    for ev in (g1, g3):
        palm = [p for p in ev.patches if p.link == "palm"]
        assert [p.type for p in palm] == ["plane"]
        np.testing.assert_allclose(palm[0].normal, [-1.0, 0.0, 0.0], atol=1e-9)
        assert {"f1_distal", "f2_distal", "f3_distal"} <= set(_links(ev))
    # figure 3: no palm; every contact faces up (its normals within the friction cone of +z)
    assert "palm" not in _links(f3)
    assert all(p.normal[2] > 0 for p in f3.patches)
    # grasp 2: three line contacts between the distal links and the side faces, no palm
    assert _links(g2) == ["f1_distal", "f2_distal", "f3_distal"] == _links(g2, "line")
    for p in g2.patches:
        assert abs(abs(p.normal[0]) - 1.0) < 1e-9, p  # a side face x = +/-28 mm
    # grasp 4: the curved palm along two lines, rounded fingertips at points on the other side
    assert _links(g4, "line") == ["palm", "palm"] and len(g4.patches) == 5
    tips = [p for p in g4.patches if p.type == "point"]
    assert {p.link for p in tips} == {"fore_distal", "middle_distal", "ring_distal"}
    palm_x = {np.sign(p.position[0]) for p in g4.patches if p.link == "palm"}
    assert palm_x == {1.0} and all(p.position[0] < 0 for p in tips)


def _search_params():
    return paper.search_params(CONFIG / "search.yaml")


def test_grasp3_is_the_best_point_of_the_grid_search(engine, examples):
    """The grasp-3 preset is the grid point of config/search.yaml with the highest epsilon (the
    search the demo runs over ROS, here in-process)."""
    p = _search_params()
    grid = grid_from_params(p)
    joints = dict(zip(p["joint_names"], (float(v) for v in p["joint_positions"])))
    best, best_key = None, (-1.0, -1.0)
    for point in grid:
        if engine.precheck(p["hand"], p["object"], point.position, point.quaternion, joints):
            continue
        q = engine.evaluate(
            p["hand"], p["object"], point.position, point.quaternion, joints
        ).quality
        if q.force_closure and (q.epsilon, q.volume) > best_key:
            best, best_key = point, (q.epsilon, q.volume)
    ex = examples["grasp3"]
    assert best is not None
    np.testing.assert_allclose(
        best.position,
        ex.position,
        atol=1e-9,
        err_msg=f"best grid point {best.values} (epsilon {best_key[0]:.4f})",
    )
    np.testing.assert_allclose(
        best.quaternion, ex.quaternion / np.linalg.norm(ex.quaternion), atol=1e-9
    )
    assert joints == ex.joints


def _cube_grasp(scale=1.0):
    """A force-closure wrench set: +/- unit forces and torques, scaled."""
    return evaluate_wrenches(np.vstack([np.eye(6), -np.eye(6)]) * scale)


def test_checks_fail_when_the_comparisons_do_not_hold():
    good = _cube_grasp(1.0)
    up_only = evaluate_wrenches(
        np.array(
            [[0, 0, 1, 0, 0, 0], [0.5, 0, 1, 0, 0, 0], [-0.5, 0, 1, 0, 0, 0], [0, 0.5, 1, 0, 0, 0]],
            float,
        )
    )
    down_too = evaluate_wrenches(np.array([[0, 0, 1, 0, 0, 0], [0, 0, -0.2, 0, 0, 0]], float))
    results = {
        "grasp1": _cube_grasp(0.5),
        "grasp2": _cube_grasp(0.6),
        "grasp3": good,
        "figure3": up_only,
        "grasp4": _cube_grasp(0.4),
    }
    by_name = {c.name: c for c in paper.paper_checks(results)}
    assert by_name["grasp 1 beats grasp 2 (the palm helps)"].passed is False
    assert by_name["grasp 4 epsilon well below grasp 1's (< 0.5 x)"].passed is False
    assert by_name["figure-3 grip: no wrench with a force along -z"].passed is True
    assert by_name["figure-3 grip holds the handset against gravity"].passed is True
    results["figure3"] = down_too
    by_name = {c.name: c for c in paper.paper_checks(results)}
    assert by_name["figure-3 grip: no wrench with a force along -z"].passed is False
    # a missing result fails its checks instead of raising
    assert not all(c.passed for c in paper.paper_checks({"grasp1": good}))


def test_volume_ranking_is_reported():
    same, by_eps, by_vol = paper.volume_ranking(
        {"grasp1": _cube_grasp(0.5), "grasp2": _cube_grasp(0.7)}
    )
    assert same and by_eps == by_vol == ["grasp2", "grasp1"]
