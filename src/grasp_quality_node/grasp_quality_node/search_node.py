"""The `grasp_search` node: the grid search of Miller & Allen 1999, section 4.1.1, over ROS.

    ros2 run grasp_quality_node grasp_search --ros-args --params-file config/search.yaml
    ros2 launch grasp_quality_node search.launch.xml

What it does, in order:

1. reads its parameters into a checked, frozen grasp_quality.experiments.search.SearchConfig
   (`read_config`: the pose grid by grid_from_params, a base pose and the varied coordinates
   among x, y, z with ranges and steps, offsets along the object frame's axes or the hand's own);
2. after start-up, in the spin loop (so Ctrl-C during it still prints the summary), pre-checks
   every grid point in-process with `Engine.precheck` (the same core code the servers run
   before closing, with this node's `contact_tolerance`: keep it the servers'): a point whose
   open hand penetrates the object is recorded with status 'collision' and not sent;
3. sends the remaining points to the `evaluate_grasp` services named in `services`, at most
   `in_flight` requests outstanding per server, the next point to the least-loaded ready server
   (ties round robin). A request unanswered after `request_timeout` seconds, or whose server
   disappears from the graph, is re-sent (to another server when one is free) up to `retries`
   times. A lost request is forgotten at once (removed from the client's pending requests, so
   none pile up): an answer that still comes for it is dropped by rclpy, the retry covers the
   point. So no point is lost and none is recorded twice
   (grasp_quality.experiments.dispatch.Dispatcher);
4. writes every point, as soon as it is settled, to an MCAP bag (topic `search_records`,
   grasp_quality_msgs/SearchRecord with its GraspRequest and GraspQuality; plus
   `search_progress` and `best_grasp`), and publishes the same on those topics (progress and best
   grasp latched: transient local);
5. prints a summary (points, valid, collision, force closure, best epsilon and pose, wall time,
   per-server answers and losses) and exits: code 0 when every point is settled, 1 when it
   cannot start (a bad parameter, named) or no server was there for `server_wait` s (the points
   left are recorded as errors), 130 after Ctrl-C / SIGTERM (the bag is closed, complete up to
   there, and the summary says INTERRUPTED).

On a terminal (stdout a tty) a progress bar shows the points settled; logs go to stderr.
The search itself (pre-check, dispatch, retries, records, bag) is search_driver.SearchDriver
around the core's SearchRun: the same code as the SearchGrasps action (search_server.py).

No grasp algorithm lives here: the pre-check and every evaluation are the core's.

Crash safety of the bag: rosbags' MCAP writer keeps messages in an in-memory chunk (up to 1 MiB)
and writes the summary, footer and metadata.yaml only on close, so a process killed with SIGKILL
leaves an empty .mcap and no metadata.yaml. This node therefore closes a chunk and flushes the
file after every record; Ctrl-C / SIGTERM close the bag properly. After a SIGKILL (or a power
loss) the file holds every record written so far but no footer: rebuild a readable bag with

    grasp_search --recover bags/search_XXXX [OUT_DIR]   # writes bags/search_XXXX_recovered

Every error that stops it is one line naming the path or parameter and the problem (exit 1):
a bag_path that exists or cannot be written, a --recover source that is missing, holds no
.mcap or no readable record, or an output that exists.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from collections.abc import Callable, Sequence
from typing import TextIO

import rclpy
from rclpy.node import Node

from grasp_quality.defaults import DEFAULT_HAND, DEFAULT_OBJECT, MAX_CONE_EDGES, MIN_CONE_EDGES
from grasp_quality.engine import Engine
from grasp_quality.errors import GraspInputError
from grasp_quality.experiments.search import (
    SEARCH_DEFAULTS,
    SearchConfig,
    default_bag_path,
    read_config,
)

from . import bags, params, startup
from .params import DOUBLE_ARRAY, ConfigError
from .search_driver import SearchDriver, SearchTopics, local_models, make_clients

NODE_NAME = "grasp_search"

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
    "strategy": (
        "grid",
        True,
        "how the points are chosen: 'grid' (every grid point, the paper's) or 'optimize' "
        "(differential evolution within optimize.* bounds, or the grid's)",
    ),
    "evaluations": (105, True, "optimize: points proposed in all (the budget)"),
    "seed": (0, True, "optimize: the seed (the same seed, the same points and best grasp)"),
    "objective": (
        "epsilon",
        True,
        "optimize: the measure maximised: 'epsilon', 'volume' or a measure name (added to measures)",
    ),
    "optimize.coordinates": (
        None,
        True,
        "optimize: varied coordinates among x, y, z, roll, pitch, yaw (rad, about the base "
        "link at the base orientation) and settable joints; unset: the grid's coordinates",
    ),
    "optimize.minimum": (params.DOUBLE_ARRAY, True, "optimize: per coordinate, lowest value"),
    "optimize.maximum": (params.DOUBLE_ARRAY, True, "optimize: per coordinate, highest value"),
    "joint_names": (
        None,
        True,
        "joints set at every grid point (the settable ones; every movable one with "
        "close_fingers false); unset: none (config/search.yaml sets the Barrett's spread)",
    ),
    "joint_positions": (DOUBLE_ARRAY, True, "their values, radians or metres (same order)"),
    "close_fingers": (
        SEARCH_DEFAULTS["close_fingers"],
        True,
        "true: the servers close the fingers (the paper); false: evaluate the joints as given",
    ),
    "cone_edges": (
        SEARCH_DEFAULTS["cone_edges"],
        True,
        f"sides of the friction pyramids, {MIN_CONE_EDGES} to {MAX_CONE_EDGES} "
        f"(the servers refuse more); 0: the servers' default",
    ),
    "precheck": (
        SEARCH_DEFAULTS["precheck"],
        True,
        "skip points whose open hand penetrates the object "
        "(Engine.precheck); false sends every point",
    ),
    "services": (
        list(SEARCH_DEFAULTS["services"]),
        True,
        "evaluate_grasp service names (relative names resolve in this node's namespace)",
    ),
    "in_flight": (SEARCH_DEFAULTS["in_flight"], True, "requests outstanding per server at most"),
    "request_timeout": (
        SEARCH_DEFAULTS["request_timeout"],
        True,
        "seconds before an unanswered request is re-sent",
    ),
    "retries": (
        SEARCH_DEFAULTS["retries"],
        True,
        "re-sends per grid point after lost attempts before it is an error",
    ),
    "server_wait": (
        SEARCH_DEFAULTS["server_wait"],
        True,
        "seconds to wait for a server (at start, or when all went away) before giving up",
    ),
    "bag_path": (
        SEARCH_DEFAULTS["bag_path"],
        True,
        "output bag directory (must not exist); empty: "
        "bags/search_<hand>_<object>_<YYYYmmdd-HHMMSS> under the current "
        "directory",
    ),
    **params.ENGINE_PARAMETERS,  # materials_file, contact_tolerance (pre-check), model_paths
    # measures beyond the paper, sent in every request (srv/EvaluateGrasp; README, Measures)
    "measures": (None, True, "measure names of every request; unset: epsilon_l1, volume_l1"),
    "contact_model": ("hard", True, "'hard' (the paper's) or 'soft' contacts"),
    "gravity_direction": ([0.0, 0.0, 0.0], True, "object frame; zero: not given"),
    "samples": (0, True, "perturbed evaluations per grid point (robust measures)"),
    "translation_sigma": (0.0, True, "robust sampling: metres per axis"),
    "rotation_sigma": (0.0, True, "robust sampling: radians per axis"),
    "friction_sigma": (0.0, True, "robust sampling: relative friction spread"),
    "samples_seed": (0, True, "robust sampling: random seed of every request's samples"),
}


def read_node_config(node: Node) -> SearchConfig:
    """The node's parameters, read and checked in one place (ConfigError naming the one at
    fault)."""
    try:
        values = {name: params.get(node, PARAMETERS, name) for name in PARAMETERS}
        return read_config(values)
    except GraspInputError as exc:
        raise ConfigError(str(exc)) from None


def make_search_engine(
    config: SearchConfig, warn: Callable[[str], None] = lambda text: None
) -> tuple[Engine, SearchConfig]:
    """(the pre-check's engine, the config): friction table and models as the servers', the
    contact tolerance of `contact_tolerance` (the servers' default is the same 1e-4 m). An
    object registered on the servers but not installed here turns the local pre-check off
    (search_driver.local_models)."""
    engine = params.make_engine(
        hand=config.hand,
        object_id=DEFAULT_OBJECT,
        materials_file=config.materials_file,
        model_paths=config.model_paths,
        tolerance=config.contact_tolerance,
    )
    try:
        return engine, local_models(engine, config, warn)
    except GraspInputError as exc:
        raise ConfigError(f"parameters hand/object/materials_file/model_paths: {exc}") from None


class ProgressBar:
    """A one-line progress bar on a terminal (nothing when `stream` is not a tty)."""

    WIDTH = 30

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stdout
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.shown = False

    def __call__(self, progress) -> None:
        if not self.enabled or not progress.total:
            return
        filled = int(self.WIDTH * progress.done / progress.total)
        best = f", best epsilon {progress.best_epsilon:.4f}" if progress.force_closure else ""
        self.stream.write(
            f"\r[{'#' * filled}{'.' * (self.WIDTH - filled)}] {progress.done}/{progress.total}"
            f" points, {progress.collisions} collision, {progress.errors} errors, "
            f"{progress.force_closure} force closure{best}"
        )
        self.stream.flush()
        self.shown = True

    def end(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False


class GraspSearch(Node):
    """The one-shot search: parameters -> SearchConfig -> one SearchDriver. `start()` begins
    (pre-check and dispatch run in the spin loop)."""

    def __init__(self, *, progress: Callable | None = None, **kwargs: object) -> None:
        super().__init__(NODE_NAME, **kwargs)
        params.declare(self, PARAMETERS)
        config = read_node_config(self)
        # clients and publishers first: DDS discovers the servers (in its own threads) while
        # the pre-check's models load
        self.eval_clients = make_clients(self, config.services)
        self.topics = SearchTopics(self)
        self.engine, self.config = make_search_engine(config, self.get_logger().warning)
        bag_path = (
            pathlib.Path(self.config.bag_path)
            if self.config.bag_path
            else default_bag_path(self.config.hand, self.config.object)
        )
        self.driver = SearchDriver(
            self,
            self.config,
            self.eval_clients,
            self.topics,
            self.engine,
            bag_path=bag_path,
            on_progress=progress,
        )
        self.bag_path = self.driver.bag_path

    def start(self) -> None:
        self.driver.start()

    @property
    def finished(self) -> bool:
        return self.driver.finished

    @property
    def aborted(self) -> str:
        return self.driver.run.aborted

    def close(self) -> None:
        self.driver.close()

    def summary(self, interrupted: bool = False) -> str:
        return self.driver.summary(interrupted=interrupted)


def recover(argv: Sequence[str]) -> int:
    """`grasp_search --recover BAG_DIR [OUT_DIR]`: one line, exit 0 on success, 1 on error."""
    parser = argparse.ArgumentParser(
        prog="grasp_search --recover",
        description="rebuild a readable bag from the MCAP file of a killed search",
    )
    parser.add_argument("bag", help="the bag directory (or its .mcap file)")
    parser.add_argument("out", nargs="?", default=None, help="output bag (default <bag>_recovered)")
    args = parser.parse_args(argv)
    try:
        dst, n = bags.recover_bag(args.bag, args.out)
    except bags.RecoverError as exc:
        print(f"grasp_search --recover: {exc}", file=sys.stderr)
        return 1
    print(f"recovered {n} messages into {dst}")
    return 0


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    if "--recover" in argv:
        return recover(argv[argv.index("--recover") + 1 :])
    text = params.help_text(argv, __doc__, PARAMETERS)
    if text is not None:
        print(text)
        print("\n  grasp_search --recover BAG_DIR [OUT_DIR]: rebuild the bag of a killed search")
        return 0

    startup.init(args)
    node = None
    code = 0
    interrupted = False
    bar = ProgressBar()
    try:
        node = GraspSearch(progress=bar)
        startup.release()
        node.start()
        while rclpy.ok() and not node.finished:
            rclpy.spin_once(node, timeout_sec=0.1)
        if not node.finished:  # the context was shut down (SIGINT, SIGTERM)
            interrupted, code = True, 130
        else:
            code = 1 if node.aborted else 0
    except startup.INTERRUPTS as exc:
        if not startup.is_interrupt(exc):
            raise
        interrupted = True
        code = 130
    except ConfigError as exc:
        rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start: {exc}")
        code = 1
    finally:
        bar.end()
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
