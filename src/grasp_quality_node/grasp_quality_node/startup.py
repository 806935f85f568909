"""Start-up of the node executables: the DDS participant is created before the core is imported.

A node process spends about 1 s importing the core (trimesh, scipy, fcl) before it can create
its node, and Fast DDS discovers the other participants of the domain in its own threads, not
Python's. So the executables (`grasp_analyzer`, `grasp_search`, `grasp_search_server`: the
console scripts point at the functions below) create their participant first, holding it with a
hidden node, then import their module and run its `main`, which creates the real node and lets
the hidden one go (`release`): the participant lives while any node of the process does.
Measured on the project VM (2 cores), a client of a running analyzer, 8 starts each: created
after the imports, its service was ready 0.05 to 2.9 s later (over 1 s in 5 of 8 starts); with
the participant created before the imports, ready when they ended in 7 of 8 (the 8th 1.4 s).

The hidden node takes no global ROS arguments (remappings, `__node`, parameter files are the
real node's), has no rosout publisher and no parameter or type-description services (rclpy
still gives it its /parameter_events publisher). `--help` and `grasp_search --recover` need no
ROS: they skip all of this. rclpy's signal handlers are installed after the imports: Ctrl-C
during them exits 130 at once, SIGTERM terminates the process.

This module imports nothing of the core (checked by the import contracts in pyproject.toml).
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable, MutableMapping, Sequence
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions, install_signal_handlers
from rclpy.utilities import remove_ros_args

#: the hidden node that holds the participant during the imports (a leading underscore hides a
#: node from `ros2 node list`), named HOLD_NODE_<pid>: two processes starting at once hold
#: nodes of different names
HOLD_NODE = "_grasp_quality_start"
#: The Fast DDS profile of the analyzer (config/fastdds.xml): received samples' memory is freed
#: when they are released, instead of kept at the size of the largest sample ever received.
DDS_PROFILE = "fastdds.xml"
_DDS_ENV = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")

_hold: Node | None = None
_profile: Path | None = None


def use_bounded_dds_memory(environ: MutableMapping[str, str] = os.environ) -> Path | None:
    """Before rclpy.init: with Fast DDS (the default RMW), use config/fastdds.xml (history
    memory DYNAMIC), unless the user configured Fast DDS (a profiles file or
    RMW_FASTRTPS_USE_QOS_FROM_XML set): theirs wins. Returns the profile used, or None."""
    if not environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp").startswith("rmw_fastrtps"):
        return None
    if any(environ.get(k) for k in (*_DDS_ENV, "RMW_FASTRTPS_USE_QOS_FROM_XML")):
        return None
    prefixes = [p for p in environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    candidates = [Path(p, "share", "grasp_quality_node", "config", DDS_PROFILE) for p in prefixes]
    candidates.append(Path(__file__).resolve().parents[3] / "config" / DDS_PROFILE)
    for path in candidates:
        if path.is_file():
            environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(path)
            environ["RMW_FASTRTPS_USE_QOS_FROM_XML"] = "1"
            return path
    return None


def init(
    args: Sequence[str] | None = None, *, bounded_memory: bool = False, signals: bool = True
) -> Path | None:
    """rclpy.init for a node's `main`, unless `start` did it already. With `bounded_memory`,
    the analyzer's Fast DDS profile first (use_bounded_dds_memory); without `signals`, rclpy's
    signal handlers are not installed (`start`: during the imports Ctrl-C and SIGTERM act at
    once, as Python's own handlers do). Returns the profile (the one `start` chose, when it
    ran), or None."""
    global _profile
    if _hold is None:
        _profile = use_bounded_dds_memory() if bounded_memory else None
        options = None if signals else SignalHandlerOptions.NO
        rclpy.init(args=args, signal_handler_options=options)
    return _profile


#: what a user's stop raises out of a node's spin (see `is_interrupt`)
INTERRUPTS = (KeyboardInterrupt, ExternalShutdownException, SystemError)


def is_interrupt(exc: BaseException) -> bool:
    """True for what a user's stop raises out of a node's spin: KeyboardInterrupt, rclpy's
    ExternalShutdownException (a signal shut the context down), and a SystemError caused by a
    KeyboardInterrupt (Ctrl-C inside rclpy's C code, e.g. while it takes a large request,
    surfaces so). The mains catch INTERRUPTS and re-raise what this says is none."""
    if isinstance(exc, SystemError):
        return isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt)
    return isinstance(exc, (KeyboardInterrupt, ExternalShutdownException))


def release() -> None:
    """Destroy the hidden node (once the real node exists, which keeps the participant)."""
    global _hold
    hold, _hold = _hold, None
    if hold is not None:
        hold.destroy_node()


def start(
    module: str,
    args: Sequence[str] | None = None,
    *,
    bounded_memory: bool = False,
    plain: Sequence[str] = (),
) -> int:
    """rclpy.init and the hidden node, then `module`'s main(args); its exit code.

    Without ROS (straight to main) when `args` (sys.argv by default) ask for help outside the
    ROS arguments or hold one of `plain`. rclpy's signal handlers are installed after the
    imports, just before main: during them Ctrl-C ends the process at once with 130 and
    SIGTERM terminates it, before any node exists (as before this start-up existed).
    """
    global _hold
    argv = list(sys.argv if args is None else args)
    if not _needs_ros(argv, plain):
        return importlib.import_module(module).main(args)
    init(args, bounded_memory=bounded_memory, signals=False)
    _hold = Node(
        f"{HOLD_NODE}_{os.getpid()}",
        use_global_arguments=False,
        enable_rosout=False,
        start_parameter_services=False,
        parameter_overrides=[Parameter("start_type_description_service", value=False)],
    )
    try:
        try:
            main = importlib.import_module(module).main
        except KeyboardInterrupt:
            return 130
        install_signal_handlers(SignalHandlerOptions.ALL)  # what rclpy.init installs
        return main(args)
    finally:
        release()
        rclpy.try_shutdown()


def _needs_ros(argv: list[str], plain: Sequence[str]) -> bool:
    try:
        own = remove_ros_args(argv)
    except RuntimeError:  # malformed ROS arguments: rclpy.init reports them
        return True
    return not any(a in ("-h", "--help", *plain) for a in own)


def _entry(module: str, **options) -> Callable[[Sequence[str] | None], int]:
    """A console script's function: `start(module, args, **options)`; its `node_module` names
    the node's module (where its PARAMETERS are)."""

    def main(args: Sequence[str] | None = None) -> int:
        return start(module, args, **options)

    main.node_module = module
    return main


grasp_analyzer = _entry("grasp_quality_node.analyzer", bounded_memory=True)
grasp_search = _entry("grasp_quality_node.search_node", plain=("--recover",))
grasp_search_server = _entry("grasp_quality_node.search_server")
