"""One grasp search, without ROS: its settings, the strategy that picks the points, the
pre-check, the dispatch to evaluation servers and the tally.

Both ROS front ends, the one-shot `grasp_search` command and the `grasp_search_server` action
(grasp_quality_node.search_driver drives this class for both), run the search through
`SearchRun`; nothing here knows how a request travels.

Settings
--------
`read_config(params)` turns a mapping of the search's parameters (ROS's dotted names, as in
config/search.yaml, the node's parameters or a SearchGrasps goal mapped to them) into a frozen
`SearchConfig`, validating every value with grasp_quality.validate (GraspInputError naming the
parameter).

Strategies
----------
A strategy decides which grid points are evaluated, and may learn from the results::

    class Strategy(Protocol):
        def propose(self) -> Sequence[int]: ...
        def observe(self, index: int, outcome: Outcome) -> None: ...
        @property
        def exhausted(self) -> bool: ...

* `propose()` is called whenever the run has nothing left to pre-check (at the start, then
  after results come in): it returns grid indices to evaluate next, each at most once over the
  whole run (indices proposed before are ignored), or [] when it has nothing to add now (it waits
  for results of points in flight).
* `observe(index, outcome)` is called once for every settled point, in the order they settle:
  pre-check collisions and errors as well as the servers' answers (`Outcome`: status,
  force_closure, epsilon, volume, message).
* `exhausted` is True once it will propose nothing more; the run finishes when the strategy is
  exhausted and every proposed point is settled.

`GridStrategy` (the paper's exhaustive search, section 4.1.1) proposes every grid point up
front and learns nothing. An optimising strategy proposes a few points, observes their
outcomes and proposes the next ones.

The run
-------
`SearchRun(config, grid, servers, engine, on_record=...)`; the driver calls `tick(now, ready)`
every few tens of milliseconds (it pre-checks within a time budget, expires lost requests,
re-queues the work of servers that went away and returns the attempts to send), `answered(...)`
and `failed(...)` when a request ends, `dispatch(now, ready)` after an answer, and `cancel()` /
`stop(reason)`. Every settled point goes to `on_record(Settled)` exactly once; lost attempts the
driver must forget go to `on_forget(Attempt)`.
"""

from __future__ import annotations

import datetime
import pathlib
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import MISSING, dataclass, field, fields
from typing import TYPE_CHECKING, Protocol

from grasp_quality import validate
from grasp_quality.defaults import (
    DEFAULT_CONTACT_TOLERANCE,
    DEFAULT_EVALUATIONS,
    DEFAULT_OBJECTIVE,
    DEFAULT_SEED,
    DEFAULT_STRATEGY,
    MAX_CONE_EDGES,
    MIN_CONE_EDGES,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.experiments import planner
from grasp_quality.experiments.dispatch import Attempt, Dispatcher
from grasp_quality.experiments.grid import PoseGrid, cap_text, grid_from_params
from grasp_quality.experiments.tally import SearchTally
from grasp_quality.model.configuration import joints_from_lists
from grasp_quality.status import ContactModel, RecordStatus, SearchStrategy
from grasp_quality.wrench_space.measures import MeasureRequest, measure_request

if TYPE_CHECKING:
    from grasp_quality.engine import Engine

EVALUATED, COLLISION, ERROR = RecordStatus.EVALUATED, RecordStatus.COLLISION, RecordStatus.ERROR

#: seconds of pre-check per tick at most: the driver's loop stays responsive (answers, Ctrl-C,
#: cancel) and handles an answer (and sends the next request) within about this time; the
#: driver ticks again at once while points wait for their pre-check (`SearchRun.prechecking`)
PRECHECK_BUDGET = 0.02


# ------------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class SearchConfig:
    """Everything one search needs, checked (SI units, radians).

    grid : the PoseGrid of the points; joints : {name: value} set at every point;
    cone_edges : 0 (the servers' default) or MIN_CONE_EDGES..MAX_CONE_EDGES;
    services : evaluate_grasp service names as given (the driver resolves them);
    request_timeout, server_wait : seconds; bag_path : "" for a default path;
    measures, contact_model : what every request asks beyond the grasp (README, Measures).
    """

    hand: str
    object: str
    object_frame: str
    grid: PoseGrid
    joints: Mapping[str, float]
    close_fingers: bool = True
    cone_edges: int = 0
    precheck: bool = True
    services: tuple[str, ...] = ("evaluate_grasp",)
    in_flight: int = 2
    request_timeout: float = 30.0
    retries: int = 3
    server_wait: float = 30.0
    bag_path: str = ""
    materials_file: str = ""
    contact_tolerance: float = DEFAULT_CONTACT_TOLERANCE
    model_paths: tuple[str, ...] = field(default_factory=tuple)
    measures: MeasureRequest = field(default_factory=MeasureRequest)
    contact_model: str = ContactModel.HARD
    strategy: SearchStrategy = SearchStrategy(DEFAULT_STRATEGY)
    evaluations: int = DEFAULT_EVALUATIONS
    seed: int = DEFAULT_SEED
    objective: str = DEFAULT_OBJECTIVE
    space: planner.SearchSpace | None = None  # the optimiser's (strategy 'optimize')

    def describe(self) -> str:
        """One line: the grid's description, or the optimiser's box and budget."""
        if self.strategy == SearchStrategy.OPTIMIZE and self.space is not None:
            s = self.space
            box = ", ".join(
                f"{c} [{lo:g}, {hi:g}]" for c, lo, hi in zip(s.coordinates, s.minimum, s.maximum)
            )
            return (
                f"optimize {box} ({self.evaluations} evaluations, seed {self.seed}, "
                f"maximising {self.objective}; offsets along the {s.frame} frame's axes)"
            )
        return self.grid.describe()


#: The defaults of SearchConfig's plain fields by name: the parameter parser (`read_config`) and
#: the nodes' parameter declarations take theirs from here.
SEARCH_DEFAULTS = {f.name: f.default for f in fields(SearchConfig) if f.default is not MISSING}


def _integer(value, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise GraspInputError(f"parameter {name}: {value!r} must be an integer >= {minimum}")
    return int(value)


def _strings(value, name: str) -> tuple[str, ...]:
    if isinstance(value, str) or not all(isinstance(v, str) for v in value):
        raise GraspInputError(f"parameter {name}: expected a list of strings, got {value!r}")
    return tuple(value)


def read_config(params: Mapping, *, max_points: int | None = None) -> SearchConfig:
    """The SearchConfig of a mapping of search parameters (the names of the grasp_search
    node's PARAMETERS; missing optional ones take SearchConfig's defaults). Every value is
    checked here: GraspInputError naming the parameter. `max_points` caps the grid (a goal's)."""
    p = params
    try:
        hand = validate.model_id("hand", p["hand"])
        obj = validate.model_id("object", p["object"])
    except KeyError as exc:
        raise GraspInputError(f"parameter {exc.args[0]} missing") from None
    names, positions = list(p.get("joint_names", [])), list(p.get("joint_positions", []))
    try:
        joints = joints_from_lists(names, positions)
    except GraspInputError as exc:
        raise GraspInputError(f"parameters joint_names / joint_positions: {exc}") from None
    joints = {n: validate.number(v, f"joint_positions ({n})") for n, v in joints.items()}
    try:
        strategy = validate.strategy(p.get("strategy", DEFAULT_STRATEGY) or DEFAULT_STRATEGY)
        evaluations = validate.evaluations(p.get("evaluations", DEFAULT_EVALUATIONS))
        seed = validate.seed(p.get("seed", DEFAULT_SEED))
        objective = planner.check_objective(
            p.get("objective", DEFAULT_OBJECTIVE) or DEFAULT_OBJECTIVE
        )
    except GraspInputError as exc:
        raise GraspInputError(f"parameter {exc}") from None
    space = None
    if strategy == SearchStrategy.OPTIMIZE:
        if max_points is not None and evaluations > max_points:
            raise GraspInputError(
                f"parameter evaluations: {evaluations} exceeds {cap_text(max_points)}"
            )
        space = planner.space_from_params(p, joints)
        # the base pose alone: the optimiser's points are its own, not a grid's
        grid = grid_from_params(
            {k: p[k] for k in ("base_position", "base_orientation")}
            | {"grid.frame": p.get("grid.frame", "object")}
        )
    else:
        grid = grid_from_params(p, max_points=max_points)
    edges = p.get("cone_edges", SEARCH_DEFAULTS["cone_edges"])
    if isinstance(edges, bool) or not isinstance(edges, int):
        raise GraspInputError(f"parameter cone_edges: {edges!r} is not an integer")
    if edges != 0 and not MIN_CONE_EDGES <= edges <= MAX_CONE_EDGES:
        raise GraspInputError(
            f"parameter cone_edges: {edges} must be 0 (the servers' default) "
            f"or {MIN_CONE_EDGES} to {MAX_CONE_EDGES} (the servers refuse more)"
        )
    services = tuple(
        s for s in _strings(p.get("services", list(SEARCH_DEFAULTS["services"])), "services") if s
    )
    if not services:
        raise GraspInputError("parameter services: no evaluate_grasp service named")
    try:
        timeout = validate.number(
            p.get("request_timeout", SEARCH_DEFAULTS["request_timeout"]),
            "request_timeout",
            positive=True,
        )
        wait = validate.number(
            p.get("server_wait", SEARCH_DEFAULTS["server_wait"]), "server_wait", positive=True
        )
    except GraspInputError as exc:
        raise GraspInputError(f"parameter {exc}") from None
    tolerance = p.get("contact_tolerance", DEFAULT_CONTACT_TOLERANCE)
    try:
        tolerance = validate.tolerance(tolerance, "contact_tolerance")
    except GraspInputError:
        raise GraspInputError(
            f"parameter contact_tolerance: {tolerance!r} must be > 0 (metres)"
        ) from None
    try:
        # a measure as objective is requested with every point (added when not listed)
        measures = measure_request(
            list(planner.objective_measures(objective, list(p.get("measures", []) or []))),
            gravity_direction=list(p.get("gravity_direction", [0.0, 0.0, 0.0])),
            samples=p.get("samples", 0),
            translation_sigma=p.get("translation_sigma", 0.0),
            rotation_sigma=p.get("rotation_sigma", 0.0),
            friction_sigma=p.get("friction_sigma", 0.0),
            seed=p.get("samples_seed", 0),
        )
        contact_model = validate.contact_model(p.get("contact_model", ContactModel.HARD))
    except GraspInputError as exc:
        raise GraspInputError(f"measure parameters: {exc}") from None
    bag_path = p.get("bag_path", SEARCH_DEFAULTS["bag_path"])
    if not isinstance(bag_path, str):
        raise GraspInputError(f"parameter bag_path: {bag_path!r} is not a string")
    return SearchConfig(
        hand=hand,
        object=obj,
        object_frame=str(p.get("object_frame", "object")),
        grid=grid,
        joints=joints,
        close_fingers=bool(p.get("close_fingers", SEARCH_DEFAULTS["close_fingers"])),
        cone_edges=int(edges),
        precheck=bool(p.get("precheck", SEARCH_DEFAULTS["precheck"])),
        services=services,
        in_flight=_integer(p.get("in_flight", SEARCH_DEFAULTS["in_flight"]), "in_flight", 1),
        request_timeout=timeout,
        retries=_integer(p.get("retries", SEARCH_DEFAULTS["retries"]), "retries", 0),
        server_wait=wait,
        bag_path=bag_path,
        materials_file=str(p.get("materials_file", "")),
        contact_tolerance=tolerance,
        model_paths=_strings(p.get("model_paths", []), "model_paths"),
        measures=measures,
        contact_model=contact_model,
        strategy=strategy,
        evaluations=evaluations,
        seed=seed,
        objective=objective,
        space=space,
    )


def make_strategy(config: SearchConfig) -> Strategy:
    """The strategy of `config`: GridStrategy over its grid, or the optimiser
    (planner.OptimizeStrategy over config.space, seeded) in the run's protocol."""
    if config.strategy == SearchStrategy.OPTIMIZE:
        return planner.RunStrategy(
            planner.OptimizeStrategy(config.space, config.evaluations, config.seed),
            config.objective,
        )
    return GridStrategy(config.grid)


def default_bag_path(
    hand: str,
    obj: str,
    directory: str | pathlib.Path = "bags",
    now: datetime.datetime | None = None,
) -> pathlib.Path:
    """directory/search_<hand>_<object>_<YYYYmmdd-HHMMSS>[_n]: a path that does not exist."""
    stamp = (now or datetime.datetime.now()).strftime("%Y%m%d-%H%M%S")
    path = pathlib.Path(directory) / f"search_{hand}_{obj}_{stamp}"
    n = 1
    while path.exists():
        n += 1
        path = pathlib.Path(directory) / f"search_{hand}_{obj}_{stamp}_{n}"
    return path


# ----------------------------------------------------------------------------- strategies
@dataclass(frozen=True)
class Outcome:
    """What a settled point gave: its status, the paper's measures (0 unless evaluated), the
    message (the error or pre-check message, "" when evaluated) and the requested measures."""

    status: RecordStatus
    force_closure: bool = False
    epsilon: float = 0.0
    volume: float = 0.0
    message: str = ""
    #: the answer's GraspQuality.measures {name: value} (a measure objective is read here)
    measures: Mapping[str, float] = field(default_factory=dict)


class Strategy(Protocol):
    """Proposes the grid points to evaluate and is told their outcomes (module docstring)."""

    def propose(self) -> Sequence[int]: ...

    def observe(self, index: int, outcome: Outcome) -> None: ...

    @property
    def exhausted(self) -> bool: ...


class GridStrategy:
    """Every point of the grid, all proposed at once (the paper's exhaustive grid search)."""

    def __init__(self, grid: PoseGrid):
        self._count = len(grid)
        self._proposed = False

    def propose(self) -> list[int]:
        if self._proposed:
            return []
        self._proposed = True
        return list(range(self._count))

    def observe(self, index: int, outcome: Outcome) -> None:
        pass

    @property
    def exhausted(self) -> bool:
        return self._proposed


# ------------------------------------------------------------------------------------ run
@dataclass(frozen=True)
class Settled:
    """One grid point's final record: `answer` is the server's answer as the driver passed it
    (None for pre-check results and failures); `best`: it is the new best grasp."""

    index: int
    outcome: Outcome
    server: str = ""
    answer: object = None
    best: bool = False


class SearchRun:
    """One search over `config.grid`: strategy -> pre-check -> Dispatcher -> tally.

    grid_servers : the evaluation servers' names (resolved service names);
    engine : a grasp_quality.engine.Engine with the hand and object loadable (for the pre-check;
      unused when config.precheck is false); strategy : default GridStrategy(config.grid);
    on_record(Settled) : every settled point, exactly once; on_forget(Attempt) : an attempt
      given up (its request must be dropped); on_log(level, text) : 'info' / 'warning' lines.
    """

    def __init__(
        self,
        config: SearchConfig,
        servers: Sequence[str],
        engine: Engine | None = None,
        *,
        strategy: Strategy | None = None,
        on_record: Callable[[Settled], None] = lambda s: None,
        on_forget: Callable[[Attempt], None] = lambda a: None,
        on_log: Callable[[str, str], None] = lambda level, text: None,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.config = config
        self.grid = config.grid
        self.engine = engine
        self.strategy = strategy or make_strategy(config)
        self.total = int(getattr(self.strategy, "total", len(self.grid)))
        self.servers = list(servers)
        self.on_record, self.on_forget, self.log = on_record, on_forget, on_log
        self.clock = clock
        self.tally = SearchTally(
            self.total, self.servers, started=clock(), objective=config.objective
        )
        self.dispatcher = Dispatcher(
            [],
            self.servers,
            in_flight=config.in_flight,
            timeout=config.request_timeout,
            retries=config.retries,
        )
        self._proposed: set[int] = set()
        self._checking: deque[int] = deque()
        self._clear: list[int] = []
        self._batch = self._batch_clear = self._batch_collisions = 0
        self._passed = 0  # points that passed the pre-check (all batches)
        self._prechecker = None  # engine.prechecker of the run's hand and object
        #: SearchRun.point of the grid points not yet settled (pre-check, request, record)
        self._grid_points: dict[int, planner.Candidate] = {}
        #: seconds of pre-check per tick at most (SearchRun.PRECHECK_BUDGET)
        self.precheck_budget = PRECHECK_BUDGET
        self._failed_recorded: set[int] = set()
        self._no_server_since: float | None = None
        self.finished = False
        self.aborted = ""  # why the run gave up (no server, or it could not start)
        self.cancelled = False
        self.dispatching = False  # a batch reached the dispatcher

    # ---- pre-check ----------------------------------------------------------------------
    @property
    def prechecking(self) -> bool:
        """Points proposed and not yet pre-checked: the driver should tick again soon."""
        return bool(self._checking) and not self.finished

    def _precheck(self, deadline: float, ready: set) -> None:
        """Pre-check proposed points until `deadline`; points that pass go to the dispatcher at
        once, and the pre-check stops early when a ready server has a free slot for them (the
        servers never wait for the whole pre-check)."""
        while True:
            if not self._checking:
                if self.strategy.exhausted:
                    return
                batch = [int(i) for i in self.strategy.propose() if int(i) not in self._proposed]
                if not batch:
                    return
                for i in batch:
                    if not 0 <= i < self.total:
                        raise GraspInputError(f"strategy proposed point {i} of {self.total}")
                self._proposed.update(batch)
                self._checking.extend(batch)
                self._batch, self._batch_clear, self._batch_collisions = len(batch), 0, 0
            t = self.clock()
            while self._checking:
                self._check(self._checking.popleft())
                if self.clock() >= deadline:
                    break
                if self._clear and self.dispatcher.free_slots(t, ready) > len(self._clear):
                    break  # a server waits: hand the clear points over now
            self.tally.precheck_time += self.clock() - t
            if self._clear:
                self.dispatcher.add(self._clear)
                self._batch_clear += len(self._clear)
                self._clear = []
                self.dispatching = True
            if self._checking:
                return  # the budget is used, or a server waits: go on next tick
            if self.config.precheck:
                self.log(
                    "info",
                    f"pre-check: {self._batch_clear} of {self._batch} points clear, "
                    f"{self._batch_collisions} in collision ({self.tally.precheck_time:.2f} s)",
                )

    def _check(self, index: int) -> None:
        if not self.config.precheck:
            self._clear.append(index)
            self._passed += 1
            return
        point = self.point(index)
        try:
            if self._prechecker is None:  # the models looked up once per run
                self._prechecker = self.engine.prechecker(
                    self.config.hand, self.config.object, close=self.config.close_fingers
                )
            links = self._prechecker(point.position, point.quaternion, dict(point.joints))
        except GraspInputError as exc:
            if not self.tally.done and not self._passed:
                # the first point already fails: the set-up is wrong, not the point
                raise GraspInputError(f"pre-check of grid point {index}: {exc}") from None
            self._record(index, Outcome(ERROR, message=f"pre-check refused the point: {exc}"))
            return
        if links:
            self._batch_collisions += 1
            self._record(
                index,
                Outcome(
                    COLLISION,
                    message="hand pose in collision: "
                    + ", ".join(links)
                    + " penetrate(s) the object (pre-check, not sent)",
                ),
            )
        else:
            self._clear.append(index)
            self._passed += 1

    # ---- dispatch -----------------------------------------------------------------------
    def tick(self, now: float, ready: Iterable[str]) -> list[Attempt]:
        """Work of one driver tick: pre-check within PRECHECK_BUDGET, servers gone, requests
        expired, the server-wait limit; returns the attempts to send now. A GraspInputError
        means the search cannot start (the first point fails its pre-check)."""
        if self.finished:
            return []
        ready = set(ready)
        self._precheck(now + self.precheck_budget, ready)
        d = self.dispatcher
        for name in self.servers:
            if name not in ready and d.servers[name].outstanding:
                for a in d.server_gone(name, now):
                    self.on_forget(a)
                    self.log(
                        "warning",
                        f"{name} went away: grid point {a.index} (attempt {a.number}) re-queued",
                    )
        for a in d.expire(now):
            self.on_forget(a)
            self.log(
                "warning",
                f"no answer from {a.server} for grid point {a.index} within "
                f"{d.timeout:g} s (attempt {a.number}): re-queued",
            )
        sends = self.dispatch(now, ready)
        self._settle_failures()
        if self._check_finished():
            return sends
        if d.finished:  # nothing to send: no server needed now
            self._no_server_since = None
        elif ready or d.outstanding:
            self._no_server_since = None
        elif self._no_server_since is None:
            self._no_server_since = now
        elif now - self._no_server_since > self.config.server_wait:
            self.aborted = (
                f"no evaluate_grasp server ({', '.join(self.servers)}) for "
                f"{self.config.server_wait:g} s"
            )
            self.log("error", self.aborted + ": the remaining points are recorded as errors")
            for s in d.servers.values():
                for a in list(s.outstanding.values()):
                    self.on_forget(a)
            d.fail_all(self.aborted)
            self._settle_failures()
            while self._checking:  # not pre-checked yet: errors too
                self._record(self._checking.popleft(), Outcome(ERROR, message=self.aborted))
            self._close_strategy()
            self.finished = True
        return sends

    def dispatch(self, now: float, ready: Iterable[str]) -> list[Attempt]:
        """Attempts to send now to the `ready` servers (none once cancelled or finished)."""
        if self.finished:
            return []
        sends = self.dispatcher.assign(now, set(ready))
        if sends:
            self.tally.sent(now)
        return sends

    def answered(
        self, attempt_id: int, now: float, outcome: Outcome, answer: object = None
    ) -> bool:
        """A server answered attempt `attempt_id`: True when it is its point's record (False:
        late or duplicate, dropped)."""
        if self.finished:
            return False
        a = self.dispatcher.attempt(attempt_id)
        if not self.dispatcher.answered(attempt_id, now):
            self.log(
                "info",
                f"late answer from {a.server} for grid point {a.index} dropped (already recorded)",
            )
            return False
        self._record(
            a.index, outcome, server=a.server, answer=answer, latency=now - a.sent, now=now
        )
        self._check_finished()
        return True

    def failed(self, attempt_id: int, now: float, reason: str) -> None:
        """Attempt `attempt_id` failed without an answer (the request raised)."""
        if not self.finished:
            self.dispatcher.lost(attempt_id, now, reason)

    def cancel(self) -> None:
        """Stop: nothing more is pre-checked or sent; requests in flight are forgotten (their
        points stay unrecorded; every record made so far stands)."""
        if not self.finished:
            self.cancelled = True
            self._drop("")

    def stop(self, reason: str) -> None:
        """Give up with `reason` (e.g. the search cannot start), recording nothing more."""
        if not self.finished:
            self.aborted = reason
            self._drop(reason)

    def point(self, index: int) -> planner.Candidate:
        """The configuration of point `index`: pose, the joints set, the varied coordinates and
        their values, and the strategy's iteration (0 for the grid)."""
        lookup = getattr(self.strategy, "candidate", None)
        if lookup is not None:
            return lookup(index)
        point = self._grid_points.get(index)  # asked for by the pre-check, request and record
        if point is None:
            p = self.grid[index]
            point = self._grid_points[index] = planner.Candidate(
                p.index, 0, p.coordinates, p.values, p.position, p.quaternion, self.config.joints
            )
        return point

    def _drop(self, reason: str) -> None:
        for s in self.dispatcher.servers.values():
            for a in list(s.outstanding.values()):
                self.on_forget(a)
                s.outstanding.pop(a.id, None)
        self._checking.clear()
        self._close_strategy()
        self.finished = True

    def _close_strategy(self) -> None:
        close = getattr(self.strategy, "close", None)
        if close is not None:
            close()

    # ---- records ------------------------------------------------------------------------
    def _settle_failures(self) -> None:
        for index, why in list(self.dispatcher.failed.items()):
            if index not in self._failed_recorded:
                self._failed_recorded.add(index)
                self._record(index, Outcome(ERROR, message=why))

    def _record(self, index, outcome, *, server="", answer=None, latency=None, now=None):
        score = None
        if outcome.status == EVALUATED and outcome.force_closure:
            try:
                score = planner.objective_value(outcome, self.config.objective)
            except KeyError:  # the answer lacks the measure: ranked by epsilon
                pass
        best = self.tally.add(
            index,
            outcome.status,
            force_closure=outcome.force_closure,
            epsilon=outcome.epsilon,
            volume=outcome.volume,
            server=server,
            latency=latency,
            now=now,
            score=score,
        )
        if outcome.status == ERROR:
            self.log("warning", f"grid point {index}: {outcome.message}")
        self.strategy.observe(index, outcome)
        self.on_record(Settled(index, outcome, server, answer, best))
        self._grid_points.pop(index, None)  # settled: built again if ever asked (the summary)

    def _check_finished(self) -> bool:
        if (
            not self.finished
            and self.strategy.exhausted
            and not self._checking
            and self.dispatcher.finished
        ):
            self._close_strategy()
            self.finished = True
        return self.finished

    def summary(self, title: str, *, interrupted: bool = False, bag: str = "") -> str:
        """The tally's summary of this run (SearchTally.summary)."""
        d = self.dispatcher
        return self.tally.summary(
            title,
            _Points(self),
            interrupted=interrupted,
            aborted=self.aborted,
            cancelled=self.cancelled,
            lost={n: s.lost for n, s in d.servers.items()} if self.dispatching else None,
            duplicates=d.duplicates,
            bag=bag,
            now=self.clock(),
        )


class _Points:
    """run.point by index (what the tally's summary looks the best grasp up in)."""

    def __init__(self, run: SearchRun):
        self._run = run

    def __getitem__(self, index: int) -> planner.Candidate:
        return self._run.point(index)


__all__ = [
    "SEARCH_DEFAULTS",
    "EVALUATED",
    "COLLISION",
    "ERROR",
    "PRECHECK_BUDGET",
    "GridStrategy",
    "Outcome",
    "SearchConfig",
    "SearchRun",
    "Settled",
    "Strategy",
    "default_bag_path",
    "make_strategy",
    "read_config",
]
