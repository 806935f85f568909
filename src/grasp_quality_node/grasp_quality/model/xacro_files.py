"""Vendor hands shipped as xacro: a hand's URDF may be a ``.xacro`` file, expanded at load.

Many vendors ship their grippers' descriptions as xacro only (a macro file plus a top-level
``<gripper>.urdf.xacro``). A grasp profile names the top-level file (``urdf:
robotiq_description/urdf/robotiq_2f_85_gripper.urdf.xacro``, or the hand directory holds
``<id>.urdf.xacro``) and, when the file takes arguments, gives them as ``xacro_args: {name:
value}`` (what `xacro file.urdf.xacro name:=value` would be given; the vendor's launch files
show them). The file is expanded with ROS's own xacro (the PyPI package of ros/xacro), in
memory: nothing is written.

* ``$(find pkg)`` resolves to the package's directory as a mesh's ``package://pkg`` does
  (an ancestor named ``pkg``, the model roots, AMENT_PREFIX_PATH, ROS_PACKAGE_PATH: see
  `hand_loader.package_dirs`), not only to an installed ROS package.
* Every file the expansion reads (``xacro:include``, ``xacro.load_yaml``) must lie inside the
  model root of the top-level file or inside a package found by ``$(find)``, as meshes must
  (`locations.confined`; GRASP_QUALITY_ALLOW_EXTERNAL_MESHES=1 lifts it).
* Errors (an unknown argument, a missing include, a macro error) are a GraspInputError naming
  the file and xacro's message.

xacro evaluates the Python expressions in ``${...}``: expand only files you trust, as you would
run xacro itself. A loaded hand is cached by the top-level file's and the profile's
modification times: after editing an included file, touch the top-level one (or restart).
"""

from __future__ import annotations

import io
import os
import threading
from collections.abc import Callable, Mapping
from contextlib import redirect_stderr
from pathlib import Path

from grasp_quality.defaults import MAX_MODEL_FILE_BYTES
from grasp_quality.errors import GraspInputError
from grasp_quality.model.locations import external_meshes_allowed, model_root_of
from grasp_quality.validate import clamp, excerpt

#: file name endings of a hand description that is expanded by xacro first
XACRO_SUFFIXES = (".xacro",)
#: xacro keeps its state in module globals: one expansion at a time
_LOCK = threading.Lock()


def is_xacro(path: str | os.PathLike) -> bool:
    """Whether a hand description file is a xacro file (by its name)."""
    return str(path).endswith(XACRO_SUFFIXES)


def xacro_args(value: object, where: str) -> dict[str, str]:
    """A profile's ``xacro_args`` (None: none) as {name: text}; GraspInputError naming `where`
    for anything but a mapping of names to strings, numbers or booleans."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise GraspInputError(
            f"{where}: xacro_args: {excerpt(value)} must be a mapping of argument names to values"
        )
    out = {}
    for name, v in value.items():
        if not isinstance(name, str) or not name.strip():
            raise GraspInputError(f"{where}: xacro_args: {excerpt(name)} is not an argument name")
        if isinstance(v, bool):
            v = "true" if v else "false"  # xacro's spelling, not Python's
        elif not isinstance(v, str | int | float):
            raise GraspInputError(
                f"{where}: xacro_args: {name}: {excerpt(v)} must be a string, number or boolean"
            )
        out[name] = str(v)
    return out


def expand(
    path: Path,
    args: Mapping[str, str],
    find: Callable[[str], Path],
    where: str,
) -> bytes:
    """The URDF (UTF-8 XML) of xacro file `path` expanded with arguments `args`; `find(pkg)` is
    the directory of package `pkg` (GraspInputError when it is none). GraspInputError naming
    `where` on any xacro error, a file read outside the allowed places, or an expansion larger
    than MAX_MODEL_FILE_BYTES."""
    try:
        import xacro
        import xacro.substitution_args as subst
    except ImportError:  # pragma: no cover - a requirement of the suite
        raise GraspInputError(
            f"{where}: a xacro file, and the xacro package is not installed (pip install xacro)"
        ) from None
    packages: list[Path] = []
    unfound: list[GraspInputError] = []  # xacro wraps what $(find) raises: raised as it was

    def find_package(pkg: str) -> str:
        try:
            d = Path(find(pkg))
        except GraspInputError as exc:
            unfound.append(exc)
            raise
        packages.append(d.resolve())
        return str(d)

    messages = io.StringIO()
    with _LOCK:
        saved = subst._eval_find
        subst._eval_find = find_package
        try:
            with redirect_stderr(messages):  # xacro prints where it failed; kept for the error
                doc = xacro.process_file(str(path), mappings=dict(args))
            text = doc.toprettyxml(indent="  ", encoding="utf-8")
            includes = [Path(p) for p in xacro.all_includes]
        except Exception as exc:  # noqa: BLE001 - xacro raises many kinds
            if unfound:
                raise unfound[0] from None
            detail = " ".join(str(exc).split()) or type(exc).__name__
            trace = " ".join(messages.getvalue().split())
            hint = ""
            if "substitution" in detail.lower() and "arg" in detail.lower():
                hint = " (give it in the profile's xacro_args)"
            raise GraspInputError(
                f"{where}: xacro could not expand {path.name}: {clamp(detail, 400)}{hint}"
                + (f" [{clamp(trace, 300)}]" if trace else "")
            ) from None
        finally:
            subst._eval_find = saved
    if not external_meshes_allowed():
        allowed = [model_root_of(path)] + packages
        for inc in includes:
            real = inc.resolve()
            if not any(real.is_relative_to(a) for a in allowed):
                raise GraspInputError(
                    f"{where}: {path.name} reads {excerpt(str(inc))}, outside the model root "
                    f"{allowed[0]} and the packages it found (set "
                    "GRASP_QUALITY_ALLOW_EXTERNAL_MESHES=1 to allow others)"
                )
    if len(text) > MAX_MODEL_FILE_BYTES:
        raise GraspInputError(
            f"{where}: {path.name} expands to {len(text)} bytes, more than {MAX_MODEL_FILE_BYTES}"
        )
    return text


__all__ = ["XACRO_SUFFIXES", "expand", "is_xacro", "xacro_args"]
