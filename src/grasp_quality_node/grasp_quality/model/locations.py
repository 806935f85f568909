"""Where the installed models are: model roots, the files of a hand or object id, the friction
table, and the confinement of model files to their root.

A model root holds

    <root>/hands/<id>/grasp_profile.yaml   a hand's grasp profile (see hand.py)
    <root>/hands/<id>/<id>.urdf            its URDF (or <id>.urdf.xacro, expanded at load:
                                           xacro_files), unless the profile's `urdf:` names
                                           one (relative to the profile; a vendor's package
                                           kept as shipped, inside the root)
    <root>/objects/<id>/<id>.yaml          an object (mesh file beside it, see objects.py)

Roots, searched in this order (the first root holding an id wins, so a user's model overrides a
shipped one of the same id):

1. each directory of the environment variable GRASP_QUALITY_MODEL_PATH (separated by
   os.pathsep, like PATH): how users add their own hands and objects without code;
2. share/hand_description of every prefix in AMENT_PREFIX_PATH (the installed package);
3. the source tree, <repo>/src/hand_description (found relative to this file), so the core works
   and its tests run before a build.

Ids match ^[A-Za-z0-9_-]+$, have at most MAX_ID_LENGTH (128) characters and must be one of the
listed ids; an id is never joined to a path before that check (validate.is_model_id), so no
request can make this module read an arbitrary file, nor fail on a file name too long.

Model files are confined to their model root: a mesh a URDF or object YAML names (relative,
absolute, file:// or package://) must resolve, symlinks followed, to a file inside the model root
holding that URDF or YAML (`confined`); a model file outside every root is confined to its own
directory. Set GRASP_QUALITY_ALLOW_EXTERNAL_MESHES=1 to lift this (e.g. meshes shared with
another package).

The friction table: GRASP_QUALITY_MATERIALS (a file), else
share/grasp_quality_node/config/materials.yaml in AMENT_PREFIX_PATH, else
<repo>/config/materials.yaml.
"""

from __future__ import annotations

import os
import stat
from functools import lru_cache
from pathlib import Path

from grasp_quality.errors import GraspInputError
from grasp_quality.validate import excerpt, id_problem, is_model_id

MODEL_PATH_ENV = "GRASP_QUALITY_MODEL_PATH"
#: "1" (or "true", "yes"): model files may name meshes outside their model root (`confined`).
EXTERNAL_MESHES_ENV = "GRASP_QUALITY_ALLOW_EXTERNAL_MESHES"
MATERIALS_ENV = "GRASP_QUALITY_MATERIALS"
PROFILE_NAME = "grasp_profile.yaml"

_HERE = Path(__file__).resolve()
#: <repo>/src/hand_description when running from the source tree (may not exist when installed)
SOURCE_MODEL_ROOT = _HERE.parents[3] / "hand_description"
#: <repo>/config/materials.yaml when running from the source tree
SOURCE_MATERIALS = _HERE.parents[4] / "config" / "materials.yaml"


def _env_strings(name: str) -> list[str]:
    return [p for p in os.environ.get(name, "").split(os.pathsep) if p.strip()]


def _env_dirs(name: str) -> list[Path]:
    return [Path(p) for p in _env_strings(name)]


def model_roots() -> tuple[Path, ...]:
    """The existing model roots, in search order (duplicates removed)."""
    # strings until a root is kept, one stat per candidate (symlinks followed): a directory is
    # the same root by its device and inode. Every model lookup asks (each evaluation), so no
    # realpath walk of every component and no Path per candidate.
    candidates = _env_strings(MODEL_PATH_ENV)
    candidates += [
        os.path.join(prefix, "share", "hand_description")
        for prefix in _env_strings("AMENT_PREFIX_PATH")
    ]
    candidates.append(str(SOURCE_MODEL_ROOT))
    roots, seen = [], set()
    for c in candidates:
        try:
            st = os.stat(c)
        except (OSError, ValueError):
            continue
        key = (st.st_dev, st.st_ino)
        if key in seen or not stat.S_ISDIR(st.st_mode):
            continue
        seen.add(key)
        roots.append(Path(c))
    return tuple(roots)


def _hand_files(root: Path, hid: str) -> tuple[Path, Path] | None:
    urdf, profile, _ = _hand_urdf(root / "hands" / hid, hid)
    return (urdf, profile) if urdf is not None and urdf.is_file() else None


def _hand_urdf(d: Path, hid: str) -> tuple[Path | None, Path, object]:
    """(the URDF of hand directory `d`, its profile, the profile's `urdf:` value as written or
    None): the URDF is that value (relative to the profile's directory) when it names a file,
    else `<id>.urdf` beside the profile (`<id>.urdf.xacro` when only that exists); None without
    a profile."""
    profile = d / PROFILE_NAME
    try:
        st = os.stat(profile)
    except OSError:
        return None, profile, None
    if not stat.S_ISREG(st.st_mode):
        return None, profile, None
    named = _profile_urdf(str(profile), st.st_mtime_ns, st.st_size)
    if good_urdf_value(named):
        return d / named, profile, named
    urdf = d / f"{hid}.urdf"
    if not urdf.is_file() and (d / f"{hid}.urdf.xacro").is_file():
        urdf = d / f"{hid}.urdf.xacro"  # expanded at load (xacro_files)
    return urdf, profile, named


def good_urdf_value(value: object) -> bool:
    """A profile `urdf:` value that names a file: a non-empty path relative to the profile."""
    return isinstance(value, str) and bool(value) and not os.path.isabs(value)


@lru_cache(maxsize=256)
def _profile_urdf(profile: str, _mtime_ns: int, _size: int) -> object:
    """The profile's `urdf:` value as written (None without one), read once per version of the
    file (every evaluation locates its hand). A bad value is named by `hand_urdf_problem` and
    the profile's own reader."""
    import yaml  # local: yaml only when asked

    from grasp_quality.model.yaml_files import load_yaml

    try:
        value = load_yaml(profile)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):  # the profile's reader names it
        return None
    return value.get("urdf") if isinstance(value, dict) else None


def hand_urdf_problem(root: Path, hid: str) -> str | None:
    """Why the directory hands/`hid` of `root` is no hand, or None (none there, or a hand)."""
    d = root / "hands" / hid
    if not d.is_dir():
        return None
    urdf, profile, named = _hand_urdf(d, hid)
    if urdf is None:
        return f"{d} has no {PROFILE_NAME}"
    if named is not None and not good_urdf_value(named):
        return (
            f"{profile}: urdf: {excerpt(named)} is not a path relative to the profile's directory"
        )
    if urdf.is_file():
        return None
    found = sorted(p.name for p in [*d.glob("*.urdf"), *d.glob("*.xacro")])
    name = f"{hid}.urdf" + (
        f", or {hid}.urdf.xacro for a xacro file,"
        if any(f.endswith(".xacro") for f in found)
        else ""
    )
    hint = f" (here: {', '.join(found)}: name it {name} or set `urdf:` in the profile)"
    return f"{d}: its URDF {urdf} does not exist{hint if found and named is None else ''}"


def _object_file(root: Path, oid: str) -> Path | None:
    f = root / "objects" / oid / f"{oid}.yaml"
    return f if f.is_file() else None


def _scan(kind: str) -> dict[str, Path]:
    """id -> the root that provides it (first root wins)."""
    found: dict[str, Path] = {}
    for root in model_roots():
        base = root / kind
        if not base.is_dir():
            continue
        for d in sorted(base.iterdir()):
            name = d.name
            if name in found or not is_model_id(name) or not d.is_dir():
                continue
            ok = _hand_files(root, name) if kind == "hands" else _object_file(root, name)
            if ok:
                found[name] = root
    return found


def hand_ids() -> tuple[str, ...]:
    """Ids of the installed hands, sorted."""
    return tuple(sorted(_scan("hands")))


def object_ids() -> tuple[str, ...]:
    """Ids of the installed objects, sorted."""
    return tuple(sorted(_scan("objects")))


def unknown_id_text(kind: str, model_id: str) -> str:
    """The start of the error for an unknown `kind` ('hand' or 'object') id: "unknown object
    id 'teapot'" (the search matches the servers' answers against it)."""
    return f"unknown {kind} id {excerpt(model_id)}"


def _check_id(kind: str, model_id, known: dict[str, Path]) -> Path:
    names = ", ".join(sorted(known)) or "(none)"
    if not is_model_id(model_id):
        raise GraspInputError(f"{id_problem(kind, model_id)}; known {kind}s: {names}")
    if model_id not in known:
        roots = os.pathsep.join(str(r) for r in model_roots())
        why = ""
        if kind == "hand":
            problems = [hand_urdf_problem(r, model_id) for r in model_roots()]
            why = "".join(f"; {p}" for p in problems if p)
        raise GraspInputError(
            f"{unknown_id_text(kind, model_id)}; known {kind}s: {names} "
            f"(searched {roots}; add roots with {MODEL_PATH_ENV}){why}"
        )
    return known[model_id]


def _find(kind: str, model_id):
    """The files of a listed id (first root wins), or GraspInputError listing the known ids.
    The id is checked (validate.is_model_id: length, then ID_PATTERN) before it is joined to
    any path."""
    if is_model_id(model_id):
        for root in model_roots():
            files = _hand_files(root, model_id) if kind == "hand" else _object_file(root, model_id)
            if files:
                return files
    _check_id(kind, model_id, _scan(kind + "s"))  # raises: invalid or unknown id
    raise AssertionError("unreachable")


def hand_paths(hand_id: str) -> tuple[Path, Path]:
    """(urdf, grasp profile) of the hand `hand_id`; GraspInputError for an unknown id, or for
    a URDF the profile names outside the model root (`confined`)."""
    urdf, profile = _find("hand", hand_id)
    if urdf.parent != profile.parent or urdf.name != f"{hand_id}.urdf":  # the profile's urdf:
        confined(urdf, profile, f"{profile}: urdf")
    return urdf, profile


def object_path(object_id: str) -> Path:
    """The YAML of the object `object_id`; GraspInputError for an unknown id."""
    return _find("object", object_id)


def external_meshes_allowed() -> bool:
    """True when GRASP_QUALITY_ALLOW_EXTERNAL_MESHES lifts the confinement of model files."""
    return os.environ.get(EXTERNAL_MESHES_ENV, "").strip().lower() in ("1", "true", "yes", "on")


def model_root_of(model_file: Path) -> Path:
    """The model root holding `model_file` (resolved; the first in search order), or, for a
    file outside every root, the file's own directory."""
    f = Path(model_file).resolve()
    for root in model_roots():
        r = root.resolve()
        if f.is_relative_to(r):
            return r
    return f.parent


def confined(
    path: str | os.PathLike,
    model_file: str | os.PathLike,
    where: str,
    root: str | os.PathLike | None = None,
) -> Path:
    """`path` (a file a model file names, already resolved from its URI or relative form) if
    it lies inside `root`, symlinks followed; else GraspInputError naming `where`. `root`
    None: the model root of `model_file` (`model_root_of`). A package:// URI passes the
    package's own directory as `root`: a package found on ROS_PACKAGE_PATH or in an install is
    a place the user chose, but its `..` cannot leave it.
    GRASP_QUALITY_ALLOW_EXTERNAL_MESHES=1 accepts any path."""
    path = Path(path)
    if external_meshes_allowed():
        return path
    root = model_root_of(model_file) if root is None else Path(root).resolve()
    try:
        real = path.resolve()
    except (OSError, RuntimeError) as exc:  # a symlink loop
        raise GraspInputError(f"{where}: cannot resolve {excerpt(str(path))}: {exc}") from None
    if not real.is_relative_to(root):
        missing = "" if real.exists() else " and does not exist (a path of the exporting machine?)"
        raise GraspInputError(
            f"{where}: {excerpt(str(path))} is outside the model root {root}{missing} (model "
            f"files may name only files inside their root; set {EXTERNAL_MESHES_ENV}=1 to "
            "allow others)"
        )
    return path


def materials_path() -> Path:
    """The friction table file in use (see the module docstring)."""
    env = os.environ.get(MATERIALS_ENV, "").strip()
    if env:
        p = Path(env)
        if not p.is_file():
            raise GraspInputError(f"{MATERIALS_ENV}={env}: no such file")
        return p
    for prefix in _env_dirs("AMENT_PREFIX_PATH"):
        p = prefix / "share" / "grasp_quality_node" / "config" / "materials.yaml"
        if p.is_file():
            return p
    if SOURCE_MATERIALS.is_file():
        return SOURCE_MATERIALS
    raise GraspInputError(
        f"no friction table found: set {MATERIALS_ENV}, install "
        f"grasp_quality_node, or run from the source tree"
    )
