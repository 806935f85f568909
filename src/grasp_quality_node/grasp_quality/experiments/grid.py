"""Pose grids for the grid search (Miller & Allen 1999, section 4.1.1).

The paper fixes the hand's orientation, its x translation and the finger spread, and moves the
palm centre on a 15 mm grid over y and z. Here a grid is

    base pose (position, quaternion) of the hand base link in the object frame
    + varied coordinates: names among 'x', 'y', 'z', each with an inclusive range and a step,
      *offsets* from the base position, along the axes of `frame`:
        'object' (default, the paper's choice): the object frame's axes;
        'hand': the hand base link's own axes at the base orientation
                (e.g. 'z' = along the approach direction out of the palm).

The orientation never varies, so moving the base link moves every point of the hand (the palm
centre included) by the same offset: a grid of base positions is the paper's grid of palm
centres. For the Barrett hand the base link *is* the palm, with its origin at the palm face centre.

Points are numbered row-major in the order the coordinates are given (the last varies fastest,
as numpy.ndindex); index, values and pose of a point depend only on the grid's definition.

Which server evaluates which point, and the retries, are grasp_quality.experiments.dispatch.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality.defaults import MAX_GRID_POINTS
from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.transforms import normalize_quaternion, quaternion_to_matrix
from grasp_quality.validate import excerpt

#: names of the coordinates a grid can vary
COORDINATES = ("x", "y", "z")
#: frames whose axes the offsets are measured along
FRAMES = ("object", "hand")
#: a range end within this fraction of a step of the grid still belongs to the grid
STEP_SLACK = 1e-6
#: refuse grids larger than this (a typo in a step should not start a year-long search)
MAX_POINTS = MAX_GRID_POINTS


@dataclass(frozen=True)
class GridAxis:
    """One varied coordinate: `values` are start, start + step, ... up to stop (inclusive)."""

    name: str
    start: float
    stop: float
    step: float
    values: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class GridPoint:
    """A grid point: flat `index`, the varied coordinates' offsets `values` (metres, in the order
    of `coordinates`), and the hand base link pose in the object frame."""

    index: int
    coordinates: tuple[str, ...]
    values: tuple[float, ...]
    position: np.ndarray  # (3,) metres, object frame
    quaternion: np.ndarray  # (4,) (x, y, z, w), the base orientation

    @property
    def pose(self) -> np.ndarray:
        """(4, 4) homogeneous pose of the hand base link in the object frame."""
        T = np.eye(4)
        T[:3, :3] = quaternion_to_matrix(self.quaternion)
        T[:3, 3] = self.position
        return T


def _cap(max_points: int) -> int:
    """The points a grid may have: the caller's cap, never above MAX_POINTS."""
    return min(int(max_points), MAX_POINTS)


def cap_text(cap: int) -> str:
    """How a message names a cap on points (grids, a search's evaluations)."""
    return f"the cap of {cap} points"


def axis_values(
    start: float, stop: float, step: float, name: str = "coordinate", max_points: int = MAX_POINTS
) -> tuple[float, ...]:
    """start, start + step, ... <= stop (inclusive within STEP_SLACK of a step), as floats.

    Values are computed as start + i * step (no accumulated rounding) and rounded to 1e-12 m,
    so the same definition always gives the same numbers. start == stop gives one value.
    """
    try:
        start, stop, step = float(start), float(stop), float(step)
    except (TypeError, ValueError) as e:
        raise GraspInputError(f"grid coordinate '{name}': range and step must be numbers") from e
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise GraspInputError(
            f"grid coordinate '{name}': range [{start}, {stop}] and step {step} must be finite"
        )
    if stop < start:
        raise GraspInputError(f"grid coordinate '{name}': maximum {stop} is below minimum {start}")
    if step <= 0.0:
        if stop == start:
            return (round(start, 12),)
        raise GraspInputError(f"grid coordinate '{name}': step {step} must be positive")
    count = int(math.floor((stop - start) / step + STEP_SLACK)) + 1
    cap = _cap(max_points)
    if count > cap:
        raise GraspInputError(
            f"grid coordinate '{name}': {count} values (range "
            f"[{start}, {stop}], step {step}) exceed {cap_text(cap)}"
        )
    return tuple(round(start + i * step, 12) + 0.0 for i in range(count))


@dataclass(frozen=True, eq=False)
class PoseGrid:
    """A deterministic grid of hand poses; iterate it, index it, take len() of it."""

    base_position: np.ndarray  # (3,) metres, object frame
    base_quaternion: np.ndarray  # (4,) unit (x, y, z, w)
    frame: str  # 'object' | 'hand'
    axes: tuple[GridAxis, ...]

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    def __len__(self) -> int:
        return math.prod(len(a.values) for a in self.axes)

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def __getitem__(self, index: int) -> GridPoint:
        n = len(self)
        if not isinstance(index, (int, np.integer)) or isinstance(index, bool):
            raise TypeError(f"grid index must be an int, got {index!r}")
        if not 0 <= index < n:
            raise IndexError(f"grid index {index} outside 0..{n - 1}")
        multi = np.unravel_index(int(index), self.shape) if self.axes else ()
        values = tuple(a.values[i] for a, i in zip(self.axes, multi))
        offset = np.zeros(3)
        for a, v in zip(self.axes, values):
            offset[COORDINATES.index(a.name)] = v
        if self.frame == "hand":
            offset = quaternion_to_matrix(self.base_quaternion) @ offset
        position = np.round(self.base_position + offset, 12) + 0.0
        return GridPoint(
            int(index), self.coordinates, values, position, self.base_quaternion.copy()
        )

    def describe(self) -> str:
        """One line: e.g. 'y 15 values [-0.105, 0.105] step 0.015 x z 5 values ...'."""
        parts = [
            f"{a.name} {len(a.values)} values [{a.start:g}, {a.stop:g}] step {a.step:g}"
            for a in self.axes
        ]
        return (
            " x ".join(parts) or "a single pose"
        ) + f" ({len(self)} points, offsets along the {self.frame} frame's axes)"


def checked_base_pose(
    base_position: ArrayLike, base_quaternion: ArrayLike, frame: str, what: str
) -> tuple[np.ndarray, np.ndarray]:
    """(position (3,), unit quaternion (4,)) of a search's base pose, and `frame` checked
    against FRAMES; GraspInputError naming the field (`what`: 'grid' or 'optimize')."""
    try:
        position = np.asarray(base_position, dtype=float).reshape(-1)
    except (TypeError, ValueError) as e:
        raise GraspInputError(
            f"base position must be 3 numbers, got {excerpt(base_position)}"
        ) from e
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise GraspInputError(
            f"base position must be 3 finite numbers (x, y, z), got {position.tolist()}"
        )
    quaternion = normalize_quaternion(base_quaternion, "base orientation")
    if frame not in FRAMES:
        raise GraspInputError(f"{what} frame {excerpt(frame)} must be one of {', '.join(FRAMES)}")
    return position, quaternion


def make_grid(
    base_position: Sequence[float],
    base_quaternion: Sequence[float],
    coordinates: Sequence[str] = (),
    minimum: Sequence[float] = (),
    maximum: Sequence[float] = (),
    step: Sequence[float] = (),
    *,
    frame: str = "object",
    max_points: int = MAX_POINTS,
) -> PoseGrid:
    """A PoseGrid from a base pose and parallel lists (as ROS parameters come):

    base_position : (3,) metres, the hand base link in the object frame (grid offset zero).
    base_quaternion : (4,) (x, y, z, w), unit within 1e-6 (then normalised).
    coordinates : names among 'x', 'y', 'z', each at most once; [] is the base pose alone.
    minimum, maximum, step : per coordinate, metres: offsets from the base position.
    frame : 'object' (offsets along the object frame's axes) or 'hand' (along the base link's).
    Raises GraspInputError naming the bad coordinate or field.
    """
    position, quaternion = checked_base_pose(base_position, base_quaternion, frame, "grid")
    names = [str(c) for c in coordinates]
    lengths = {"minimum": len(minimum), "maximum": len(maximum), "step": len(step)}
    for key, n in lengths.items():
        if n != len(names):
            raise GraspInputError(
                f"grid: {len(names)} coordinates {names} but {n} values in "
                f"'{key}' (one per coordinate)"
            )
    axes = []
    for name, lo, hi, st in zip(names, minimum, maximum, step):
        if name not in COORDINATES:
            raise GraspInputError(
                f"grid coordinate {excerpt(name)} must be one of {', '.join(COORDINATES)}"
            )
        if name in (a.name for a in axes):
            raise GraspInputError(f"grid coordinate '{name}' given twice")
        values = axis_values(lo, hi, st, name, max_points)
        axes.append(GridAxis(name, float(lo), float(hi), float(st), values))
    grid = PoseGrid(position, quaternion, frame, tuple(axes))
    cap = _cap(max_points)
    if len(grid) > cap:
        raise GraspInputError(
            f"grid of {len(grid)} points ({' x '.join(map(str, grid.shape))}) exceeds "
            f"{cap_text(cap)}"
        )
    return grid


#: The search parameters a grid is made of (config/search.yaml, the grasp_search node's
#: parameters, a SearchGrasps goal): ROS's dotted names -> the `make_grid` argument.
GRID_PARAMETERS = {
    "base_position": "base_position",
    "base_orientation": "base_quaternion",
    "grid.coordinates": "coordinates",
    "grid.minimum": "minimum",
    "grid.maximum": "maximum",
    "grid.step": "step",
    "grid.frame": "frame",
}


def grid_from_params(params: Mapping, *, max_points: int | None = None) -> PoseGrid:
    """The PoseGrid of a search's parameters, the one way every caller builds it.

    params : a mapping with the dotted names of GRID_PARAMETERS (as `paper.search_params` reads
      config/search.yaml, the node reads its parameters, the action server a goal); other keys
      are ignored. base_position and base_orientation are required; a missing grid.* key is
      the empty list (grid.frame: 'object').
    max_points : a tighter cap than MAX_POINTS (e.g. a goal's, defaults.MAX_GOAL_GRID_POINTS).
    Raises GraspInputError naming the bad parameter.
    """
    for key in ("base_position", "base_orientation"):
        if key not in params:
            raise GraspInputError(f"grid parameters: '{key}' missing")
    grid = make_grid(
        params["base_position"],
        params["base_orientation"],
        params.get("grid.coordinates", ()),
        params.get("grid.minimum", ()),
        params.get("grid.maximum", ()),
        params.get("grid.step", ()),
        frame=params.get("grid.frame", "object"),
        max_points=MAX_POINTS if max_points is None else max_points,
    )
    return grid


__all__ = [
    "COORDINATES",
    "FRAMES",
    "GridAxis",
    "GridPoint",
    "PoseGrid",
    "axis_values",
    "cap_text",
    "make_grid",
    "grid_from_params",
    "GRID_PARAMETERS",
]
