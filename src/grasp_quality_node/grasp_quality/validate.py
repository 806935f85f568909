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
    MAX_CONE_EDGES,
    MAX_EVALUATIONS,
    MIN_CONE_EDGES,
    OBJECTIVES,
    QUALITY_METHODS,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.status import ContactModel, SearchStrategy

#: The one id rule for hands, objects and model files (whole string: no trailing newline).
ID_PATTERN = re.compile(r"[A-Za-z0-9_-]+")


def is_number(value: object) -> bool:
    """True for an int or float that is not a bool (numpy scalars included)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def number(value: object, name: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """`value` as a finite float (a real number, not a bool); with `positive` > 0, with
    `nonnegative` >= 0. GraspInputError naming `name` otherwise."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if not is_number(value):
        raise GraspInputError(f"{name}: {value!r} is not a number")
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


def vector(value: ArrayLike, n: int, name: str) -> np.ndarray:
    """`value` as an (n,) finite float array; GraspInputError naming `name` otherwise."""
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise GraspInputError(f"{name} must be {n} numbers, got {value!r}") from e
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
        raise GraspInputError(f"cone_edges: expected an integer >= {MIN_CONE_EDGES}, got {edges!r}")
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
        raise GraspInputError(f"{name}: {value!r} must be a positive number of metres")
    return float(value)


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
        raise GraspInputError(f"{where}: mu must be a number, got {value!r}")
    mu = float(value)
    if not math.isfinite(mu) or mu < 0:
        raise GraspInputError(f"{where}: mu must be finite and >= 0, got {value!r}")
    return mu


def radius(max_radius: object) -> float:
    """A torque scale r: a positive finite float."""
    r = as_finite_array("max_radius", max_radius, ())
    if r.ndim != 0 or not r > 0:
        raise GraspInputError(f"max_radius: expected a positive scalar, got {max_radius!r}")
    return float(r)


def model_id(kind: str, value: object) -> str:
    """`value` if it is an id (ID_PATTERN, whole string); GraspInputError naming `kind`."""
    if not isinstance(value, str) or not ID_PATTERN.fullmatch(value):
        raise GraspInputError(f"invalid {kind} id {value!r}: ids match {ID_PATTERN.pattern}")
    return value


# ---- measures beyond the paper -----------------------------------------------------------------


def contact_model(value: object) -> str:
    """'hard' or 'soft' ('' means the default, 'hard'); GraspInputError naming contact_model."""
    if value in ("", None):
        return DEFAULT_CONTACT_MODEL
    if not isinstance(value, str) or value not in {str(m) for m in ContactModel}:
        raise GraspInputError(
            f"contact_model: {value!r} is not one of {', '.join(str(m) for m in ContactModel)}"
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
        raise GraspInputError(f"{name}: expected an integer >= 0, got {value!r}")
    if value > cap:
        raise GraspInputError(f"{name}: {value} is more than the cap {cap}")
    return int(value)


def strategy(value: object) -> SearchStrategy:
    """A search strategy's name: 'grid' or 'optimize'."""
    try:
        return SearchStrategy(str(value))
    except ValueError:
        raise GraspInputError(
            f"strategy {value!r} must be one of {', '.join(s.value for s in SearchStrategy)}"
        ) from None


def evaluations(value: object) -> int:
    """An optimiser's budget: an integer from 1 to MAX_EVALUATIONS."""
    if (
        isinstance(value, (bool, np.bool_))
        or not isinstance(value, (int, np.integer))
        or not 1 <= value <= MAX_EVALUATIONS
    ):
        raise GraspInputError(
            f"evaluations: {value!r} must be an integer from 1 to {MAX_EVALUATIONS}"
        )
    return int(value)


def seed(value: object) -> int:
    """An optimiser's seed: an integer >= 0."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise GraspInputError(f"seed: {value!r} must be an integer >= 0")
    return int(value)


def objective(value: object, measures: Sequence[str] = ()) -> str:
    """The measure a search maximises: one of OBJECTIVES (fields of the answer) or of
    `measures` (the measure registry's names, passed by the caller: this module sits below the
    wrench space)."""
    if value not in OBJECTIVES and value not in measures:
        known = ", ".join((*OBJECTIVES, *measures))
        raise GraspInputError(f"objective: {value!r} must be one of {known}")
    return str(value)


def rgb(value: object, where: str) -> tuple[float, float, float]:
    """A colour: three numbers in [0, 1] (red, green, blue)."""
    if not isinstance(value, (list, tuple)) or len(value) != 3 or not all(map(is_number, value)):
        raise GraspInputError(f"{where}: a colour must be [r, g, b], got {value!r}")
    if not all(0.0 <= float(c) <= 1.0 for c in value):
        raise GraspInputError(f"{where}: colour components must be in [0, 1], got {value!r}")
    return (float(value[0]), float(value[1]), float(value[2]))
