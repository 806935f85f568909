"""Search strategies: which hand configurations a grasp search evaluates, batch by batch.

A search run (the grasp_search node, the search_grasps action, or `evaluate_in_process` below)
drives a `Strategy` in an ask/tell loop and knows nothing about how points are chosen:

    while not strategy.finished:
        batch = strategy.ask(free_slots)      # candidates ready now ([] while it waits)
        ... evaluate them (in parallel, on any servers, in any order) ...
        strategy.tell(outcomes)               # one Outcome per candidate, any order, any time

Two strategies:

- `GridStrategy`: the paper's grid search (section 4.1.1), every point of a
  grasp_quality.experiments.grid.PoseGrid in index order; the candidates' index is the grid
  index, their iteration 0. It proposes every point at once (ask never waits).
- `OptimizeStrategy`: scipy.optimize.differential_evolution over a `SearchSpace` (any subset
  of the pose coordinates x, y, z, roll, pitch, yaw about the base pose and of the hand's
  settable joints, each within a minimum and a maximum), maximising one measure of the answers
  (epsilon by default). Differential evolution is population based: it proposes a whole
  generation at a time (`vectorized=True`), so a generation is one batch and its points go to
  the servers in parallel; the next generation is computed when every point of the last has an
  outcome. Collisions (pre-check or server) and failed evaluations score `failure_score`
  (below any measure), they never stop the run. The run is bounded by `evaluations`: exactly
  that many candidates are proposed (the last generation is cut short), then it ends.
  Reproducible: the seed fixes scipy's random generator and the outcomes are handed to the
  optimiser in candidate order whatever order they arrived in, so a seed gives the same
  sequence of candidates and the same best grasp.

  Why differential evolution: the quality landscape is flat (0) wherever the hand misses force
  closure and a plateau of penalties wherever it collides, with narrow valid regions between
  (the paper's grid: 25 of 105 points clear of the handset). A gradient-free, population-based
  global optimiser copes with that and batches naturally; scipy's is well kept, seeded and
  already a dependency. Its polishing step (L-BFGS-B, one point at a time) is turned off.

  scipy's optimiser calls an objective function and does not offer ask/tell; it runs in a helper
  thread whose objective hands each generation to `ask` and blocks until `tell` has all of it.
  Only one of the two threads runs at a time, so nothing depends on thread scheduling.

Configurations: translation offsets x, y, z (metres) are along the object frame's axes
(`frame` 'object', as the grid's default) or the base link's own ('hand'); roll, pitch, yaw
(radians) rotate the hand about its base link origin (the Barrett palm centre) and about the
base link's axes at the base orientation: R = R_base @ Rz(yaw) @ Ry(pitch) @ Rx(roll) (ROS's
roll-pitch-yaw). Any other coordinate name is a joint of the hand set before closing.
"""

from __future__ import annotations

import math
import queue
import threading
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from grasp_quality import validate
from grasp_quality.defaults import (
    DEFAULT_EVALUATIONS,
    DEFAULT_OBJECTIVE,
    DEFAULT_SEED,
    FAILURE_SCORE,
    OBJECTIVES,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.experiments.grid import PoseGrid, checked_base_pose
from grasp_quality.geometry.transforms import (
    matrix_to_quaternion,
    quaternion_to_matrix,
)
from grasp_quality.robustness import evaluate_measured
from grasp_quality.status import RecordStatus, SearchStrategy
from grasp_quality.wrench_space.measures import MeasureRequest, measure_request
from grasp_quality.wrench_space.measures.registry import DEFAULT_MEASURES, MEASURES

#: pose coordinates an optimiser can vary: translations (m) and rotations (rad)
POSE_COORDINATES = ("x", "y", "z", "roll", "pitch", "yaw")
TRANSLATIONS = ("x", "y", "z")
ROTATIONS = ("roll", "pitch", "yaw")


# --------------------------------------------------------------------------------- values
@dataclass(frozen=True, eq=False)
class Candidate:
    """One configuration to evaluate.

    index : its number in the run, 0.. in the order proposed (grid: the grid index).
    iteration : grid 0; optimize: the generation (0: the initial population).
    coordinates, values : the varied coordinates and their values (metres, radians, or the
      joint's unit), same order.
    position : (3,) metres, hand base link in the object frame; quaternion : (4,) (x, y, z, w).
    joints : name -> value of every joint set before closing (fixed and varied).
    """

    index: int
    iteration: int
    coordinates: tuple[str, ...]
    values: tuple[float, ...]
    position: np.ndarray
    quaternion: np.ndarray
    joints: Mapping[str, float]

    @property
    def pose(self) -> np.ndarray:
        """(4, 4) homogeneous pose of the hand base link in the object frame."""
        T = np.eye(4)
        T[:3, :3] = quaternion_to_matrix(self.quaternion)
        T[:3, 3] = self.position
        return T


@dataclass(frozen=True)
class Outcome:
    """What a candidate gave: `status` 'evaluated' | 'collision' | 'error' (RecordStatus) and,
    when evaluated, `score`: the objective measure (epsilon is 0 when not force closure)."""

    index: int
    status: str
    score: float | None = None

    @property
    def scored(self) -> bool:
        return self.status == RecordStatus.EVALUATED and self.score is not None


#: Every objective a search accepts: the answer's fields, then the measure registry's names.
OBJECTIVE_NAMES = (*OBJECTIVES, *MEASURES)


def check_objective(value: object) -> str:
    """`value` if it names an answer field (OBJECTIVES) or a registered measure (MEASURES);
    GraspInputError naming `objective` otherwise."""
    return validate.objective(value, tuple(MEASURES))


def objective_measures(objective: str, names: Sequence[str] = ()) -> tuple[str, ...]:
    """The measure names a search requests so that its answers carry `objective`: `names` (the
    search's `measures` parameter) with the objective appended when it is a registered measure
    not among them; `names` unchanged for 'epsilon' / 'volume' (fields of every answer). An
    empty `names` stands for the paper's two, which are kept when the objective is added."""
    names = tuple(names)
    if objective not in MEASURES or objective in names:
        return names
    return (*(names or DEFAULT_MEASURES), objective)


def score_of(measures: Mapping[str, float] | object, objective: str = DEFAULT_OBJECTIVE) -> float:
    """The objective's value from an answer: a mapping or an object with the measure as an
    attribute (a GraspQuality message, a QualityResult), or for a registered measure, its value
    in the object's `measures` (a mapping name -> value or MeasureValue, or a sequence of
    Measure messages with name and value)."""
    objective = check_objective(objective)
    if isinstance(measures, Mapping):
        value = measures[objective]
    elif objective in OBJECTIVES:
        value = getattr(measures, objective)
    else:
        value = measure_value(getattr(measures, "measures", ()), objective)
    return float(getattr(value, "value", value))


def objective_value(outcome: object, objective: str) -> float:
    """The value of `objective` (an OBJECTIVES field or a measure name) in an evaluated
    search Outcome (epsilon, volume, measures); KeyError when a measure is missing."""
    if objective in OBJECTIVES:
        return float(getattr(outcome, objective))
    return measure_value(outcome.measures, objective)


def measure_value(measures: Mapping[str, object] | Sequence[object], name: str) -> float:
    """The value of measure `name` in `measures` (a mapping name -> value or MeasureValue, or a
    sequence of items with `name` and `value`); KeyError when it is missing."""
    if isinstance(measures, Mapping):
        value = measures[name]
        return float(getattr(value, "value", value))
    for m in measures:
        if m.name == name:
            return float(m.value)
    raise KeyError(f"the answer carries no measure {name!r}")


# ---------------------------------------------------------------------------- the space
def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """(3, 3) Rz(yaw) @ Ry(pitch) @ Rx(roll), radians (ROS's fixed-axis roll-pitch-yaw)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True, eq=False)
class SearchSpace:
    """The box an optimiser searches: varied coordinates with bounds about a base configuration.

    base_position : (3,) metres, the hand base link in the object frame at offset zero.
    base_quaternion : (4,) unit (x, y, z, w), its orientation at zero rotation.
    frame : 'object' | 'hand', the axes of the translation offsets.
    coordinates : names among POSE_COORDINATES and joint names, each once.
    minimum, maximum : (k,) per coordinate (offsets for the pose, values for joints).
    joints : name -> value of the joints set at every point (the varied ones override).
    """

    base_position: np.ndarray
    base_quaternion: np.ndarray
    frame: str
    coordinates: tuple[str, ...]
    minimum: np.ndarray
    maximum: np.ndarray
    joints: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def dimensions(self) -> int:
        return len(self.coordinates)

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(float(lo), float(hi)) for lo, hi in zip(self.minimum, self.maximum)]

    @property
    def base_values(self) -> np.ndarray:
        """(k,) the base configuration's values (pose offsets 0, joints their fixed value or 0),
        clipped into the bounds."""
        v = np.array(
            [
                0.0 if c in POSE_COORDINATES else float(self.joints.get(c, 0.0))
                for c in self.coordinates
            ]
        )
        return np.clip(v, self.minimum, self.maximum)

    def configuration(self, values: Sequence[float]) -> tuple[np.ndarray, np.ndarray, dict]:
        """(position (3,), quaternion (4,), joints) at `values` (k,), in the object frame."""
        vals = dict(zip(self.coordinates, (float(v) for v in values)))
        R0 = quaternion_to_matrix(self.base_quaternion)
        offset = np.array([vals.get(c, 0.0) for c in TRANSLATIONS])
        if self.frame == "hand":
            offset = R0 @ offset
        position = np.round(self.base_position + offset, 12) + 0.0
        if any(c in vals for c in ROTATIONS):
            R = R0 @ rotation_rpy(*(vals.get(c, 0.0) for c in ROTATIONS))
            quaternion = matrix_to_quaternion(R)
        else:
            quaternion = self.base_quaternion.copy()
        joints = dict(self.joints)
        joints.update({c: v for c, v in vals.items() if c not in POSE_COORDINATES})
        return position, quaternion, joints

    def candidate(self, values: Sequence[float], index: int, iteration: int) -> Candidate:
        v = tuple(float(x) for x in values)
        position, quaternion, joints = self.configuration(v)
        return Candidate(
            int(index),
            int(iteration),
            self.coordinates,
            v,
            position,
            quaternion,
            MappingProxyType(joints),
        )


def make_space(
    base_position: Sequence[float],
    base_quaternion: Sequence[float],
    coordinates: Sequence[str],
    minimum: Sequence[float],
    maximum: Sequence[float],
    *,
    frame: str = "object",
    joints: Mapping[str, float] | None = None,
    hand: object = None,
) -> SearchSpace:
    """A SearchSpace from parallel lists (as ROS parameters come); GraspInputError naming the
    bad field. `hand` (a grasp_quality.model.hand.Hand), when given, checks that every varied
    joint is one of its settable joints and that its bounds lie within the joint's limits."""
    position, quaternion = checked_base_pose(base_position, base_quaternion, frame, "optimize")
    names = [str(c) for c in coordinates]
    if not names:
        raise GraspInputError("optimize: no coordinates to vary")
    for key, seq in (("minimum", minimum), ("maximum", maximum)):
        if len(seq) != len(names):
            raise GraspInputError(
                f"optimize: {len(names)} coordinates {names} but {len(seq)} values in "
                f"'{key}' (one per coordinate)"
            )
    if len(set(names)) != len(names):
        raise GraspInputError(f"optimize: a coordinate is given twice in {names}")
    lo, hi = [], []
    for name, a, b in zip(names, minimum, maximum):
        try:
            a, b = float(a), float(b)
        except (TypeError, ValueError) as e:
            raise GraspInputError(f"optimize coordinate '{name}': bounds must be numbers") from e
        if not (math.isfinite(a) and math.isfinite(b)):
            raise GraspInputError(f"optimize coordinate '{name}': bounds must be finite")
        if b < a:
            raise GraspInputError(f"optimize coordinate '{name}': maximum {b} is below minimum {a}")
        lo.append(a)
        hi.append(b)
    fixed = {str(k): float(v) for k, v in (joints or {}).items()}
    space = SearchSpace(
        position,
        quaternion,
        frame,
        tuple(names),
        np.array(lo),
        np.array(hi),
        MappingProxyType(fixed),
    )
    if hand is not None:
        check_space(space, hand)
    return space


def check_space(space: SearchSpace, hand: object) -> SearchSpace:
    """`space` when every coordinate it varies that is not a pose coordinate is a settable
    joint of `hand` (a grasp_quality.model.hand.Hand) with its bounds within the joint's
    limits; GraspInputError naming the coordinate otherwise (the searches check a goal's space
    against the hand they load, before any point is proposed)."""
    for name, a, b in zip(space.coordinates, space.minimum, space.maximum):
        if name in POSE_COORDINATES:
            continue
        if name not in hand.settable_joints:
            raise GraspInputError(
                f"optimize coordinate {name!r} is neither a pose coordinate "
                f"({', '.join(POSE_COORDINATES)}) nor a settable joint of hand "
                f"'{hand.id}' ({', '.join(hand.settable_joints) or 'none'})"
            )
        j = hand.joints[name]
        if a < j.lower - 1e-9 or b > j.upper + 1e-9:
            raise GraspInputError(
                f"optimize coordinate '{name}': bounds [{a:g}, {b:g}] leave the joint's "
                f"limits [{j.lower:g}, {j.upper:g}]"
            )
    return space


# ---------------------------------------------------------------------------- strategies
class Strategy(ABC):
    """Proposes candidates in batches (`ask`) and learns their outcomes (`tell`).

    `ask(n)` returns at most n new candidates ready now, [] when it waits for outcomes or has
    nothing left; `tell(outcomes)` takes outcomes of asked candidates, in any order and in any
    grouping. `finished` once it proposes no more and every candidate has its outcome.
    `history` is every (candidate, outcome) in candidate order, `best` the highest score.
    """

    name: SearchStrategy

    def __init__(self):
        self._asked: dict[int, Candidate] = {}
        self._told: dict[int, Outcome] = {}
        self._best: tuple[Candidate, Outcome] | None = None

    @property
    @abstractmethod
    def total(self) -> int:
        """Candidates this strategy proposes at most."""

    @abstractmethod
    def _next(self, n: int) -> list[Candidate]:
        """Up to n new candidates ready now."""

    def _learn(self, outcomes: list[Outcome]) -> None:  # noqa: B027 - optional hook
        """Called with newly told outcomes (subclasses use them)."""

    @property
    def proposing(self) -> bool:
        """True while it may still propose candidates."""
        return len(self._asked) < self.total

    def ask(self, n: int | None = None) -> list[Candidate]:
        n = self.total if n is None else int(n)
        if n <= 0:
            return []
        out = self._next(n)
        for c in out:
            self._asked[c.index] = c
        return out

    def tell(self, outcomes: Iterable[Outcome]) -> None:
        fresh = []
        for o in outcomes:
            if o.index not in self._asked:
                raise GraspInputError(f"outcome for candidate {o.index}, which was not asked")
            if o.index in self._told:
                raise GraspInputError(f"candidate {o.index} told twice")
            self._told[o.index] = o
            fresh.append(o)
            if o.scored and (self._best is None or o.score > self._best[1].score):
                self._best = (self._asked[o.index], o)
        if fresh:
            self._learn(fresh)

    @property
    def finished(self) -> bool:
        return not self.proposing and len(self._told) == len(self._asked)

    @property
    def pending(self) -> int:
        """Candidates asked and not yet told."""
        return len(self._asked) - len(self._told)

    @property
    def best(self) -> tuple[Candidate, Outcome] | None:
        """(candidate, outcome) of the highest score so far (the first of ties), None if none
        scored."""
        return self._best

    @property
    def history(self) -> list[tuple[Candidate, Outcome | None]]:
        return [(c, self._told.get(i)) for i, c in sorted(self._asked.items())]

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release what the strategy holds (the optimiser's thread); idempotent."""

    def describe(self) -> str:
        return str(self.name)


class GridStrategy(Strategy):
    """Every point of `grid` in index order, with `joints` set at each; iteration 0."""

    name = SearchStrategy.GRID

    def __init__(self, grid: PoseGrid, joints: Mapping[str, float] | None = None):
        super().__init__()
        self.grid = grid
        self.joints = MappingProxyType(dict(joints or {}))
        self._cursor = 0

    @property
    def total(self) -> int:
        return len(self.grid)

    def candidate(self, index: int) -> Candidate:
        p = self.grid[index]
        return Candidate(p.index, 0, p.coordinates, p.values, p.position, p.quaternion, self.joints)

    def _next(self, n):
        out = []
        while self._cursor < len(self.grid) and len(out) < n:
            out.append(self.candidate(self._cursor))
            self._cursor += 1
        return out

    def describe(self) -> str:
        return f"grid: {self.grid.describe()}"


class _Stop(BaseException):
    """Raised inside the optimiser's objective to end its run (budget spent, or closed)."""


class OptimizeStrategy(Strategy):
    """Differential evolution (scipy) over `space`, maximising the candidates' scores.

    evaluations : candidates proposed in all (the budget; the last generation is cut short).
    seed : seeds scipy's generator; the same seed gives the same candidates.
    population : candidates per generation (None: max(8, min(4 * dimensions, evaluations // 5)),
      capped by `evaluations`, at least 5, scipy's minimum).
    failure_score : the score of a collision or a failed evaluation (below every measure).
    start_at_base : put the base configuration (`space.base_values`) in the first generation.
    mutation, recombination : differential evolution's (scipy's meaning).
    """

    name = SearchStrategy.OPTIMIZE

    def __init__(
        self,
        space: SearchSpace,
        evaluations: int = DEFAULT_EVALUATIONS,
        seed: int = DEFAULT_SEED,
        *,
        population: int | None = None,
        failure_score: float = FAILURE_SCORE,
        start_at_base: bool = True,
        mutation: tuple[float, float] = (0.3, 0.7),
        recombination: float = 0.9,
    ):
        super().__init__()
        self.space = space
        self.evaluations = validate.evaluations(evaluations)
        self.seed = validate.seed(seed)
        if population is None:
            population = max(8, min(4 * space.dimensions, self.evaluations // 5))
        self.population = max(5, min(int(population), max(self.evaluations, 5)))
        self.failure_score = float(failure_score)
        self.start_at_base = bool(start_at_base)
        self.mutation, self.recombination = tuple(mutation), float(recombination)
        self._batch: list[Candidate] = []  # the generation being evaluated
        self._ready: list[Candidate] = []  # its candidates not asked yet
        self._iteration = -1
        self._next_index = 0
        self._exhausted = False
        self._cut = False
        self._to_optimiser: queue.Queue = queue.Queue()
        self._from_optimiser: queue.Queue = queue.Queue()
        self._thread: threading.Thread | None = None
        self.result = None  # scipy's OptimizeResult when it ended by itself
        self.error: BaseException | None = None

    @property
    def total(self) -> int:
        return self.evaluations

    @property
    def proposing(self) -> bool:
        return bool(self._ready) or (not self._exhausted and self._next_index < self.evaluations)

    # the optimiser's side (its own thread) ----------------------------------------------
    def _objective(self, X: np.ndarray) -> np.ndarray:
        """scipy's vectorized objective: X (k, S) -> (S,) costs (negated scores)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        self._from_optimiser.put(("batch", X.T.copy()))
        kind, costs = self._to_optimiser.get()
        if kind == "stop":
            raise _Stop
        return costs

    def _optimise(self):
        from scipy.optimize import differential_evolution

        k = self.space.dimensions
        x0 = self.space.base_values if self.start_at_base else None
        generations = max(1, math.ceil(self.evaluations / self.population))
        try:
            self.result = differential_evolution(
                self._objective,
                self.space.bounds,
                strategy="best1bin",
                maxiter=generations + 1,
                popsize=max(1, math.ceil(self.population / k)),
                init=self._initial_population(),
                tol=0.0,
                atol=-1.0,  # no convergence test: the budget ends the run
                mutation=self.mutation,
                recombination=self.recombination,
                rng=np.random.default_rng(self.seed),
                polish=False,
                updating="deferred",
                vectorized=True,
                x0=x0,
            )
            self._from_optimiser.put(("done", None))
        except _Stop:
            self._from_optimiser.put(("done", None))
        except BaseException as exc:  # noqa: BLE001 - reported to the caller, never hangs it
            self._from_optimiser.put(("error", exc))

    def _initial_population(self) -> np.ndarray:
        """(population, k) a scrambled Halton sequence over the bounds, seeded."""
        from scipy.stats import qmc

        k = self.space.dimensions
        sample = qmc.Halton(d=k, scramble=True, rng=np.random.default_rng(self.seed)).random(
            self.population
        )
        lo, hi = self.space.minimum, self.space.maximum
        return lo + sample * (hi - lo)

    # the caller's side ------------------------------------------------------------------
    def _receive(self):
        kind, payload = self._from_optimiser.get()
        if kind == "batch":
            self._iteration += 1
            room = self.evaluations - self._next_index
            rows = payload[:room]
            self._batch = [
                self.space.candidate(v, self._next_index + i, self._iteration)
                for i, v in enumerate(
                    np.round(np.clip(rows, self.space.minimum, self.space.maximum), 12) + 0.0
                )
            ]
            self._next_index += len(self._batch)
            self._ready = list(self._batch)
            self._cut = len(rows) < len(payload)
        else:
            self._exhausted = True
            self._batch, self._ready = [], []
            self._thread = None
            if kind == "error":
                self.error = payload
                raise payload

    def _next(self, n):
        if self._thread is None and not self._exhausted and self._iteration < 0:
            self._thread = threading.Thread(
                target=self._optimise, name="differential-evolution", daemon=True
            )
            self._thread.start()
            self._receive()
        out, self._ready = self._ready[:n], self._ready[n:]
        return out

    def _learn(self, outcomes):
        if not self._batch or any(c.index not in self._told for c in self._batch):
            return
        scores = np.array(
            [
                self._told[c.index].score if self._told[c.index].scored else self.failure_score
                for c in self._batch
            ]
        )
        if self._cut or self._next_index >= self.evaluations:
            self._stop()
            return
        self._to_optimiser.put(("costs", -scores))
        self._receive()

    def _stop(self):
        if self._thread is not None:
            self._to_optimiser.put(("stop", None))
            self._thread.join()
            self._thread = None
        self._exhausted = True
        self._batch, self._ready = [], []

    def close(self) -> None:
        """End the optimiser's thread (e.g. the run was cancelled); idempotent."""
        if self._thread is not None:
            self._stop()

    def describe(self) -> str:
        s = self.space
        box = ", ".join(
            f"{c} [{lo:g}, {hi:g}]" for c, lo, hi in zip(s.coordinates, s.minimum, s.maximum)
        )
        return (
            f"optimize (differential evolution): {box}; {self.evaluations} evaluations, "
            f"{self.population} per generation, seed {self.seed}"
        )


# --------------------------------------------------------------- parameters and the run
#: the optimiser's parameters (ROS's dotted names); empty coordinates: the grid's
OPTIMIZE_PARAMETERS = ("optimize.coordinates", "optimize.minimum", "optimize.maximum")


def space_from_params(params: Mapping, joints: Mapping[str, float] | None = None) -> SearchSpace:
    """The SearchSpace of a search's parameters: base_position, base_orientation, grid.frame and
    optimize.coordinates / optimize.minimum / optimize.maximum, or, when optimize.coordinates is
    empty or missing, the grid's coordinates and bounds (grid.coordinates, grid.minimum,
    grid.maximum; grid.step is not used). `joints`: set at every point (joint_names /
    joint_positions). GraspInputError naming the bad parameter."""
    for key in ("base_position", "base_orientation"):
        if key not in params:
            raise GraspInputError(f"optimize parameters: '{key}' missing")
    prefix = "optimize" if list(params.get("optimize.coordinates", ()) or ()) else "grid"
    if not list(params.get("grid.coordinates", ()) or ()) and prefix == "grid":
        raise GraspInputError(
            "parameters optimize.coordinates and grid.coordinates: optimize: no coordinates to "
            "vary (give optimize.coordinates, or a grid's)"
        )
    try:
        return make_space(
            params["base_position"],
            params["base_orientation"],
            list(params.get(f"{prefix}.coordinates", ())),
            list(params.get(f"{prefix}.minimum", ())),
            list(params.get(f"{prefix}.maximum", ())),
            frame=params.get("grid.frame", "object"),
            joints=joints,
        )
    except GraspInputError as exc:
        raise GraspInputError(f"parameters {prefix}.*: {exc}") from None


class RunStrategy:
    """An ask/tell `Strategy` in the protocol of grasp_quality.experiments.search.SearchRun
    (propose / observe / exhausted, by index), maximising `objective` of the outcomes.

    The run looks the points up with `candidate(index)` (pose, joints, coordinates and values,
    the iteration) and counts `total` points."""

    def __init__(self, strategy: Strategy, objective: str = DEFAULT_OBJECTIVE):
        self.inner = strategy
        self.objective = check_objective(objective)
        self.name = strategy.name

    @property
    def total(self) -> int:
        return self.inner.total

    def propose(self) -> list[int]:
        return [c.index for c in self.inner.ask()]

    def observe(self, index: int, outcome: object) -> None:
        """`outcome`: a search Outcome (status, force_closure, epsilon, volume, measures)."""
        status = str(outcome.status)
        score = None
        if status == RecordStatus.EVALUATED:
            score = objective_value(outcome, self.objective)
        self.inner.tell([Outcome(int(index), status, score)])

    @property
    def exhausted(self) -> bool:
        return not self.inner.proposing

    def candidate(self, index: int) -> Candidate:
        return self.inner._asked[index]

    def close(self) -> None:
        self.inner.close()

    def describe(self) -> str:
        return self.inner.describe()


# ------------------------------------------------------------------------ in-process run
def evaluate_in_process(
    strategy: Strategy,
    engine: object,
    hand: str,
    object_id: str,
    *,
    objective: str = DEFAULT_OBJECTIVE,
    close: bool = True,
    cone_edges: int | None = None,
    precheck: bool = True,
    batch: int | None = None,
    on_outcome: Callable[[Candidate, Outcome], None] | None = None,
    measures: MeasureRequest | None = None,
) -> list[tuple[Candidate, Outcome]]:
    """Run `strategy` to its end against `engine` (a grasp_quality.engine.Engine) in this
    process, one batch at a time: candidates whose open hand penetrates the object are
    collisions (pre-checked, as the search node does), inputs the engine refuses are errors.
    Returns every (candidate, outcome) in candidate order. `on_outcome` is called after each.

    `objective`: 'epsilon', 'volume' or any registered measure name; a measure is computed by
    grasp_quality.robustness.evaluate_measured with `measures` (a MeasureRequest: gravity
    direction, task wrenches, samples) plus the objective (objective_measures).
    """
    objective = check_objective(objective)
    request = None
    if objective not in OBJECTIVES:
        base = measures if measures is not None else MeasureRequest()
        request = measure_request(
            objective_measures(objective, base.names),
            gravity_direction=base.gravity_direction,
            task_wrenches=base.task_wrenches,
            samples=base.samples,
            translation_sigma=base.translation_sigma,
            rotation_sigma=base.rotation_sigma,
            friction_sigma=base.friction_sigma,
            seed=base.seed,
        )
    try:
        while not strategy.finished:
            cands = strategy.ask(batch)
            if not cands:
                if strategy.pending == 0 and not strategy.finished:
                    raise RuntimeError("strategy proposes nothing and waits for nothing")
                continue
            outcomes = []
            for c in cands:
                try:
                    if precheck and engine.precheck(
                        hand, object_id, c.position, c.quaternion, dict(c.joints)
                    ):
                        o = Outcome(c.index, RecordStatus.COLLISION)
                    elif request is not None:
                        m = evaluate_measured(
                            engine,
                            hand,
                            object_id,
                            c.position,
                            c.quaternion,
                            dict(c.joints),
                            close=close,
                            cone_edges=cone_edges,
                            request=request,
                        )
                        o = (
                            Outcome(c.index, RecordStatus.COLLISION)
                            if m.evaluation.quality is None
                            else Outcome(
                                c.index,
                                RecordStatus.EVALUATED,
                                score_of(m.measures, objective),
                            )
                        )
                    else:
                        ev = engine.evaluate(
                            hand,
                            object_id,
                            c.position,
                            c.quaternion,
                            dict(c.joints),
                            close=close,
                            cone_edges=cone_edges,
                        )
                        o = (
                            Outcome(c.index, RecordStatus.COLLISION)
                            if ev.quality is None
                            else Outcome(
                                c.index, RecordStatus.EVALUATED, score_of(ev.quality, objective)
                            )
                        )
                except GraspInputError:
                    o = Outcome(c.index, RecordStatus.ERROR)
                outcomes.append(o)
                if on_outcome is not None:
                    on_outcome(c, o)
            strategy.tell(outcomes)
    finally:
        strategy.close()
    return [(c, o) for c, o in strategy.history if o is not None]


def best_so_far(history: Sequence[tuple[Candidate, Outcome]]) -> np.ndarray:
    """(n,) the best score after each of n evaluations in candidate order (0 before any
    scored): the convergence curve."""
    best, out = 0.0, []
    for _, o in sorted(history, key=lambda co: co[0].index):
        if o is not None and o.scored:
            best = max(best, o.score)
        out.append(best)
    return np.array(out)


__all__ = [
    "POSE_COORDINATES",
    "OBJECTIVES",
    "OBJECTIVE_NAMES",
    "check_objective",
    "objective_measures",
    "measure_value",
    "Candidate",
    "Outcome",
    "SearchSpace",
    "make_space",
    "rotation_rpy",
    "Strategy",
    "GridStrategy",
    "OptimizeStrategy",
    "evaluate_in_process",
    "OPTIMIZE_PARAMETERS",
    "space_from_params",
    "RunStrategy",
    "best_so_far",
    "score_of",
]
