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
* ``package://pkg/...`` in an include or ``xacro.load_yaml`` is read as ``$(find pkg)/...``
  (xacro itself would take it for a relative path).
* Every file the expansion reads (``xacro:include``, ``xacro.load_yaml``) must lie inside the
  model root of the top-level file or inside a package found by ``$(find)``, as meshes must
  (`locations.confined`; GRASP_QUALITY_ALLOW_EXTERNAL_MESHES=1 lifts it): it is refused before
  it is opened.
* Errors (an argument the file needs and is not given, a missing include, a macro error) are a
  GraspInputError naming the file, xacro's message and its chain of macros and files; so is
  an xacro_args name that the files neither declare (``<xacro:arg>``) nor use (``$(arg)``): a
  misspelt argument would silently leave its default.

xacro evaluates the Python expressions in ``${...}``: expand only files you trust, as you would
run xacro itself. A loaded hand is reloaded when the top-level file, the profile or any file
the expansion read changes (`Hand.sources`).
"""

from __future__ import annotations

import os
import re
import threading
from collections.abc import Callable, Mapping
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
        if v is None:  # `prefix:` with no value: the empty string
            v = ""
        elif isinstance(v, bool):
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
) -> tuple[bytes, tuple[Path, ...]]:
    """The URDF (UTF-8 XML) of xacro file `path` expanded with arguments `args`; `find(pkg)` is
    the directory of package `pkg` (GraspInputError when it is none). GraspInputError naming
    `where` on any xacro error (with xacro's chain of macros and files), an argument the files
    neither declare nor use, a file read outside the allowed places (refused before it is
    opened), or an expansion larger than MAX_MODEL_FILE_BYTES. Returns (the URDF, the files it
    read besides `path`)."""
    try:
        import xacro
        import xacro.substitution_args as subst
    except ImportError:  # pragma: no cover - a requirement of the suite
        raise GraspInputError(
            f"{where}: a xacro file, and the xacro package is not installed (pip install xacro)"
        ) from None
    packages: list[Path] = []
    refused: list[GraspInputError] = []  # xacro wraps what the hooks raise: raised as it was
    allowed = [model_root_of(path)]

    def find_package(pkg: str) -> str:
        try:
            d = Path(find(pkg))
        except GraspInputError as exc:
            refused.append(exc)
            raise
        packages.append(d.resolve())
        return str(d)

    def check(file: str) -> None:
        if external_meshes_allowed():
            return
        real = Path(file).resolve()
        if not any(real.is_relative_to(a) for a in allowed + packages):
            shown = excerpt(file) + ("" if str(real) == file else f" (-> {real})")
            refused.append(
                GraspInputError(
                    f"{where}: {path.name} reads {shown}, outside the model root {allowed[0]} "
                    "and the packages it found (set GRASP_QUALITY_ALLOW_EXTERNAL_MESHES=1 to "
                    "allow others)"
                )
            )
            raise refused[-1]

    def filename(spec: str) -> str:
        # package://pkg/rest as a mesh's (xacro itself reads it as a relative path)
        if spec.startswith("package://"):
            pkg, _, rest = spec[len("package://") :].partition("/")
            spec = os.path.join(find_package(pkg), rest)
        elif spec.startswith("file://"):
            spec = spec[len("file://") :]
        out = original(spec)
        wild = min((i for i in map(out.find, "*?[") if i >= 0), default=-1)
        if wild < 0:
            check(out)
            if os.path.isfile(out) and os.path.getsize(out) > MAX_MODEL_FILE_BYTES:
                refused.append(
                    GraspInputError(
                        f"{where}: {path.name} reads {excerpt(out)}, of "
                        f"{os.path.getsize(out)} bytes: more than {MAX_MODEL_FILE_BYTES}"
                    )
                )
                raise refused[-1]
        else:  # a glob: its fixed directory, before any file of it is opened
            if ".." in Path(out[wild:]).parts:
                refused.append(
                    GraspInputError(f"{where}: include {excerpt(out)}: '..' after a wildcard")
                )
                raise refused[-1]
            check(os.path.dirname(out[:wild]) or ".")
        return out

    with _LOCK:
        saved_find, original = subst._eval_find, xacro.abs_filename_spec
        subst._eval_find, xacro.abs_filename_spec = find_package, filename
        trace = ""
        try:
            try:
                doc = xacro.process_file(str(path), mappings=dict(args))
            except Exception:
                trace = _location(xacro)
                raise
            text = doc.toprettyxml(indent="  ", encoding="utf-8")
            includes = [str(p) for p in xacro.all_includes]
            for inc in includes:
                check(inc)
        except Exception as exc:  # noqa: BLE001 - xacro raises many kinds
            if refused:
                raise refused[0] from None
            detail = " ".join(str(exc).split()) or type(exc).__name__
            hint = ""
            if "substitution" in detail.lower() and "arg" in detail.lower():
                hint = " (give it in the profile's xacro_args)"
            raise GraspInputError(
                f"{where}: xacro could not expand {path.name}: {clamp(detail, 400)}{hint}"
                + (f" [{clamp(trace, 400)}]" if trace else "")
            ) from None
        finally:
            subst._eval_find, xacro.abs_filename_spec = saved_find, original
    unknown = sorted(set(args) - _arguments([str(path), *includes]))
    if unknown:
        raise GraspInputError(
            f"{where}: xacro_args: {', '.join(unknown)}: no argument of {path.name} or its "
            f"includes (declared: {', '.join(sorted(_arguments([str(path), *includes], True)))})"
        )
    if len(text) > MAX_MODEL_FILE_BYTES:
        raise GraspInputError(
            f"{where}: {path.name} expands to {len(text)} bytes, more than {MAX_MODEL_FILE_BYTES}"
        )
    # (an optional include that is not there is no source)
    read = (Path(inc) for inc in includes if Path(inc) != path and os.path.isfile(inc))
    return text, tuple(dict.fromkeys(read))


def _location(xacro) -> str:
    """Where xacro was when it failed: its chain of macros and files (what its command line
    prints, `xacro.print_location`, read from the same stacks instead of printed)."""
    out, word = [], "when instantiating macro:"
    for m in reversed(getattr(xacro, "macrostack", None) or []):
        try:
            name, file = m.body.getAttribute("name"), m.history[-1][-1]
        except (AttributeError, IndexError, TypeError):
            continue
        out.append(f"{word} {name} ({file or '???'})")
        word = "instantiated from:"
    word = "in file:" if out else "when processing file:"
    for f in reversed(getattr(xacro, "filestack", None) or []):
        out.append(f"{word} {f if f is not None else 'string'}")
        word = "included from:"
    return " ".join(out)


_DECLARED = re.compile(r"<xacro:arg\b[^>]*?\bname\s*=\s*[\"']([^\"']+)")
_USED = re.compile(r"\$\(arg\s+([^\s)]+)\s*\)")


def _arguments(files: list[str], declared_only: bool = False) -> set[str]:
    """The xacro arguments the files declare (``<xacro:arg name=...>``) or use (``$(arg
    name)``): the names xacro_args may give."""
    names: set[str] = set()
    for f in files:
        try:
            text = Path(f).read_text(encoding="utf-8", errors="replace")
        except OSError:
            continue
        names.update(_DECLARED.findall(text))
        if not declared_only:
            names.update(_USED.findall(text))
    return names


__all__ = ["XACRO_SUFFIXES", "expand", "is_xacro", "xacro_args"]
