"""Quality measures beyond the paper's two, one module each (GraspIt's quality/ folder style):

* `linf` (epsilon_linf, volume_linf), `gravity` (gravity_resistance), `task` (task_scale),
  `singular` (min_singular_value, isotropy); `rays` is their shared ray-reach helper;
* `registry`: every name, its unit, inputs, definition and source (the README table);
* `compute`: the requested pure measures of one grasp's wrench groups. The robust measures need
  the engine (grasp_quality.robustness).

All are pure functions of contacts' wrenches, in the wrench units of `wrench_space.quality`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality import validate
from grasp_quality.defaults import MAX_ROBUST_SAMPLES
from grasp_quality.errors import GraspInputError
from grasp_quality.wrench_space.measures.gravity import gravity_resistance
from grasp_quality.wrench_space.measures.linf import linf_quality
from grasp_quality.wrench_space.measures.registry import (
    DEFAULT_MEASURES,
    MEASURES,
    MeasureInfo,
    measure_names,
)
from grasp_quality.wrench_space.measures.singular import isotropy, min_singular_value
from grasp_quality.wrench_space.measures.task import task_scale
from grasp_quality.wrench_space.quality import QualityResult


@dataclass(frozen=True)
class MeasureValue:
    """One computed measure: name (registry), value, unit, and a note (how, or why 0)."""

    name: str
    value: float
    unit: str = ""
    note: str = ""


@dataclass(frozen=True, eq=False)
class MeasureRequest:
    """What a request asks beyond the grasp: measure names (validated, defaults applied),
    gravity direction (3,) unit or None, task wrenches (k, 6) [N, N m] or None, and the robust
    sampling (samples, translation_sigma m, rotation_sigma rad, friction_sigma relative, seed)."""

    names: tuple = DEFAULT_MEASURES
    gravity_direction: np.ndarray | None = None
    task_wrenches: np.ndarray | None = None
    samples: int = 0
    translation_sigma: float = 0.0
    rotation_sigma: float = 0.0
    friction_sigma: float = 0.0
    seed: int = 0

    @property
    def robust(self) -> bool:
        return any(MEASURES[n].kind == "robust" for n in self.names)


def measure_request(
    names: Sequence[str] = (),
    *,
    gravity_direction: ArrayLike | None = None,
    task_wrenches: ArrayLike | None = None,
    samples: int = 0,
    translation_sigma: float = 0.0,
    rotation_sigma: float = 0.0,
    friction_sigma: float = 0.0,
    seed: int = 0,
) -> MeasureRequest:
    """A validated MeasureRequest. A zero / None gravity direction (3 numbers) or an empty task
    set is "not given"; a measure that needs a missing input, samples 0 for a robust measure,
    samples above MAX_ROBUST_SAMPLES or a negative sigma raise GraspInputError naming the
    field."""
    names = measure_names(names)
    g = None
    if gravity_direction is not None:
        v = validate.vector(gravity_direction, 3, "gravity_direction")
        g = validate.direction(v, "gravity_direction") if np.any(v) else None
    t = None
    if task_wrenches is not None and len(task_wrenches):
        t = validate.task_wrenches(task_wrenches)
    n = validate.samples(samples, MAX_ROBUST_SAMPLES)
    sigmas = {
        key: validate.number(v, key, nonnegative=True)
        for key, v in (
            ("translation_sigma", translation_sigma),
            ("rotation_sigma", rotation_sigma),
            ("friction_sigma", friction_sigma),
        )
    }
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise GraspInputError(f"seed: expected an integer >= 0, got {validate.excerpt(seed)}")
    for name in names:
        needs = MEASURES[name].needs
        if "gravity_direction" in needs and g is None:
            raise GraspInputError(f"gravity_direction: measure {name} needs a non-zero direction")
        if "task_wrenches" in needs and t is None:
            raise GraspInputError(f"task_wrenches: measure {name} needs at least one task wrench")
        if "samples" in needs and n == 0:
            raise GraspInputError(f"samples: measure {name} needs samples >= 1")
    return MeasureRequest(names, g, t, n, seed=int(seed), **sigmas)


def compute(
    request: MeasureRequest, groups: np.ndarray | None, l1: QualityResult, max_radius: float
) -> dict[str, MeasureValue]:
    """The requested non-robust measures of one grasp: {name: MeasureValue}.

    groups : (n, g, 6) wrench groups (contact_models.contact_wrench_groups); l1 : the
    QualityResult of all their rows (wrench_space.quality); max_radius : torque scale r, m.
    """
    out = {}
    w = np.asarray(l1.wrenches, dtype=float)

    def put(name, value, note=""):
        out[name] = MeasureValue(name, float(value), MEASURES[name].unit, note)

    linf = None
    for name in request.names:
        kind = MEASURES[name].kind
        if name == "epsilon_l1":
            put(name, l1.epsilon, l1.reason)
        elif name == "volume_l1":
            put(name, l1.volume, l1.reason if l1.volume == 0 else "")
        elif kind == "linf":
            if linf is None:
                linf = linf_quality(
                    groups, volume="volume_linf" in request.names, force_closure=l1.force_closure
                )
            put(name, linf.epsilon if name == "epsilon_linf" else linf.volume, linf.note)
        elif name == "gravity_resistance":
            put(name, gravity_resistance(l1, request.gravity_direction))
        elif name == "task_scale":
            put(name, task_scale(l1, request.task_wrenches, max_radius))
        elif name == "min_singular_value":
            put(name, min_singular_value(w))
        elif name == "isotropy":
            put(name, isotropy(w))
    return out


__all__ = [
    "MEASURES",
    "DEFAULT_MEASURES",
    "MeasureInfo",
    "MeasureValue",
    "MeasureRequest",
    "measure_request",
    "measure_names",
    "compute",
]
