"""Pose grids for the grid search (Miller & Allen 1999, section 4.1.1) and the bookkeeping that
hands grid points to evaluation servers exactly once.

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

`Dispatcher` (no ROS here either) decides which grid point goes to which server, retries the
requests of a server that stops answering and guarantees that each point gets exactly one
result, however late or duplicated the answers are.
"""
from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .configuration import normalize_quaternion, quaternion_to_matrix
from .errors import GraspInputError

#: names of the coordinates a grid can vary
COORDINATES = ("x", "y", "z")
#: frames whose axes the offsets are measured along
FRAMES = ("object", "hand")
#: a range end within this fraction of a step of the grid still belongs to the grid
STEP_SLACK = 1e-6
#: refuse grids larger than this (a typo in a step should not start a year-long search)
MAX_POINTS = 1_000_000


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
    position: np.ndarray      # (3,) metres, object frame
    quaternion: np.ndarray    # (4,) (x, y, z, w), the base orientation

    @property
    def pose(self) -> np.ndarray:
        """(4, 4) homogeneous pose of the hand base link in the object frame."""
        T = np.eye(4)
        T[:3, :3] = quaternion_to_matrix(self.quaternion)
        T[:3, 3] = self.position
        return T


def axis_values(start, stop, step, name="coordinate") -> tuple[float, ...]:
    """start, start + step, ... <= stop (inclusive within STEP_SLACK of a step), as floats.

    Values are computed as start + i * step (no accumulated rounding) and rounded to 1e-12 m,
    so the same definition always gives the same numbers. start == stop gives one value.
    """
    try:
        start, stop, step = float(start), float(stop), float(step)
    except (TypeError, ValueError) as e:
        raise GraspInputError(f"grid coordinate '{name}': range and step must be numbers") from e
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise GraspInputError(f"grid coordinate '{name}': range [{start}, {stop}] and step "
                              f"{step} must be finite")
    if stop < start:
        raise GraspInputError(f"grid coordinate '{name}': maximum {stop} is below minimum {start}")
    if step <= 0.0:
        if stop == start:
            return (round(start, 12),)
        raise GraspInputError(f"grid coordinate '{name}': step {step} must be positive")
    count = int(math.floor((stop - start) / step + STEP_SLACK)) + 1
    if count > MAX_POINTS:
        raise GraspInputError(f"grid coordinate '{name}': {count} values (range "
                              f"[{start}, {stop}], step {step}) exceed {MAX_POINTS}")
    return tuple(round(start + i * step, 12) + 0.0 for i in range(count))


@dataclass(frozen=True, eq=False)
class PoseGrid:
    """A deterministic grid of hand poses; iterate it, index it, take len() of it."""
    base_position: np.ndarray     # (3,) metres, object frame
    base_quaternion: np.ndarray   # (4,) unit (x, y, z, w)
    frame: str                    # 'object' | 'hand'
    axes: tuple[GridAxis, ...]

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a.values) for a in self.axes)

    def __len__(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64)) if self.axes else 1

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
        return GridPoint(int(index), self.coordinates, values, position,
                         self.base_quaternion.copy())

    def describe(self) -> str:
        """One line: e.g. 'y 15 values [-0.105, 0.105] step 0.015 x z 5 values ...'."""
        parts = [f"{a.name} {len(a.values)} values [{a.start:g}, {a.stop:g}] step {a.step:g}"
                 for a in self.axes]
        return (" x ".join(parts) or "a single pose") + f" ({len(self)} points, offsets along " \
            f"the {self.frame} frame's axes)"


def make_grid(base_position, base_quaternion, coordinates: Sequence[str] = (),
              minimum: Sequence[float] = (), maximum: Sequence[float] = (),
              step: Sequence[float] = (), *, frame: str = "object") -> PoseGrid:
    """A PoseGrid from a base pose and parallel lists (as ROS parameters come):

    base_position : (3,) metres, the hand base link in the object frame (grid offset zero).
    base_quaternion : (4,) (x, y, z, w), unit within 1e-6 (then normalised).
    coordinates : names among 'x', 'y', 'z', each at most once; [] is the base pose alone.
    minimum, maximum, step : per coordinate, metres: offsets from the base position.
    frame : 'object' (offsets along the object frame's axes) or 'hand' (along the base link's).
    Raises GraspInputError naming the bad coordinate or field.
    """
    try:
        position = np.asarray(base_position, dtype=float).reshape(-1)
    except (TypeError, ValueError) as e:
        raise GraspInputError(f"base position must be 3 numbers, got {base_position!r}") from e
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise GraspInputError(f"base position must be 3 finite numbers (x, y, z), got "
                              f"{position.tolist()}")
    quaternion = normalize_quaternion(base_quaternion, "base orientation")
    if frame not in FRAMES:
        raise GraspInputError(f"grid frame {frame!r} must be one of {', '.join(FRAMES)}")
    names = [str(c) for c in coordinates]
    lengths = {"minimum": len(minimum), "maximum": len(maximum), "step": len(step)}
    for key, n in lengths.items():
        if n != len(names):
            raise GraspInputError(f"grid: {len(names)} coordinates {names} but {n} values in "
                                  f"'{key}' (one per coordinate)")
    axes = []
    for name, lo, hi, st in zip(names, minimum, maximum, step):
        if name not in COORDINATES:
            raise GraspInputError(f"grid coordinate {name!r} must be one of "
                                  f"{', '.join(COORDINATES)}")
        if name in (a.name for a in axes):
            raise GraspInputError(f"grid coordinate '{name}' given twice")
        values = axis_values(lo, hi, st, name)
        axes.append(GridAxis(name, float(lo), float(hi), float(st), values))
    grid = PoseGrid(position, quaternion, frame, tuple(axes))
    if len(grid) > MAX_POINTS:
        raise GraspInputError(f"grid of {len(grid)} points ({grid.shape}) exceeds {MAX_POINTS}")
    return grid


# ------------------------------------------------------------------------------------ dispatching
@dataclass
class Attempt:
    """One request in flight: grid point `index` sent to `server` as its `number`-th attempt."""
    id: int
    index: int
    server: str
    number: int
    sent: float
    deadline: float


@dataclass
class _Server:
    name: str
    outstanding: dict = field(default_factory=dict)   # attempt id -> Attempt
    blocked_until: float = -math.inf                  # not used before this time (timed out)
    lost: int = 0                                     # requests that timed out or were dropped
    answered: int = 0
    strikes: int = 0                                  # losses since its last answer


class Dispatcher:
    """Hands grid point indices to servers; every index ends with exactly one result.

    servers : names of the evaluation servers (e.g. service names).
    in_flight : requests outstanding per server at most.
    timeout : seconds after which an unanswered request counts as lost: its point goes back to
      the front of the queue, for a server that has not lost it when one is free (else the same
      one later), and the server gets no new work for `timeout` seconds, doubling with every
      further loss until it answers again (a dead server that still looks alive, as a killed
      DDS participant does until its lease expires, is probed ever more rarely).
    retries : how many times a point may be re-sent after lost attempts; a point whose
      1 + retries attempts are all lost gets a final failure (`failed`).
    The caller: `assign(now, ready)` -> attempts to send; `answered(attempt_id, now)` -> True when
    this answer is the point's result (record it), False when it is late or a duplicate (drop
    it); `lost(attempt_id, now)` when a send fails or the server vanished; `expire(now)` now
    and then. `finished` when every point has its result or failed.
    """

    def __init__(self, indices: Iterable[int], servers: Sequence[str], *, in_flight: int = 2,
                 timeout: float = 30.0, retries: int = 3):
        if not servers:
            raise GraspInputError("no evaluation servers given")
        if len(set(servers)) != len(servers):
            raise GraspInputError(f"servers given twice in {list(servers)}")
        if int(in_flight) < 1:
            raise GraspInputError(f"in_flight {in_flight} must be at least 1")
        if not timeout > 0:
            raise GraspInputError(f"request timeout {timeout} must be positive")
        if int(retries) < 0:
            raise GraspInputError(f"retries {retries} must be 0 or more")
        self.in_flight = int(in_flight)
        self.timeout = float(timeout)
        self.retries = int(retries)
        self.servers = {name: _Server(name) for name in servers}
        self._order = list(servers)          # round-robin order among equally loaded servers
        self._indices = tuple(int(i) for i in indices)
        self._queue = deque(self._indices)
        self._total = len(self._queue)
        if len(set(self._queue)) != self._total:
            raise GraspInputError("grid indices given twice")
        self._attempts: dict[int, Attempt] = {}       # id -> attempt, every attempt ever made
        self._tries: dict[int, int] = {}              # index -> attempts made
        self._open: dict[int, set] = {}               # index -> ids of its attempts in flight
        self._lost_on: dict[int, set] = {}            # index -> servers that lost it
        self.results: dict[int, int] = {}             # index -> attempt id of its result
        self.failed: dict[int, str] = {}              # index -> why it has no result
        self.duplicates = 0                           # answers dropped (late or repeated)
        self._ids = itertools.count()

    # state ---------------------------------------------------------------------------------
    @property
    def total(self) -> int:
        return self._total

    @property
    def done(self) -> int:
        return len(self.results) + len(self.failed)

    @property
    def finished(self) -> bool:
        return self.done == self._total

    @property
    def outstanding(self) -> int:
        return sum(len(s.outstanding) for s in self.servers.values())

    def attempt(self, attempt_id: int) -> Attempt:
        return self._attempts[attempt_id]

    def _settled(self, index: int) -> bool:
        return index in self.results or index in self.failed

    # scheduling ----------------------------------------------------------------------------
    def assign(self, now: float, ready: Iterable[str] | None = None) -> list[Attempt]:
        """New attempts to send now: least-loaded first among the `ready` servers (all when
        None) that are not blocked, at most `in_flight` each; ties in round-robin order."""
        ready = set(self.servers if ready is None else ready)
        out = []
        while self._queue:
            usable = [s for s in (self.servers[n] for n in self._order)
                      if s.name in ready and s.blocked_until <= now
                      and len(s.outstanding) < self.in_flight]
            if not usable:
                break
            index = self._queue[0]
            if self._settled(index):          # answered late while it waited for a retry
                self._queue.popleft()
                continue
            fresh = [s for s in usable if s.name not in self._lost_on.get(index, ())]
            server = min(fresh or usable, key=lambda s: len(s.outstanding))   # first of ties
            self._order.remove(server.name)                                   # ... goes last
            self._order.append(server.name)
            self._queue.popleft()
            number = self._tries.get(index, 0) + 1
            self._tries[index] = number
            a = Attempt(next(self._ids), index, server.name, number, now, now + self.timeout)
            self._attempts[a.id] = a
            server.outstanding[a.id] = a
            self._open.setdefault(index, set()).add(a.id)
            out.append(a)
        return out

    def answered(self, attempt_id: int, now: float | None = None) -> bool:
        """An answer to attempt `attempt_id` arrived. True: it is its point's one result."""
        a = self._attempts[attempt_id]
        server = self.servers[a.server]
        server.outstanding.pop(a.id, None)
        server.answered += 1
        server.strikes = 0
        server.blocked_until = -math.inf      # it answers again: use it again
        self._open.get(a.index, set()).discard(a.id)
        if self._settled(a.index):
            self.duplicates += 1
            return False
        self.results[a.index] = a.id
        return True

    def lost(self, attempt_id: int, now: float, reason: str = "no answer", *,
             block: bool = True) -> None:
        """Attempt `attempt_id` will not be answered (timed out, send failed, server gone)."""
        a = self._attempts[attempt_id]
        server = self.servers[a.server]
        if server.outstanding.pop(a.id, None) is None:
            return                            # already answered or already given up
        server.lost += 1
        self._lost_on.setdefault(a.index, set()).add(a.server)
        if block:
            server.strikes += 1
            server.blocked_until = now + self.timeout * 2 ** min(server.strikes - 1, 6)
        self._open.get(a.index, set()).discard(a.id)
        if self._settled(a.index) or self._open.get(a.index):
            return                            # has its result, or another attempt is in flight
        if self._tries.get(a.index, 0) > self.retries:
            self.failed[a.index] = (f"{reason}: {self._tries[a.index]} attempts lost "
                                    f"(last on {a.server})")
        else:
            self._queue.appendleft(a.index)   # retry first, on whichever server is free

    def server_gone(self, name: str, now: float) -> list[Attempt]:
        """Server `name` vanished: its outstanding attempts are lost (retried elsewhere)."""
        gone = list(self.servers[name].outstanding.values())
        for a in gone:
            self.lost(a.id, now, f"server {name} went away")
        return gone

    def expire(self, now: float) -> list[Attempt]:
        """Attempts past their deadline: marked lost (their points re-queued or failed)."""
        late = [a for s in self.servers.values() for a in s.outstanding.values()
                if a.deadline <= now]
        for a in late:
            self.lost(a.id, now, f"no answer from {a.server} within {self.timeout:g} s")
        return late

    def fail_all(self, reason: str) -> list[int]:
        """Give every point without a result its final failure (e.g. no server left); the
        attempts in flight are forgotten. Returns the indices failed now."""
        now = [i for i in self._indices if not self._settled(i)]
        for i in now:
            self.failed[i] = reason
        self._queue.clear()
        for s in self.servers.values():
            s.outstanding.clear()
        self._open.clear()
        return now

    def fail(self, index: int, reason: str) -> None:
        """Give point `index` its final failure without asking a server (e.g. bad input)."""
        if not self._settled(index):
            self.failed[index] = reason
            try:
                self._queue.remove(index)
            except ValueError:
                pass


def grid_from_mapping(spec: Mapping) -> PoseGrid:
    """A PoseGrid from a plain mapping with the keys of `make_grid` (position, orientation,
    coordinates, minimum, maximum, step, frame): handy for YAML and tests."""
    return make_grid(spec.get("position", (0.0, 0.0, 0.0)),
                     spec.get("orientation", (0.0, 0.0, 0.0, 1.0)),
                     spec.get("coordinates", ()), spec.get("minimum", ()),
                     spec.get("maximum", ()), spec.get("step", ()),
                     frame=spec.get("frame", "object"))


__all__ = ["COORDINATES", "FRAMES", "GridAxis", "GridPoint", "PoseGrid", "axis_values",
           "make_grid", "grid_from_mapping", "Attempt", "Dispatcher"]
