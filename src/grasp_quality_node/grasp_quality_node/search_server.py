"""The `grasp_search_server` node: the grasp search as the action `search_grasps`
(grasp_quality_msgs/action/SearchGrasps).

    ros2 run grasp_quality_node grasp_search_server \
        --ros-args --params-file config/search_server.yaml
    ros2 launch grasp_quality_node search_server.launch.xml

A goal names the hand, the object, the base pose, the grid (coordinates, minimum, maximum,
step), the joints, cone_edges and a bag path; the server's parameters give the rest (services,
in_flight, request_timeout, retries, server_wait, pre-check, contact tolerance, the bag
directory). The search is the one of `grasp_search`: the same SearchConfig check
(grasp_quality.experiments.search.read_config) and the same search_driver.SearchDriver around
the core's SearchRun (pre-check, dispatch, retries, bag, the search_records / search_progress /
best_grasp topics).

* Feedback: a SearchProgress at most every PROGRESS_PERIOD (0.1 s) while points settle, and
  one at the end.
* Result: the best SearchRecord (has_best false when none is force closure), the counts and
  the bag path; success false with the reason when aborted.
* Cancel: no more requests are sent, those in flight are dropped (their points stay
  unrecorded), the bag is closed complete and readable; the goal ends CANCELED with the counts
  so far.
* Refused goals (unknown hand or object, arrays of different lengths, a step <= 0, more grid
  points than MAX_GOAL_GRID_POINTS, a bag path that exists or cannot be written): a ROS 2 goal
  response carries no reason, so such a goal is accepted and aborted at once, success false,
  the reason in `message`; nothing is recorded.
* One goal at a time: a goal arriving while one runs is refused that way ("busy"), not queued
  (a queued search could wait for hours unseen; the client retries when it wants).
"""

from __future__ import annotations

import pathlib
import sys
from collections.abc import Sequence

import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.task import Future

from grasp_quality.defaults import (
    DEFAULT_EVALUATIONS,
    DEFAULT_HAND,
    DEFAULT_OBJECT,
    DEFAULT_OBJECTIVE,
    MAX_GOAL_GRID_POINTS,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.experiments.search import SearchConfig, default_bag_path, read_config
from grasp_quality.status import RecordStatus
from grasp_quality_msgs.action import SearchGrasps

from . import params, search_node, startup
from .params import ConfigError
from .search_driver import SearchDriver, SearchTopics, local_models, make_clients

NODE_NAME = "grasp_search_server"
ACTION_NAME = "search_grasps"

#: the grasp_search parameters a server sets for every goal (the goal gives the others)
SHARED = (
    "object_frame",
    "grid.frame",
    "close_fingers",
    "precheck",
    "services",
    "in_flight",
    "request_timeout",
    "retries",
    "server_wait",
    "materials_file",
    "contact_tolerance",
    "model_paths",
)
PARAMETERS = {
    **{name: search_node.PARAMETERS[name] for name in SHARED},
    "bag_directory": (
        "bags",
        True,
        "directory of the bags of goals whose bag_path is empty "
        "(bags/search_<hand>_<object>_<YYYYmmdd-HHMMSS>)",
    ),
}


def goal_params(goal: SearchGrasps.Goal) -> dict:
    """The search parameters a goal gives (the grasp_search node's names)."""
    p, q = goal.base_pose.position, goal.base_pose.orientation
    return {
        "hand": goal.hand,
        "object": goal.object,
        "base_position": [p.x, p.y, p.z],
        "base_orientation": [q.x, q.y, q.z, q.w],
        "grid.coordinates": list(goal.coordinates),
        "grid.minimum": [float(v) for v in goal.minimum],
        "grid.maximum": [float(v) for v in goal.maximum],
        "grid.step": [float(v) for v in goal.step],
        "joint_names": list(goal.joints.name),
        "joint_positions": [float(v) for v in goal.joints.position],
        "cone_edges": int(goal.cone_edges),
        "bag_path": goal.bag_path,
        "strategy": goal.strategy or "grid",
        "evaluations": int(goal.evaluations) or DEFAULT_EVALUATIONS,
        "seed": int(goal.seed),
        "objective": goal.objective or DEFAULT_OBJECTIVE,
        # optimize: the goal's coordinates and bounds are the optimiser's (any pose coordinate
        # or settable joint; the step is not used)
        "optimize.coordinates": list(goal.coordinates),
        "optimize.minimum": [float(v) for v in goal.minimum],
        "optimize.maximum": [float(v) for v in goal.maximum],
    }


class GraspSearchServer(Node):
    def __init__(self, **kwargs: object) -> None:
        super().__init__(NODE_NAME, **kwargs)
        params.declare(self, PARAMETERS)
        shared = {name: self.param(name) for name in SHARED}
        # the shared parameters are checked once, at start, with a stand-in goal
        try:
            read_config(
                {
                    **shared,
                    "hand": DEFAULT_HAND,
                    "object": DEFAULT_OBJECT,
                    "base_position": [0.0, 0.0, 0.0],
                    "base_orientation": [0.0, 0.0, 0.0, 1.0],
                }
            )
        except GraspInputError as exc:
            raise ConfigError(str(exc)) from None
        self.shared = shared
        self.engine = params.make_engine(
            hand=DEFAULT_HAND,
            object_id=DEFAULT_OBJECT,
            materials_file=shared["materials_file"],
            model_paths=shared["model_paths"],
            tolerance=shared["contact_tolerance"],
        )
        self.eval_clients = make_clients(self, [s for s in shared["services"] if s])
        self.topics = SearchTopics(self)
        self.running: SearchDriver | None = None
        self.server = ActionServer(
            self,
            SearchGrasps,
            ACTION_NAME,
            execute_callback=self._execute,
            goal_callback=lambda goal: GoalResponse.ACCEPT,
            cancel_callback=lambda handle: CancelResponse.ACCEPT,
        )
        self.get_logger().info(
            f"ready: action {self.resolve_action_name()}, servers "
            f"{', '.join(self.eval_clients)}, bags in {self.param('bag_directory')}"
        )

    def param(self, name: str) -> object:
        return params.get(self, PARAMETERS, name)

    def resolve_action_name(self) -> str:
        ns = self.get_namespace().rstrip("/")
        return f"{ns}/{ACTION_NAME}"

    def goal_config(self, goal: SearchGrasps.Goal) -> tuple[SearchConfig, pathlib.Path]:
        """The checked SearchConfig of a goal (GraspInputError naming the field) and its bag
        path."""
        config = read_config({**self.shared, **goal_params(goal)}, max_points=MAX_GOAL_GRID_POINTS)
        # an unknown hand is refused here; an object registered on the servers only is
        # evaluated without the local pre-check
        config = local_models(self.engine, config, self.get_logger().warning)
        bag = (
            pathlib.Path(config.bag_path)
            if config.bag_path
            else default_bag_path(config.hand, config.object, self.param("bag_directory"))
        )
        return config, bag

    @staticmethod
    def _refused(goal_handle, reason):
        goal_handle.abort()
        return SearchGrasps.Result(success=False, message=reason)

    async def _execute(self, goal_handle):
        if self.running is not None:
            reason = (
                f"busy: a search ({self.running.config.hand} on {self.running.config.object}, "
                f"bag {self.running.bag_path}) is running; one goal at a time"
            )
            self.get_logger().warning(f"goal refused: {reason}")
            return self._refused(goal_handle, reason)
        try:
            config, bag = self.goal_config(goal_handle.request)
            done = Future()
            driver = SearchDriver(
                self,
                config,
                self.eval_clients,
                self.topics,
                self.engine,
                bag_path=bag,
                title=f"search_grasps: {config.hand} on {config.object}: {config.describe()}",
                on_progress=lambda m: goal_handle.publish_feedback(
                    SearchGrasps.Feedback(progress=m)
                ),
                on_done=lambda: done.set_result(True),
                should_cancel=lambda: goal_handle.is_cancel_requested,
            )
        except (GraspInputError, ConfigError) as exc:
            self.get_logger().warning(f"goal refused: {exc}")
            return self._refused(goal_handle, f"goal refused: {exc}")
        self.running = driver
        try:
            driver.start()
            await done
        finally:
            self.running = None
            driver.close()
        summary = driver.summary()
        self.get_logger().info(summary)
        result = self.result(driver, summary)
        if driver.run.cancelled:
            goal_handle.canceled()
        elif driver.run.aborted:
            goal_handle.abort()
        else:
            goal_handle.succeed()
        return result

    @staticmethod
    def result(driver: SearchDriver, summary: str) -> SearchGrasps.Result:
        """The goal's result: best record, counts, bag path; success false with the reason
        when cancelled or aborted."""
        run, t = driver.run, driver.run.tally
        ok = not (run.cancelled or run.aborted)
        result = SearchGrasps.Result(
            success=ok,
            message=summary if ok else ("cancelled" if run.cancelled else run.aborted),
            has_best=driver.best_record is not None,
            total=t.total,
            done=t.done,
            evaluated=t.counts[RecordStatus.EVALUATED],
            collisions=t.counts[RecordStatus.COLLISION],
            errors=t.counts[RecordStatus.ERROR],
            force_closure=t.force_closure,
            bag_path=str(driver.bag_path),
        )
        if driver.best_record is not None:
            result.best = driver.best_record
        return result


def main(args: Sequence[str] | None = None) -> int:
    text = params.help_text(args, __doc__, PARAMETERS)
    if text is not None:
        print(text)
        return 0
    startup.init(args)
    node = None
    code = 0
    try:
        node = GraspSearchServer()
        startup.release()
        rclpy.spin(node)
    except startup.INTERRUPTS as exc:
        if not startup.is_interrupt(exc):
            raise
    except ConfigError as exc:
        rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start: {exc}")
        code = 1
    finally:
        if node is not None:
            if node.running is not None:
                node.running.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
