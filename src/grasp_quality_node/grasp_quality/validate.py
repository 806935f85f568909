"""The input validators of the suite: each turns a value into its checked form or raises a
`GraspInputError` whose message names the field. The core, the nodes and the tools use these;
none writes its own.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality.defaults import (
    DEFAULT_CONTACT_MODEL,
    EXCERPT_LENGTH,
    MAX_CONE_EDGES,
    MAX_EVALUATIONS,
    MAX_FRAME_ID_LENGTH,
    MAX_ID_LENGTH,
    MAX_JOINT_NAME_LENGTH,
    MAX_JOINTS,
    MAX_POSITION,
    MAX_REGION_VERTICES,
    MAX_SMOOTH_ANGLE,
    MIN_CONE_EDGES,
    MIN_REGION_VERTICES,
    OBJECTIVES,
    QUALITY_METHODS,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.status import ContactModel, SearchStrategy

#: The one id rule for hands, objects and model files (whole string: no trailing newline).
ID_PATTERN = re.compile(r"[A-Za-z0-9_-]+")


def excerpt(value: object, limit: int = EXCERPT_LENGTH) -> str:
    """`value` quoted for a message, at most about `limit` characters: the repr of a short
    value; of a long string its first `limit` characters and "... (N characters)"; of a long
    list, tuple or mapping its first items and "... (N items)". The cost is bounded by `limit`,
    not by the size of `value` (a 1M-name list or a 10 MB string costs no more than a short one):
    every message that quotes user input goes through this."""
    limit = max(int(limit), 8)
    if isinstance(value, (str, bytes)):
        if len(value) <= limit:
            return repr(value)
        return f"{value[:limit]!r}... ({len(value)} characters)"
    if isinstance(value, (list, tuple, dict)) or (
        hasattr(value, "__len__") and hasattr(value, "__getitem__") and not hasattr(value, "shape")
    ):
        try:
            n = len(value)
        except TypeError:
            n = None
        if n is not None:
            items = value.items() if isinstance(value, dict) else value
            open_, close = ("{", "}") if isinstance(value, dict) else ("[", "]")
            parts, used = [], 0
            for k, item in enumerate(items):
                if k >= limit:
                    break
                text = (
                    f"{excerpt(item[0], limit)}: {excerpt(item[1], limit)}"
                    if isinstance(value, dict)
                    else excerpt(item, limit)
                )
                if used + len(text) > limit and parts:
                    break
                parts.append(text)
                used += len(text) + 2
            if len(parts) == n:
                return open_ + ", ".join(parts) + close
            return f"{open_}{', '.join(parts)}, ...{close} ({n} items)"
    if isinstance(value, np.ndarray):
        with np.printoptions(threshold=8, edgeitems=3):
            text = repr(value)
    else:
        text = repr(value)
    return text if len(text) <= 2 * limit else f"{text[: 2 * limit]}... ({len(text)} characters)"


def clamp(text: str, limit: int) -> str:
    """`text` if at most `limit` characters, else its start and "... (N characters)"."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text)} characters)"


def is_number(value: object) -> bool:
    """True for an int or float that is not a bool (numpy scalars included)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def number(value: object, name: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """`value` as a finite float (a real number, not a bool); with `positive` > 0, with
    `nonnegative` >= 0. GraspInputError naming `name` otherwise."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if not is_number(value):
        raise GraspInputError(f"{name}: {excerpt(value)} is not a number")
    v = float(value)
    if not math.isfinite(v):
        raise GraspInputError(f"{name}: {v} is not finite")
    if positive and not v > 0:
        raise GraspInputError(f"{name}: {v!r} must be positive")
    if nonnegative and not v >= 0:
        raise GraspInputError(f"{name}: {v!r} must be >= 0")
    return v


def as_finite_array(name: str, value: ArrayLike, shape: tuple[int | None, ...]) -> np.ndarray:
    """``value`` as a float array of ``shape`` (None = any length; ``()`` also accepts 1-D).

    Empty input of any shape becomes the empty array of ``shape`` with length 0. Raises
    :class:`GraspInputError` naming ``name`` for non-numeric, mis-shaped, NaN or infinite input.
    """
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GraspInputError(f"{name}: not a numeric array ({exc})") from None
    if shape == ():
        if a.ndim > 1:
            raise GraspInputError(f"{name}: expected a scalar or 1-D array, got shape {a.shape}")
    elif a.size == 0 and shape[0] is None and a.ndim != len(shape):
        a = a.reshape((0,) + tuple(s or 0 for s in shape[1:]))
    elif a.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, a.shape)):
        want = (
            "("
            + ", ".join("k" if s is None else str(s) for s in shape)
            + ("," if len(shape) == 1 else "")
            + ")"
        )
        raise GraspInputError(f"{name}: expected shape {want}, got {a.shape}")
    if not np.isfinite(a).all():
        raise GraspInputError(f"{name}: contains NaN or infinite values")
    return a


def finite_vertices(vertices: np.ndarray, where: str) -> None:
    """GraspInputError starting with `where` when a mesh's vertices (n, 3) hold NaN or infinite
    coordinates (trimesh's processing would silently drop their triangles and open the mesh)."""
    bad = int(np.count_nonzero(~np.all(np.isfinite(vertices), axis=1)))
    if bad:
        raise GraspInputError(f"{where}: {bad} vertices with NaN or infinite coordinates")


def vector(value: ArrayLike, n: int, name: str) -> np.ndarray:
    """`value` as an (n,) finite float array; GraspInputError naming `name` otherwise."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise GraspInputError(f"{name} must be {n} numbers, got {excerpt(value)}") from e
    if v.shape != (n,):
        raise GraspInputError(f"{name} must be {n} numbers, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise GraspInputError(f"{name} {v.tolist()} has NaN or infinite components")
    return v


def cone_edges(edges: object, *, capped: bool = False) -> int:
    """Sides of a friction pyramid: an int >= MIN_CONE_EDGES (and <= MAX_CONE_EDGES when
    `capped`, as every engine request is)."""
    if (
        isinstance(edges, bool)
        or not isinstance(edges, (int, np.integer))
        or edges < MIN_CONE_EDGES
    ):
        raise GraspInputError(
            f"cone_edges: expected an integer >= {MIN_CONE_EDGES}, got {excerpt(edges)}"
        )
    if capped and edges > MAX_CONE_EDGES:
        raise GraspInputError(
            f"cone_edges: {edges} is more than {MAX_CONE_EDGES} (the hull's "
            f"cost grows steeply with the sides; 0 means the default)"
        )
    return int(edges)


def quality_method(method: object, name: str = "method") -> str:
    """One of QUALITY_METHODS ("fast" or "exact")."""
    if not isinstance(method, str) or method not in QUALITY_METHODS:
        raise GraspInputError(f"{name}: expected one of {QUALITY_METHODS}, got {method!r}")
    return method


def tolerance(value: object, name: str = "contact tolerance") -> float:
    """A contact tolerance: a positive finite number of metres."""
    if not (is_number(value) and math.isfinite(value) and value > 0):
        raise GraspInputError(f"{name}: {excerpt(value)} must be a positive number of metres")
    return float(value)


def smooth_angle(value: object, name: str = "smooth_angle") -> float:
    """A contact-region smooth angle: radians in [0, MAX_SMOOTH_ANGLE] (0: regions off)."""
    if not (is_number(value) and math.isfinite(value) and 0 <= value <= MAX_SMOOTH_ANGLE):
        raise GraspInputError(
            f"{name}: {value!r} must be a number of radians in [0, {MAX_SMOOTH_ANGLE:.4g}]"
        )
    return float(value)


def region_vertices(value: object, name: str = "max_region_vertices") -> int:
    """Most vertices of a curved contact region: an int in [MIN_REGION_VERTICES, 64]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise GraspInputError(f"{name}: {value!r} must be an integer")
    if not MIN_REGION_VERTICES <= int(value) <= 8 * MAX_REGION_VERTICES:
        raise GraspInputError(
            f"{name}: {value} must be in [{MIN_REGION_VERTICES}, {8 * MAX_REGION_VERTICES}]"
        )
    return int(value)


def friction(mu: ArrayLike, count: int, name: str = "mu") -> np.ndarray:
    """``mu`` (scalar or (count,)) as a validated (count,) float array of coefficients >= 0."""
    mu = as_finite_array(name, mu, ())
    if mu.ndim == 0:
        mu = np.full(count, float(mu))
    elif mu.shape != (count,):
        raise GraspInputError(f"{name}: expected a scalar or shape ({count},), got {mu.shape}")
    if (mu < 0).any():
        raise GraspInputError(f"{name}: friction coefficients must be >= 0, got min {mu.min()}")
    return mu


def coefficient(value: object, where: str) -> float:
    """One friction coefficient: a finite number >= 0."""
    if not is_number(value):
        raise GraspInputError(f"{where}: mu must be a number, got {excerpt(value)}")
    mu = float(value)
    if not math.isfinite(mu) or mu < 0:
        raise GraspInputError(f"{where}: mu must be finite and >= 0, got {excerpt(value)}")
    return mu


def radius(max_radius: object) -> float:
    """A torque scale r: a positive finite float."""
    r = as_finite_array("max_radius", max_radius, ())
    if r.ndim != 0 or not r > 0:
        raise GraspInputError(f"max_radius: expected a positive scalar, got {excerpt(max_radius)}")
    return float(r)


def is_model_id(value: object) -> bool:
    """True for a string of at most MAX_ID_LENGTH characters matching ID_PATTERN (checked in
    that order: a long string is never matched)."""
    return (
        isinstance(value, str) and len(value) <= MAX_ID_LENGTH and bool(ID_PATTERN.fullmatch(value))
    )


def id_problem(kind: str, value: object) -> str:
    """Why `value` is not an id (for a message naming `kind`), quoting at most an excerpt."""
    if isinstance(value, str) and len(value) > MAX_ID_LENGTH:
        return (
            f"invalid {kind} id {excerpt(value, 40)}: {len(value)} characters, ids have at most "
            f"{MAX_ID_LENGTH}"
        )
    return f"invalid {kind} id {excerpt(value)}: ids match {ID_PATTERN.pattern}"


def model_id(kind: str, value: object) -> str:
    """`value` if it is an id (`is_model_id`); GraspInputError naming `kind` otherwise."""
    if not is_model_id(value):
        raise GraspInputError(id_problem(kind, value))
    return value


def frame_id(value: object, name: str = "frame_id", *, allow_empty: bool = False) -> str:
    """A ROS frame id: a string of 1 to MAX_FRAME_ID_LENGTH characters (0 with `allow_empty`);
    GraspInputError naming `name` otherwise."""
    if not isinstance(value, str):
        raise GraspInputError(f"{name}: {excerpt(value)} is not a string")
    if not value and not allow_empty:
        raise GraspInputError(f"{name}: empty (a frame id is needed: RViz drops unframed output)")
    if len(value) > MAX_FRAME_ID_LENGTH:
        raise GraspInputError(
            f"{name}: {excerpt(value, 40)} is {len(value)} characters, at most "
            f"{MAX_FRAME_ID_LENGTH}"
        )
    return value


def joint_counts(names_count: int, positions_count: int, name: str = "joints") -> None:
    """Check the sizes of parallel joint lists before anything is built from them: at most
    MAX_JOINTS names and positions, and as many of each. GraspInputError naming `name`."""
    for part, n in (("name", names_count), ("position", positions_count)):
        if n > MAX_JOINTS:
            raise GraspInputError(
                f"{name}.{part}: {n} entries, at most {MAX_JOINTS} joints are accepted"
            )
    if names_count != positions_count:
        raise GraspInputError(
            f"{name}: {names_count} names but {positions_count} positions: {name}.name and "
            f"{name}.position must have the same length"
        )


def joint_name(value: object, name: str = "joint name") -> str:
    """A joint name: a non-empty string of at most MAX_JOINT_NAME_LENGTH characters."""
    if not isinstance(value, str) or not value:
        raise GraspInputError(f"{name} {excerpt(value)} must be a non-empty string")
    if len(value) > MAX_JOINT_NAME_LENGTH:
        raise GraspInputError(
            f"{name} {excerpt(value, 40)} is {len(value)} characters, at most "
            f"{MAX_JOINT_NAME_LENGTH}"
        )
    return value


def position(value: ArrayLike, name: str = "position") -> np.ndarray:
    """A hand base position: (3,) finite metres, each |coordinate| <= MAX_POSITION."""
    v = vector(value, 3, name)
    far = float(np.max(np.abs(v)))
    if far > MAX_POSITION:
        raise GraspInputError(
            f"{name} {excerpt(v.tolist())}: a coordinate of {far:.6g} m is beyond "
            f"{MAX_POSITION:g} m from the object frame's origin (positions are in metres)"
        )
    return v


# ---- measures beyond the paper -----------------------------------------------------------------


def contact_model(value: object) -> str:
    """'hard' or 'soft' ('' means the default, 'hard'); GraspInputError naming contact_model."""
    if value in ("", None):
        return DEFAULT_CONTACT_MODEL
    if not isinstance(value, str) or value not in {str(m) for m in ContactModel}:
        raise GraspInputError(
            f"contact_model: {excerpt(value)} is not one of "
            f"{', '.join(str(m) for m in ContactModel)}"
        )
    return str(value)


def direction(value: ArrayLike, name: str) -> np.ndarray:
    """A non-zero finite 3-vector, returned as a unit vector; GraspInputError naming `name`."""
    v = vector(value, 3, name)
    length = float(np.linalg.norm(v))
    if not length > 0:
        raise GraspInputError(f"{name}: the zero vector is not a direction")
    return v / length


def task_wrenches(value: ArrayLike, name: str = "task_wrenches") -> np.ndarray:
    """(k, 6) finite task wrenches [force N, torque N m], k >= 1, none zero."""
    w = as_finite_array(name, value, (None, 6))
    if len(w) == 0:
        raise GraspInputError(f"{name}: no task wrenches given")
    zero = ~np.any(w != 0, axis=1)
    if zero.any():
        raise GraspInputError(f"{name}[{int(np.argmax(zero))}]: a zero wrench is not a task")
    return w


def samples(value: object, cap: int, name: str = "samples") -> int:
    """A sample count: an integer in 0..cap."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise GraspInputError(f"{name}: expected an integer >= 0, got {excerpt(value)}")
    if value > cap:
        raise GraspInputError(f"{name}: {value} is more than the cap {cap}")
    return int(value)


def strategy(value: object) -> SearchStrategy:
    """A search strategy's name: 'grid' or 'optimize'."""
    try:
        return SearchStrategy(str(value))
    except ValueError:
        raise GraspInputError(
            f"strategy {excerpt(value)} must be one of {', '.join(s.value for s in SearchStrategy)}"
        ) from None


def evaluations(value: object) -> int:
    """An optimiser's budget: an integer from 1 to MAX_EVALUATIONS."""
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or not 1 <= value <= MAX_EVALUATIONS
    ):
        raise GraspInputError(
            f"evaluations: {excerpt(value)} must be an integer from 1 to {MAX_EVALUATIONS}"
        )
    return int(value)


def seed(value: object) -> int:
    """An optimiser's seed: an integer >= 0."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise GraspInputError(f"seed: {excerpt(value)} must be an integer >= 0")
    return int(value)


def objective(value: object, measures: Sequence[str] = ()) -> str:
    """The measure a search maximises: one of OBJECTIVES (fields of the answer) or of
    `measures` (the measure registry's names, passed by the caller: this module sits below the
    wrench space)."""
    if value not in OBJECTIVES and value not in measures:
        known = ", ".join((*OBJECTIVES, *measures))
        raise GraspInputError(f"objective: {excerpt(value)} must be one of {known}")
    return str(value)


def rgb(value: object, where: str) -> tuple[float, float, float]:
    """A colour: three numbers in [0, 1] (red, green, blue)."""
    if not isinstance(value, (list, tuple)) or len(value) != 3 or not all(map(is_number, value)):
        raise GraspInputError(f"{where}: a colour must be [r, g, b], got {excerpt(value)}")
    if not all(0.0 <= float(c) <= 1.0 for c in value):
        raise GraspInputError(f"{where}: colour components must be in [0, 1], got {excerpt(value)}")
    return (float(value[0]), float(value[1]), float(value[2]))
