"""The ROS side of one grasp search, shared by `grasp_search` (one-shot) and
`grasp_search_server` (the SearchGrasps action): it drives a core
`grasp_quality.experiments.search.SearchRun` with evaluate_grasp clients, records every settled
point to an MCAP bag and publishes it.

    topics = SearchTopics(node)                    # search_records, search_progress, best_grasp
    clients = make_clients(node, config.services)  # resolved name -> client (ConfigError: twice)
    driver = SearchDriver(node, config, clients, topics, engine, bag_path=path,
                          on_progress=..., on_done=..., should_cancel=...)
    driver.start()                                 # a timer does the rest (1 ms ticks while
                                                   # points wait for the pre-check, then 100 ms)
    ...
    driver.close(); print(driver.summary())

Records: grasp_quality_msgs/SearchRecord on `search_records` (and in the bag), each point once,
on disk before it is published (only while a subscription is matched: the topic is volatile, so
an unmatched publish reaches nobody); `search_progress` (SearchProgress) at most every
PROGRESS_PERIOD while records come (a tick publishes one held back), and at the end, also of an
interrupted search (`close`);
`best_grasp` when the best grasp changes (both latched: transient local, depth 1). The bag's
connections carry the publishers' QoS (bags.BagWriter).
"""

from __future__ import annotations

import dataclasses
import pathlib
import time
from collections.abc import Callable, Sequence

import rclpy.time
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosbags.rosbag2 import WriterError

from grasp_quality.defaults import DEFAULT_OBJECT, PROGRESS_PERIOD
from grasp_quality.engine import Engine
from grasp_quality.errors import GraspInputError
from grasp_quality.experiments import planner
from grasp_quality.experiments.search import (
    COLLISION,
    ERROR,
    EVALUATED,
    Outcome,
    SearchConfig,
    SearchRun,
    Settled,
    Strategy,
)
from grasp_quality.model import registry
from grasp_quality.model.configuration import make_configuration
from grasp_quality.status import Status
from grasp_quality_msgs.msg import GraspRequest, SearchProgress, SearchRecord
from grasp_quality_msgs.srv import EvaluateGrasp

from . import bags, convert, params
from .clients import SettledServices
from .object_probe import ObjectProbe
from .params import ConfigError

RECORDS_TOPIC, PROGRESS_TOPIC, BEST_TOPIC = "search_records", "search_progress", "best_grasp"
#: progress and best grasp: the latest stays available to a late subscriber
LATCHED = params.LATCHED_QOS
RECORDS_QOS = QoSProfile(depth=100)
#: the servers a search sends to: ready for DISCOVERY_SETTLE s (clients.py: a request sent at
#: once after discovery can lose its answer, and the search would wait request_timeout for it);
#: one tracker for the process, so the action server's long-lived clients settle once
_SETTLED = SettledServices()
#: s, the tick period otherwise: answers are handled (and the next requests sent) as they
#: come, so the tick only notices timeouts, servers gone or back and cancellation; each wake-up
#: of rclpy's executor costs the search node CPU that the servers on the same cores lack
TICK = 0.1
#: s, the tick period while points wait for their pre-check: the pre-check runs in chunks of
#: PRECHECK_BUDGET with the answers (and the next requests) handled in between
FAST_TICK = 0.001


class SearchTopics:
    """The search's publishers on `node` (created once per node, used by every search)."""

    def __init__(self, node: Node):
        self.records = node.create_publisher(SearchRecord, RECORDS_TOPIC, RECORDS_QOS)
        self.progress = node.create_publisher(SearchProgress, PROGRESS_TOPIC, LATCHED)
        self.best = node.create_publisher(SearchRecord, BEST_TOPIC, LATCHED)
        # resolved names, read once: rclpy's Publisher.topic_name asks the C handle each time
        self.records_name = self.records.topic_name
        self.progress_name = self.progress.topic_name
        self.best_name = self.best.topic_name

    def qos(self) -> dict:
        """topic name -> offered QoS profile (for the bag's connections)."""
        return {
            self.records_name: RECORDS_QOS,
            self.progress_name: LATCHED,
            self.best_name: LATCHED,
        }


def make_clients(node: Node, services: Sequence[str]) -> dict:
    """evaluate_grasp clients of `services`: resolved name -> client (ConfigError when two
    names resolve to the same service)."""
    clients = {}
    for name in services:
        client = node.create_client(EvaluateGrasp, name, qos_profile=params.service_qos())
        if client.service_name in clients:
            node.destroy_client(client)
            raise ConfigError(
                f"parameter services: {name} given twice (resolves to {client.service_name})"
            )
        clients[client.service_name] = client
    return clients


def local_models(
    engine: Engine, config: SearchConfig, warn: Callable[[str], None] = lambda text: None
) -> SearchConfig:
    """Load the search's hand and object into the pre-check's `engine`, and check the
    optimiser's space against the hand (planner.check_space: ConfigError naming optimize.*, so
    no budget goes to joints the hand lacks or values outside their limits) and the fixed joints
    (ConfigError naming joint_names / joint_positions: as given when not closing). An object that is
    not installed here (registered at runtime on the servers with register_object) cannot be
    pre-checked here: the pre-check is left to the servers (the config returned has precheck
    false, and `warn` says so). GraspInputError for an unknown hand, or a broken model."""
    local = True
    try:
        hand, _ = engine.load(config.hand, config.object)
    except GraspInputError:
        if config.object in registry.object_ids():
            raise  # installed here, so the hand (or a model file) is at fault
        hand, _ = engine.load(config.hand, DEFAULT_OBJECT)  # the hand must be known: raises
        local = False
    _check_space(config, hand)
    try:  # the fixed joints, before any bag is opened (a goal with a wrong one is refused)
        make_configuration(
            hand,
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0, 1.0),
            config.joints,
            allow_closing=not config.close_fingers,
        )
    except GraspInputError as exc:
        raise ConfigError(f"parameters joint_names / joint_positions: {exc}") from None
    if local or not config.precheck:
        return config
    warn(
        f"object '{config.object}' is not installed here (registered on the servers?): no "
        f"local pre-check, the servers check every point for collision"
    )
    return dataclasses.replace(config, precheck=False)


def _check_space(config: SearchConfig, hand) -> None:
    if config.space is None:
        return
    try:
        planner.check_space(config.space, hand)
    except GraspInputError as exc:
        raise ConfigError(f"parameters optimize.*: {exc}") from None


def open_bag(path: str | pathlib.Path, qos: dict | None = None) -> bags.BagWriter:
    """A new BagWriter at `path`; ConfigError (one line, naming the path) when it exists or
    cannot be written."""
    path = pathlib.Path(path)
    if path.exists():
        raise ConfigError(f"parameter bag_path: {path} exists (not overwriting)")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        writer = bags.BagWriter(path, qos=qos)
        writer.__enter__()
    except (OSError, WriterError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        if isinstance(exc, WriterError) and exc.__cause__ is not None:
            cause = exc.__cause__
            reason = getattr(cause, "strerror", None) or str(cause)
        raise ConfigError(f"parameter bag_path: {path}: cannot write the bag: {reason}") from None
    return writer


class SearchDriver:
    """One search on `node`: the core SearchRun, its requests, bag and topics.

    config : the checked SearchConfig; clients : make_clients(); topics : SearchTopics;
    engine : the pre-check's Engine; bag_path : the bag directory to create (must not exist);
    on_progress(SearchProgress) with each progress (at most every PROGRESS_PERIOD, and the
    last); on_done() once, when the search ended and the bag is closed; should_cancel() polled
    every tick (an action's cancel request); strategy : the core strategy (default: the whole
    grid).
    """

    def __init__(
        self,
        node: Node,
        config: SearchConfig,
        clients: dict,
        topics: SearchTopics,
        engine: Engine,
        *,
        bag_path: str | pathlib.Path,
        title: str = "",
        on_progress: Callable[[SearchProgress], None] | None = None,
        on_done: Callable[[], None] | None = None,
        should_cancel: Callable[[], bool] | None = None,
        strategy: Strategy | None = None,
    ):
        self.node, self.config, self.clients, self.topics = node, config, clients, topics
        self.on_progress, self.on_done, self.should_cancel = on_progress, on_done, should_cancel
        self.title = title or f"grasp_search: {config.hand} on {config.object}: " + (
            config.describe()
        )
        self.bag_path = pathlib.Path(bag_path)
        self.bag = open_bag(self.bag_path, topics.qos())
        self.bag_messages = 0
        self.best_record: SearchRecord | None = None
        self._futures: dict = {}  # attempt id -> future
        self._progress_at = -float("inf")  # time.monotonic() of the last progress published
        self._progress_stale = False  # records settled since that progress
        self.timer = None
        # an object not installed here: the servers are asked once whether they know it
        self.probe = (
            None
            if config.object in registry.object_ids()
            else ObjectProbe(config, clients, self._log)
        )
        self.run = SearchRun(
            config,
            list(clients),
            engine,
            strategy=strategy,
            on_record=self._record,
            on_forget=self._forget,
            on_log=self._log,
        )

    # ---- running ------------------------------------------------------------------------
    def start(self) -> None:
        self.node.get_logger().info(
            f"{self.config.hand} on {self.config.object}: {self.config.describe()}; "
            f"servers {', '.join(self.clients)}; in_flight {self.config.in_flight}; "
            f"bag {self.bag_path}"
        )
        self._publish_progress()
        self.timer = self.node.create_timer(FAST_TICK, self.tick)

    @property
    def finished(self) -> bool:
        return self.run.finished

    def _ready(self) -> set:
        return _SETTLED(self.clients)

    def tick(self) -> None:
        if self.run.finished:
            self._end()
            return
        if self.should_cancel is not None and self.should_cancel():
            self.node.get_logger().info("search cancelled: no more requests are sent")
            self.run.cancel()
        else:
            now, ready = time.monotonic(), self._ready()
            if self.probe is not None and not self.probe.settled:
                refusal = self.probe.step(ready, now)
                if refusal:
                    self.node.get_logger().error(f"cannot start: {refusal}")
                    self.run.stop(f"cannot start: {refusal}")
                    self._end()
                    return
                if not self.probe.settled:
                    ready = set()  # nothing is dispatched before the answer
            try:
                self._send(self.run.tick(now, ready))
            except GraspInputError as exc:
                self.node.get_logger().error(f"cannot start: {exc}")
                self.run.stop(f"cannot start: {exc}")
        if self.run.finished:
            self._end()
            return
        self._progress_if_due()
        period = int(1e9 * (FAST_TICK if self.run.prechecking else TICK))
        if self.timer is not None and self.timer.timer_period_ns != period:
            self.timer.timer_period_ns = period

    def _send(self, attempts) -> None:
        for a in attempts:
            future = self.clients[a.server].call_async(self.request(a.index))
            self._futures[a.id] = future
            future.add_done_callback(lambda f, aid=a.id: self._on_answer(aid, f))

    def _forget(self, attempt) -> None:
        """Drop a given-up attempt's future here and from its client's pending requests, so
        lost requests do not pile up; an answer that still comes is dropped by rclpy."""
        future = self._futures.pop(attempt.id, None)
        if future is not None:
            self.clients[attempt.server].remove_pending_request(future)

    def _on_answer(self, attempt_id, future) -> None:
        if self.run.finished:
            return
        attempt = self.run.dispatcher.attempt(attempt_id)
        if self._futures.pop(attempt_id, None) is None:  # lost (forgotten) before its answer
            self.node.get_logger().debug(
                f"answer from {attempt.server} for grid point {attempt.index} dropped: "
                "the request was given up"
            )
            return
        now = time.monotonic()
        exc = future.exception() if not future.cancelled() else RuntimeError("cancelled")
        if exc is not None:
            self._log(
                "warning", f"{attempt.server}: request for grid point {attempt.index} failed: {exc}"
            )
            self.run.failed(attempt_id, now, f"request failed: {exc}")
            return
        response = future.result()
        if response.success:
            outcome = Outcome(
                EVALUATED,
                force_closure=bool(response.force_closure),
                epsilon=float(response.epsilon),
                volume=float(response.volume),
                measures={m.name: float(m.value) for m in response.quality.measures},
            )
        elif response.quality.status == Status.COLLISION:
            outcome = Outcome(COLLISION, message=response.message)
        else:
            outcome = Outcome(ERROR, message=response.message)
        # recorded (on disk) first: what was answered is never lost; then the next point
        if self.run.answered(attempt_id, now, outcome, response):
            self._send(self.run.dispatch(now, self._ready()))
        if self.run.finished:
            self._end()

    def _end(self) -> None:
        if self.timer is not None:
            self.timer.cancel()
            self.node.destroy_timer(self.timer)
            self.timer = None
            self._publish_progress()
            self.close()
            if self.on_done is not None:
                self.on_done()

    # ---- requests and records -----------------------------------------------------------
    def request(self, index: int) -> EvaluateGrasp.Request:
        """The evaluate_grasp request of grid point `index`."""
        return self._fill_request(EvaluateGrasp.Request(), index)

    def _fill_request(
        self, msg: EvaluateGrasp.Request | GraspRequest, index: int
    ) -> EvaluateGrasp.Request | GraspRequest:
        """Set the request fields of `msg` for point `index` in place: an EvaluateGrasp.Request,
        or a record's GraspRequest (the same fields; a record's request is thus the one sent,
        built again from the same point and config rather than copied). Returns msg."""
        point, c = self.run.point(index), self.config
        msg.hand, msg.object = c.hand, c.object
        msg.as_given = not c.close_fingers
        msg.cone_edges = int(c.cone_edges)
        convert.set_pose(msg.hand_pose, point.position, point.quaternion)
        msg.joints.name = list(point.joints)
        msg.joints.position = [float(v) for v in point.joints.values()]
        convert.set_measure_fields(msg, c.measures, c.contact_model)
        return msg

    def _record(self, settled: Settled) -> None:
        point = self.run.point(settled.index)
        stamp = self.node.get_clock().now()
        response = settled.answer  # the EvaluateGrasp response (None: pre-check, failure)
        o = settled.outcome
        rec = SearchRecord(
            index=settled.index,
            coordinates=list(point.coordinates),
            values=[float(v) for v in point.values],
            status=str(o.status),
            message=o.message,
            server=settled.server,
            strategy=str(self.config.strategy),
            iteration=int(point.iteration),
        )
        convert.set_record_status(rec, o.status)
        rec.header.frame_id = self.config.object_frame
        rec.header.stamp = stamp.to_msg()
        convert.set_pose(rec.hand_pose, point.position, point.quaternion)
        self._fill_request(rec.request, settled.index)
        if response is not None and o.status == EVALUATED:
            rec.quality = response.quality
        if settled.best:
            self.best_record = rec
            self._write(self.topics.best_name, rec, stamp.nanoseconds)
            self.topics.best.publish(rec)
        # on disk first: whatever a subscriber has seen survives a crash of this node
        self._write(self.topics.records_name, rec, stamp.nanoseconds)
        if self.topics.records.get_subscription_count():  # volatile: unheard when unmatched
            self.topics.records.publish(rec)
        self._progress_stale = True
        self._progress_if_due()  # else the next tick, or the end (_end, close), publishes it

    def _write(self, topic, msg, stamp_ns) -> None:
        if self.bag is not None:
            self.bag.write(topic, msg, stamp_ns)
            self.bag_messages += 1

    def progress(self) -> SearchProgress:
        t = self.run.tally
        msg = SearchProgress(
            total=t.total,
            done=t.done,
            collisions=t.counts[COLLISION],
            errors=t.counts[ERROR],
            force_closure=t.force_closure,
        )
        msg.header.frame_id = self.config.object_frame
        msg.header.stamp = self.node.get_clock().now().to_msg()
        if t.best is not None:
            msg.best_epsilon = float(t.best.epsilon)
            msg.best_index = int(t.best.index)
        return msg

    def _progress_if_due(self) -> None:
        """Progress of the records settled since the last one, once PROGRESS_PERIOD is over."""
        if self._progress_stale and time.monotonic() - self._progress_at >= PROGRESS_PERIOD:
            self._publish_progress()

    def _publish_progress(self, publish: bool = True) -> None:
        """The progress now, into the bag and, with `publish`, on the topic and to on_progress
        (not once the node's context is shut down: an interrupted search's last progress)."""
        self._progress_at = time.monotonic()
        self._progress_stale = False
        msg = self.progress()
        self._write(
            self.topics.progress_name,
            msg,
            rclpy.time.Time.from_msg(msg.header.stamp).nanoseconds,
        )
        if not publish:
            return
        self.topics.progress.publish(msg)
        if self.on_progress is not None:
            self.on_progress(msg)

    def _log(self, level: str, text: str) -> None:
        # one call site per severity: rclpy refuses a call site whose severity changes
        logger = self.node.get_logger()
        if level == "error":
            logger.error(text)
        elif level == "warning":
            logger.warning(text)
        else:
            logger.info(text)

    # ---- the end ------------------------------------------------------------------------
    def close(self) -> None:
        """Close the bag (complete and readable), once, its last progress that of its last
        record (also when the search was interrupted); forget requests in flight."""
        for aid in list(self._futures):
            self._forget(self.run.dispatcher.attempt(aid))
        if self.probe is not None:
            self.probe.forget()
        if self.bag is not None:
            if self._progress_stale:  # an interrupted search's: the bag's at least
                self._publish_progress(publish=self.node.context.ok())
            self.bag.close()
            self.bag = None

    def summary(self, interrupted: bool = False) -> str:
        return self.run.summary(
            self.title,
            interrupted=interrupted,
            bag=f"{self.bag_path} ({self.bag_messages} messages)",
        )


__all__ = ["SearchDriver", "SearchTopics", "make_clients", "local_models", "open_bag", "LATCHED"]
