"""Where the installed ROS packages are: the prefixes of AMENT_PREFIX_PATH (what `source
install/setup.bash` sets), and the files below them. No ROS import: only the environment.

The one lookup of an installed file for the core, the nodes, the tools, the benchmarks and the
tests: `executable(name)` is `<prefix>/lib/<package>/<name>` of the first prefix holding it
(where `ros2 run` looks), `installed("share", package, ...)` any other installed path.
"""

from __future__ import annotations

import os
from pathlib import Path

#: The package of the suite's nodes and shared config.
NODE_PACKAGE = "grasp_quality_node"


class NotInstalledError(FileNotFoundError):
    """An installed file was not found in any AMENT_PREFIX_PATH prefix."""


def prefixes() -> list[Path]:
    """The prefixes of AMENT_PREFIX_PATH, in order (empty entries skipped)."""
    return [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]


def installed(*parts: str, kind: str = "any") -> Path | None:
    """`<prefix>/<parts...>` of the first prefix where it exists (`kind` 'file' or 'dir':
    only that kind); None when no prefix holds it."""
    for prefix in prefixes():
        path = prefix.joinpath(*parts)
        if kind == "file" and path.is_file() or kind == "dir" and path.is_dir():
            return path
        if kind == "any" and path.exists():
            return path
    return None


def executable(name: str, package: str = NODE_PACKAGE) -> Path:
    """`<prefix>/lib/<package>/<name>` of the first prefix holding it as an executable file;
    NotInstalledError (naming it and the fix) when none does."""
    for prefix in prefixes():
        path = prefix / "lib" / package / name
        if path.is_file() and os.access(path, os.X_OK):
            return path
    raise NotInstalledError(
        f"executable {package}/{name} not installed in AMENT_PREFIX_PATH "
        "(run `bash tools/setup.sh`)"
    )
