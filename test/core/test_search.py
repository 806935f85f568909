"""Pose grids of the grid search (grasp_quality.experiments.grid) and the shipped presets; the
dispatcher is in test_dispatch.py."""

import math

import numpy as np
import pytest

from grasp_quality.errors import GraspInputError
from grasp_quality.experiments.grid import axis_values, grid_from_params, make_grid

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
    assert math.copysign(1, axis_values(-0.0, 0, 1)[0]) > 0  # no -0.0 in a grid


@pytest.mark.parametrize(
    "args, words",
    [
        ((0.1, 0.0, 0.01), "below minimum"),
        ((0.0, 0.1, 0.0), "step"),
        ((0.0, 0.1, -0.01), "step"),
        ((0.0, float("nan"), 0.01), "finite"),
        ((0.0, 1e3, 1e-9), "exceed"),
    ],
)
def test_axis_values_rejects(args, words):
    with pytest.raises(GraspInputError, match=words):
        axis_values(*args, name="y")


def test_grid_is_row_major_and_deterministic():
    base = (0.02805, 0.0, 0.0)
    g = make_grid(
        base, PALM_ON_X_SIDE, ["y", "z"], [-0.015, -0.015], [0.015, 0.015], [0.015, 0.015]
    )
    assert g.shape == (3, 3) and len(g) == 9 and g.coordinates == ("y", "z")
    points = list(g)
    assert [p.index for p in points] == list(range(9))
    assert [p.values for p in points][:4] == [
        (-0.015, -0.015),
        (-0.015, 0.0),
        (-0.015, 0.015),
        (0.0, -0.015),
    ]
    for p in points:
        np.testing.assert_allclose(p.position, [0.02805, p.values[0], p.values[1]])
        np.testing.assert_allclose(p.quaternion, PALM_ON_X_SIDE)
        np.testing.assert_allclose(p.pose[:3, 3], p.position)
    # same definition, same points (and bit-identical numbers)
    again = make_grid(
        base, PALM_ON_X_SIDE, ["y", "z"], [-0.015, -0.015], [0.015, 0.015], [0.015, 0.015]
    )
    assert [(p.values, p.position.tobytes()) for p in again] == [
        (p.values, p.position.tobytes()) for p in points
    ]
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
    g = make_grid(
        (0.02805, 0, 0),
        PALM_ON_X_SIDE,
        ["z", "y"],
        [-0.01, 0.0],
        [0.0, 0.02],
        [0.01, 0.02],
        frame="hand",
    )
    # hand z (approach) is object -x: backing off by 1 cm moves the palm to +x
    first = g[0]
    assert first.values == (-0.01, 0.0)
    np.testing.assert_allclose(first.position, [0.03805, 0, 0], atol=1e-12)
    # hand y is object +z
    np.testing.assert_allclose(g[1].position, [0.03805, 0, 0.02], atol=1e-12)
    assert "hand frame" in g.describe()


BASE = {"base_position": (0.0, 0.0, 0.0), "base_orientation": (0.0, 0.0, 0.0, 1.0)}


def _axis(names, lo, hi, step):
    return {"grid.coordinates": names, "grid.minimum": lo, "grid.maximum": hi, "grid.step": step}


@pytest.mark.parametrize(
    "params, words",
    [
        (_axis(["w"], [0], [1], [1]), "one of x, y, z"),
        (_axis(["y", "y"], [0, 0], [1, 1], [1, 1]), "twice"),
        (_axis(["y"], [0, 0], [1], [1]), "'minimum'"),
        (_axis(["y"], [0], [1], []), "'step'"),
        ({"base_position": (0, 0), "grid.coordinates": []}, "base position"),
        ({"base_position": (0, float("nan"), 0)}, "base position"),
        ({"base_orientation": (0, 0, 0, 0)}, "base orientation"),
        ({"base_orientation": (0, 0, 0, 2)}, "norm"),
        ({"grid.frame": "palm"}, "frame"),
        (_axis(["x", "y", "z"], [0] * 3, [1] * 3, [0.001] * 3), "exceeds"),
    ],
)
def test_bad_grids_name_the_problem(params, words):
    with pytest.raises(GraspInputError, match=words):
        grid_from_params({**BASE, **params})


def test_grid_from_params_is_make_grid_of_the_dotted_names_and_caps():
    params = {**BASE, **_axis(["z"], [0.0], [0.02], [0.01]), "unrelated": 1}
    g = grid_from_params(params)
    assert g.coordinates == ("z",) and len(g) == 3 and g.frame == "object"
    assert [p.position[2] for p in g] == pytest.approx([0.0, 0.01, 0.02])
    with pytest.raises(GraspInputError, match="cap of 2 points"):
        grid_from_params(params, max_points=2)
    with pytest.raises(GraspInputError, match="base_orientation"):
        grid_from_params({"base_position": (0, 0, 0)})
    # a grid beyond every cap names the caller's cap (a goal's), not only the largest grid's
    huge = {**BASE, **_axis(["y", "z"], [0.0, 0.0], [2.1, 0.9], [0.001, 0.001])}
    with pytest.raises(GraspInputError, match=r"1893001 points \(2101 x 901\).*cap of 10000"):
        grid_from_params(huge, max_points=10000)
    with pytest.raises(GraspInputError, match="cap of 1000000 points"):
        grid_from_params(huge)
    long_axis = {**BASE, **_axis(["z"], [0.0], [2000.0], [0.001])}
    with pytest.raises(GraspInputError, match="'z': 2000001 values .* cap of 10000 points"):
        grid_from_params(long_axis, max_points=10000)


# --------------------------------------------------------------- the shipped search vs the models
def _shipped_search(name="search.yaml"):
    import pathlib

    import yaml

    path = pathlib.Path(__file__).resolve().parents[2] / "config" / name
    (params,) = [v["ros__parameters"] for v in yaml.safe_load(path.read_text()).values()]
    return params, grid_from_params(params)


def test_shipped_search_is_the_papers():
    params, grid = _shipped_search()
    assert grid.coordinates == ("y", "z") and grid.frame == "object"
    assert all(a.step == 0.015 for a in grid.axes)  # 15 mm increments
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
    clear = [
        p for p in grid if not engine.precheck("barrett", "phone", p.position, p.quaternion, joints)
    ]
    assert 10 <= len(clear) < len(grid)


def test_large_preset_is_the_paper_search_on_a_larger_grid():
    """config/search_large.yaml differs from config/search.yaml in the grid's extent only; on it
    the open hand is clear of the handset at least at the paper's 82 positions (on the side-face
    grid far fewer), most of them with the palm centre past the handset's ends."""
    from grasp_quality.engine import Engine
    from grasp_quality.experiments.paper import PAPER_GRID_VALID
    from grasp_quality.model import registry

    small_params, small = _shipped_search()
    params, large = _shipped_search("search_large.yaml")
    differ = {
        k for k in params.keys() | small_params.keys() if params.get(k) != small_params.get(k)
    }
    assert differ == {"grid.minimum", "grid.maximum"}
    assert large.shape[0] > small.shape[0] and large.shape[1] > small.shape[1]
    engine = Engine()
    joints = dict(zip(params["joint_names"], params["joint_positions"]))

    def clear(grid):
        return [
            p
            for p in grid
            if not engine.precheck("barrett", "phone", p.position, p.quaternion, joints)
        ]

    clear_small, clear_large = clear(small), clear(large)
    assert len(clear_small) < PAPER_GRID_VALID <= len(clear_large)
    ends = registry.load_object_by_id("phone").mesh.bounds[:, 1]  # the handset's y extent
    past = [p for p in clear_large if not ends[0] <= p.position[1] <= ends[1]]
    assert len(past) > len(clear_large) / 2
