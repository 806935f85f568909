"""The `grasp_search` node: the grid search of Miller & Allen 1999, section 4.1.1, over ROS.

    ros2 run grasp_quality_node grasp_search --ros-args --params-file config/search.yaml
    ros2 launch grasp_quality_node search.launch.xml

What it does, in order:

1. builds the pose grid from its parameters (grasp_quality.experiments.grid.make_grid: a base pose, the
   varied coordinates among x, y, z with ranges and steps, offsets along the object frame's axes
   or the hand's own);
2. pre-checks every grid point in-process with `Engine.precheck` (the same core code the
   servers run before closing, with this node's `contact_tolerance`: keep it the servers'): a
   point whose open hand penetrates the object is recorded with status 'collision' and not sent;
3. sends the remaining points to the `evaluate_grasp` services named in `services`, at most
   `in_flight` requests outstanding per server, the next point to the least-loaded ready server
   (ties round robin). A request unanswered after `request_timeout` seconds, or whose server
   disappears from the graph, is re-sent (to another server when one is free) up to `retries`
   times. A lost request is forgotten at once (removed from the client's pending requests, so
   none pile up): an answer that still comes for it is dropped by rclpy, the retry covers the
   point. So no point is lost and none is recorded twice (grasp_quality.experiments.dispatch.Dispatcher);
4. writes every point, as soon as it is settled, to an MCAP bag (topic `search_records`,
   grasp_quality_msgs/SearchRecord with its GraspRequest and GraspQuality; plus
   `search_progress` and `best_grasp`), and publishes the same on those topics (progress and best
   grasp latched: transient local);
5. prints a summary (points, valid, collision, force closure, best epsilon and pose, wall time,
   per-server answers and losses) and exits: code 0 when every point is settled, 1 when it
   cannot start (a bad parameter, named) or no server was there for `server_wait` s (the points
   left are recorded as errors), 130 after Ctrl-C / SIGTERM (the bag is closed, complete up to
   there, and the summary says INTERRUPTED).

No grasp algorithm lives here: the pre-check and every evaluation are the core's.

Crash safety of the bag: rosbags' MCAP writer keeps messages in an in-memory chunk (up to 1 MiB)
and writes the summary, footer and metadata.yaml only on close, so a process killed with SIGKILL
leaves an empty .mcap and no metadata.yaml. This node therefore closes a chunk and flushes the
file after every record; Ctrl-C / SIGTERM close the bag properly. After a SIGKILL (or a power
loss) the file holds every record written so far but no footer: rebuild a readable bag with

    grasp_search --recover bags/search_XXXX      # writes bags/search_XXXX_recovered
"""

from __future__ import annotations

import datetime
import pathlib
import statistics
import sys
import time
import traceback

import rclpy
import rclpy.time
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState

from grasp_quality.defaults import DEFAULT_HAND, DEFAULT_OBJECT, MAX_CONE_EDGES, MIN_CONE_EDGES
from grasp_quality.errors import GraspInputError
from grasp_quality.experiments.dispatch import Dispatcher
from grasp_quality.experiments.grid import make_grid
from grasp_quality.status import RecordStatus, Status
from grasp_quality_msgs.msg import SearchProgress, SearchRecord
from grasp_quality_msgs.srv import EvaluateGrasp

from . import bags, convert, params
from .params import ConfigError

NODE_NAME = "grasp_search"

EVALUATED, COLLISION, ERROR = RecordStatus.EVALUATED, RecordStatus.COLLISION, RecordStatus.ERROR

# The paper's search (config/search.yaml explains the numbers): palm flat against the +x side of
# the handset, palm +z (approach) along object -x, palm +y along object +z; spread 0; y and z on
# a 15 mm grid.
PAPER_BASE_POSITION = [0.02805, 0.0, 0.0]
PAPER_BASE_ORIENTATION = [0.5, -0.5, -0.5, 0.5]

#: name -> (default, read_only, description), declared by params.declare (None: a string array
#: declared by type, unset: [])
PARAMETERS = {
    "hand": (DEFAULT_HAND, True, "installed hand id"),
    "object": (DEFAULT_OBJECT, True, "installed object id"),
    "object_frame": ("object", True, "frame id of the object frame in the records' headers"),
    "base_position": (
        PAPER_BASE_POSITION,
        True,
        "hand base link position in the object frame at grid offset 0, metres",
    ),
    "base_orientation": (
        PAPER_BASE_ORIENTATION,
        True,
        "hand base link orientation (x, y, z, w) in the object frame; fixed",
    ),
    "grid.coordinates": (
        ["y", "z"],
        True,
        "varied pose coordinates, among x, y, z (row-major: the last varies fastest)",
    ),
    "grid.minimum": ([-0.105, -0.045], True, "per coordinate: lowest offset, metres"),
    "grid.maximum": ([0.105, 0.045], True, "per coordinate: highest offset (inclusive), metres"),
    "grid.step": ([0.015, 0.015], True, "per coordinate: step, metres"),
    "grid.frame": (
        "object",
        True,
        "axes of the offsets: 'object' (object frame) or 'hand' "
        "(the base link's own axes at the base orientation)",
    ),
    "joint_names": (["spread"], True, "joints set at every grid point (the settable ones)"),
    "joint_positions": ([0.0], True, "their values, radians or metres (same order)"),
    "close_fingers": (
        True,
        True,
        "true: the servers close the fingers (the paper); false: evaluate the joints as given",
    ),
    "cone_edges": (
        0,
        True,
        f"sides of the friction pyramids, {MIN_CONE_EDGES} to {MAX_CONE_EDGES} "
        f"(the servers refuse more); 0: the servers' default",
    ),
    "precheck": (
        True,
        True,
        "skip points whose open hand penetrates the object "
        "(Engine.precheck); false sends every point",
    ),
    "services": (
        ["evaluate_grasp"],
        True,
        "evaluate_grasp service names (relative names resolve in this node's namespace)",
    ),
    "in_flight": (2, True, "requests outstanding per server at most"),
    "request_timeout": (30.0, True, "seconds before an unanswered request is re-sent"),
    "retries": (3, True, "re-sends per grid point after lost attempts before it is an error"),
    "server_wait": (
        30.0,
        True,
        "seconds to wait for a server (at start, or when all went away) before giving up",
    ),
    "bag_path": (
        "",
        True,
        "output bag directory (must not exist); empty: "
        "bags/search_<hand>_<object>_<YYYYmmdd-HHMMSS> under the current "
        "directory",
    ),
    **params.ENGINE_PARAMETERS,  # materials_file, contact_tolerance (pre-check), model_paths
}

RECORDS_TOPIC, PROGRESS_TOPIC, BEST_TOPIC = "search_records", "search_progress", "best_grasp"


def default_bag_path(hand, obj, now=None):
    stamp = (now or datetime.datetime.now()).strftime("%Y%m%d-%H%M%S")
    path = pathlib.Path("bags") / f"search_{hand}_{obj}_{stamp}"
    n = 1
    while path.exists():
        n += 1
        path = pathlib.Path("bags") / f"search_{hand}_{obj}_{stamp}_{n}"
    return path


class GraspSearch(Node):
    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        params.declare(self, PARAMETERS)
        self.started = time.monotonic()
        p = self.param
        self.hand, self.object, self.frame = p("hand"), p("object"), p("object_frame")
        try:
            self.grid = make_grid(
                p("base_position"),
                p("base_orientation"),
                p("grid.coordinates"),
                p("grid.minimum"),
                p("grid.maximum"),
                p("grid.step"),
                frame=p("grid.frame"),
            )
            self.joints = convert.joint_dict(
                JointState(
                    name=list(p("joint_names")), position=[float(v) for v in p("joint_positions")]
                ),
                "joint_names",
            )
        except GraspInputError as exc:
            raise ConfigError(str(exc)) from None
        except (TypeError, AssertionError) as exc:
            raise ConfigError(f"joint_names / joint_positions: {exc}") from None
        edges = p("cone_edges")
        if edges != 0 and not MIN_CONE_EDGES <= edges <= MAX_CONE_EDGES:
            raise ConfigError(
                f"parameter cone_edges: {edges} must be 0 (the servers' default) "
                f"or {MIN_CONE_EDGES} to {MAX_CONE_EDGES} (the servers refuse more)"
            )
        self.close_fingers = p("close_fingers")
        # the pre-check's engine: friction table and models as the servers', the contact
        # tolerance of `contact_tolerance` (the servers' default is the same 1e-4 m)
        self.engine = params.make_engine(
            hand=self.hand,
            object_id=self.object,
            materials_file=p("materials_file"),
            model_paths=p("model_paths"),
            tolerance=p("contact_tolerance"),
            smooth_angle=p("contact_smooth_angle"),
        )

        services = [s for s in p("services") if s]
        if not services:
            raise ConfigError("parameter services: no evaluate_grasp service named")
        self.eval_clients = {}
        for name in services:
            client = self.create_client(EvaluateGrasp, name, qos_profile=params.service_qos())
            if client.service_name in self.eval_clients:
                raise ConfigError(
                    f"parameter services: {name} given twice (resolves to {client.service_name})"
                )
            self.eval_clients[client.service_name] = client
        self.server_wait = float(p("server_wait"))
        if (
            p("in_flight") < 1
            or not p("request_timeout") > 0
            or p("retries") < 0
            or not self.server_wait > 0
        ):
            raise ConfigError(
                f"parameters in_flight ({p('in_flight')}) must be >= 1, "
                f"request_timeout ({p('request_timeout')}) and server_wait "
                f"({self.server_wait}) > 0, retries ({p('retries')}) >= 0"
            )

        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.records_pub = self.create_publisher(SearchRecord, RECORDS_TOPIC, 100)
        self.progress_pub = self.create_publisher(SearchProgress, PROGRESS_TOPIC, latched)
        self.best_pub = self.create_publisher(SearchRecord, BEST_TOPIC, latched)

        bag_path = p("bag_path")
        self.bag_path = (
            pathlib.Path(bag_path) if bag_path else default_bag_path(self.hand, self.object)
        )
        if self.bag_path.exists():
            raise ConfigError(f"parameter bag_path: {self.bag_path} exists (not overwriting)")
        self.bag_path.parent.mkdir(parents=True, exist_ok=True)
        self.bag = None
        self.bag_messages = 0

        # counters
        self.counts = {EVALUATED: 0, COLLISION: 0, ERROR: 0}
        self.force_closure = 0
        self.best = None  # (epsilon, volume, SearchRecord)
        self.latencies = []
        self.per_server = {name: 0 for name in self.eval_clients}
        self.finished = False
        self.aborted = ""
        self._futures = {}  # attempt id -> (future, request)
        self._no_server_since = None
        self._failed_recorded = set()
        self.dispatcher = None
        self.first_sent = self.last_answer = None  # monotonic times of the evaluation phase

        self.bag = bags.BagWriter(self.bag_path)
        self.bag.__enter__()
        try:
            self._start()
        except BaseException:
            self.close()
            raise

    def _start(self):
        p = self.param
        self.get_logger().info(
            f"{self.hand} on {self.object}: {self.grid.describe()}; servers "
            f"{', '.join(self.eval_clients)}; in_flight {p('in_flight')}; bag {self.bag_path}"
        )
        self._precheck_all()
        self.dispatcher = Dispatcher(
            self._to_send,
            list(self.eval_clients),
            in_flight=p("in_flight"),
            timeout=float(p("request_timeout")),
            retries=p("retries"),
        )
        self._publish_progress()
        self.timer = self.create_timer(0.02, self._tick)
        self._tick()

    def param(self, name):
        """The value of a declared parameter; numbers and number lists as floats where the
        default is a float (a params file may write 0 for 0.0)."""
        return params.get(self, PARAMETERS, name)

    # ---- pre-check ----------------------------------------------------------------------
    def _precheck_all(self):
        """Engine.precheck for every point: collisions recorded now, the rest to be sent."""
        self._to_send = []
        t = time.monotonic()
        for point in self.grid:
            if not self.param("precheck"):
                self._to_send.append(point.index)
                continue
            try:
                links = self.engine.precheck(
                    self.hand, self.object, point.position, point.quaternion, self.joints
                )
            except GraspInputError as exc:
                if point.index == 0:
                    raise ConfigError(f"pre-check of grid point 0: {exc}") from None
                self._record(point.index, ERROR, f"pre-check refused the point: {exc}")
                continue
            if links:
                self._record(
                    point.index,
                    COLLISION,
                    "hand pose in collision: "
                    + ", ".join(links)
                    + " penetrate(s) the object (pre-check, not sent)",
                )
            else:
                self._to_send.append(point.index)
        self.precheck_time = time.monotonic() - t
        self.get_logger().info(
            f"pre-check: {len(self._to_send)} of {len(self.grid)} points clear, "
            f"{self.counts[COLLISION]} in collision ({self.precheck_time:.2f} s)"
        )

    # ---- requests -----------------------------------------------------------------------
    def request(self, index):
        point = self.grid[index]
        req = EvaluateGrasp.Request(
            hand=self.hand,
            object=self.object,
            as_given=not self.close_fingers,
            cone_edges=int(self.param("cone_edges")),
        )
        req.hand_pose = convert.pose_from_arrays(point.position, point.quaternion)
        req.joints = JointState(
            name=list(self.joints), position=[float(v) for v in self.joints.values()]
        )
        return req

    def _tick(self):
        if self.finished:
            return
        now = time.monotonic()
        d = self.dispatcher
        ready = {name for name, c in self.eval_clients.items() if c.service_is_ready()}
        for name in self.eval_clients:
            if name not in ready and d.servers[name].outstanding:
                for a in d.server_gone(name, now):
                    self._forget(a)
                    self.get_logger().warning(
                        f"{name} went away: grid point {a.index} (attempt {a.number}) re-queued"
                    )
        for a in d.expire(now):
            self._forget(a)
            self.get_logger().warning(
                f"no answer from {a.server} for grid point {a.index} within "
                f"{d.timeout:g} s (attempt {a.number}): re-queued"
            )
        self._send(now, ready)
        self._settle_failures()
        if d.finished:
            self._finish()
            return
        if ready or d.outstanding:
            self._no_server_since = None
        elif self._no_server_since is None:
            self._no_server_since = now
        elif now - self._no_server_since > self.server_wait:
            self.aborted = (
                f"no evaluate_grasp server ({', '.join(self.eval_clients)}) for "
                f"{self.server_wait:g} s"
            )
            self.get_logger().error(self.aborted + ": the remaining points are recorded as errors")
            d.fail_all(self.aborted)
            for attempt_id in list(self._futures):
                self._forget(d.attempt(attempt_id))
            self._settle_failures()
            self._finish()

    def _send(self, now, ready=None):
        """Send what the dispatcher assigns now (to the ready servers)."""
        if ready is None:
            ready = {name for name, c in self.eval_clients.items() if c.service_is_ready()}
        for a in self.dispatcher.assign(now, ready):
            if self.first_sent is None:
                self.first_sent = now
            req = self.request(a.index)
            future = self.eval_clients[a.server].call_async(req)
            self._futures[a.id] = (future, req)
            future.add_done_callback(lambda f, aid=a.id: self._on_answer(aid, f))

    def _forget(self, attempt):
        """Attempt `attempt` is lost (timed out, server gone): drop its future here and from its
        client's pending requests, so that lost requests do not pile up; an answer that still
        comes is dropped by rclpy (the point's retry covers it)."""
        future, _ = self._futures.pop(attempt.id, (None, None))
        if future is not None:
            self.eval_clients[attempt.server].remove_pending_request(future)

    def _settle_failures(self):
        for index, why in list(self.dispatcher.failed.items()):
            if index not in self._failed_recorded:
                self._failed_recorded.add(index)
                self._record(index, ERROR, why)

    def _on_answer(self, attempt_id, future):
        if self.finished:
            return
        attempt = self.dispatcher.attempt(attempt_id)
        entry = self._futures.pop(attempt_id, None)
        if entry is None:  # lost (and forgotten) before its answer was handled
            self.get_logger().debug(
                f"answer from {attempt.server} for grid point "
                f"{attempt.index} dropped: the request was given up"
            )
            return
        _, req = entry
        now = time.monotonic()
        exc = future.exception() if not future.cancelled() else RuntimeError("cancelled")
        if exc is not None:
            self.get_logger().warning(
                f"{attempt.server}: request for grid point {attempt.index} failed: {exc}"
            )
            self.dispatcher.lost(attempt_id, now, f"request failed: {exc}")
            return
        if not self.dispatcher.answered(attempt_id, now):
            self.get_logger().info(
                f"late answer from {attempt.server} for grid point "
                f"{attempt.index} dropped (already recorded)"
            )
            return
        self.latencies.append(now - attempt.sent)
        self.last_answer = now
        self.per_server[attempt.server] += 1
        response = future.result()
        if response.success:
            status, message = EVALUATED, ""
        elif response.quality.status == Status.COLLISION:
            status, message = COLLISION, response.message
        else:
            status, message = ERROR, response.message
        self._record(
            attempt.index, status, message, server=attempt.server, request=req, response=response
        )  # on disk first: what was answered is never lost
        self._send(now)  # then the next point (the timer is only a back-stop)
        if self.dispatcher.finished:
            self._finish()

    # ---- records ------------------------------------------------------------------------
    def _record(self, index, status, message, *, server="", request=None, response=None):
        point = self.grid[index]
        stamp = self.get_clock().now()
        rec = SearchRecord(
            index=index,
            coordinates=list(point.coordinates),
            values=[float(v) for v in point.values],
            status=status,
            message=message,
            server=server,
        )
        rec.header.frame_id = self.frame
        rec.header.stamp = stamp.to_msg()
        rec.hand_pose = convert.pose_from_arrays(point.position, point.quaternion)
        rec.request = convert.request_msg(request if request is not None else self.request(index))
        if response is not None and status == EVALUATED:
            rec.quality = response.quality
        self.counts[status] += 1
        if status == EVALUATED and response.force_closure:
            self.force_closure += 1
            key = (response.epsilon, response.volume)
            if self.best is None or key > self.best[:2]:
                self.best = (response.epsilon, response.volume, rec)
                self._write(self.best_pub.topic_name, rec, stamp.nanoseconds)
                self.best_pub.publish(rec)
        if status == ERROR:
            self.get_logger().warning(f"grid point {index}: {message}")
        # on disk first: whatever a subscriber has seen survives a crash of this node
        self._write(self.records_pub.topic_name, rec, stamp.nanoseconds)
        self.records_pub.publish(rec)
        if self.dispatcher is not None:
            self._publish_progress()

    def _write(self, topic, msg, stamp_ns):
        self.bag.write(topic, msg, stamp_ns)
        self.bag_messages += 1

    def progress(self):
        msg = SearchProgress(
            total=len(self.grid),
            done=sum(self.counts.values()),
            collisions=self.counts[COLLISION],
            errors=self.counts[ERROR],
            force_closure=self.force_closure,
        )
        msg.header.frame_id = self.frame
        msg.header.stamp = self.get_clock().now().to_msg()
        if self.best is not None:
            msg.best_epsilon = float(self.best[0])
            msg.best_index = int(self.best[2].index)
        return msg

    def _publish_progress(self):
        msg = self.progress()
        self._write(
            self.progress_pub.topic_name,
            msg,
            rclpy.time.Time.from_msg(msg.header.stamp).nanoseconds,
        )
        self.progress_pub.publish(msg)

    # ---- the end ------------------------------------------------------------------------
    def _finish(self):
        if not self.finished:
            self.finished = True
            self.timer.cancel()

    def close(self):
        """Close the bag (complete and readable), once."""
        if self.bag is not None:
            self.bag.close()
            self.bag = None

    def summary(self, interrupted=False):
        n = len(self.grid)
        done = sum(self.counts.values())
        wall = time.monotonic() - self.started
        d = self.dispatcher
        coll, err, ev = self.counts[COLLISION], self.counts[ERROR], self.counts[EVALUATED]
        lines = [f"grasp_search: {self.hand} on {self.object}: {self.grid.describe()}"]
        if interrupted or self.aborted:
            lines.append(
                f"  {'INTERRUPTED' if interrupted else 'ABORTED: ' + self.aborted}: "
                f"{done} of {n} points settled"
            )
        lines.append(
            f"  points {n}: valid {n - coll - err} (clear of the object), collision "
            f"{coll}, evaluated {ev}, errors {err}"
        )
        if self.best is not None:
            eps, vol, rec = self.best
            values = ", ".join(f"{c}={v:+.4f}" for c, v in zip(rec.coordinates, rec.values))
            p, q = rec.hand_pose.position, rec.hand_pose.orientation
            lines.append(
                f"  force closure {self.force_closure}; best epsilon {eps:.4f}, volume "
                f"{vol:.4f} at grid point {rec.index} ({values}): position "
                f"[{p.x:.5f}, {p.y:.5f}, {p.z:.5f}] m, orientation "
                f"[{q.x:.4f}, {q.y:.4f}, {q.z:.4f}, {q.w:.4f}]"
            )
        else:
            lines.append(f"  force closure {self.force_closure}; best epsilon 0 (none)")
        if d is not None:
            servers = "; ".join(
                f"{name} {self.per_server[name]} answers, {d.servers[name].lost} lost"
                for name in self.eval_clients
            )
            lines.append(f"  servers: {servers}; duplicates dropped {d.duplicates}")
        rt = (
            f", request round trip median {statistics.median(self.latencies) * 1e3:.0f} ms"
            if self.latencies
            else ""
        )
        rate = f", {ev / wall:.2f} evaluated points/s" if wall > 0 else ""
        lines.append(
            f"  wall time {wall:.1f} s (pre-check {getattr(self, 'precheck_time', 0):.2f}"
            f" s){rate}{rt}"
        )
        if (
            self.first_sent is not None
            and self.last_answer is not None
            and self.last_answer > self.first_sent
        ):
            phase = self.last_answer - self.first_sent
            lines.append(
                f"  evaluation phase {phase:.2f} s (first request to last answer): "
                f"{sum(self.per_server.values()) / phase:.2f} answers/s"
            )
        lines.append(f"  bag: {self.bag_path} ({self.bag_messages} messages)")
        return "\n".join(lines)


def main(args=None):
    argv = list(sys.argv if args is None else args)
    if "--recover" in argv:
        i = argv.index("--recover")
        if i + 1 >= len(argv):
            print("usage: grasp_search --recover BAG_DIR [OUT_DIR]", file=sys.stderr)
            return 2
        out = argv[i + 2] if i + 2 < len(argv) and not argv[i + 2].startswith("-") else None
        dst, n = bags.recover_bag(argv[i + 1], out)
        print(f"recovered {n} messages into {dst}")
        return 0

    rclpy.init(args=args)
    node = None
    code = 0
    interrupted = False
    try:
        node = GraspSearch()
        while rclpy.ok() and not node.finished:
            rclpy.spin_once(node, timeout_sec=0.1)
        if not node.finished:  # the context was shut down (SIGINT, SIGTERM)
            interrupted, code = True, 130
        else:
            code = 1 if node.aborted else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
        code = 130
    except ConfigError as exc:
        rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start: {exc}")
        code = 1
    except Exception:  # noqa: BLE001 - close the bag whatever happened
        traceback.print_exc()
        code = 1
    finally:
        if node is not None:
            try:
                node.close()
            finally:
                print(node.summary(interrupted=interrupted), flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
