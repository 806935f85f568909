"""Measures of one grasp request, the robust ones included (above the engine in the layering).

`evaluate_measured` is what the service and the topic path call: the nominal `Engine.evaluate`,
then the requested measures (wrench_space.measures.compute), then, when a robust measure is asked
for, `robust_quality`: `samples` perturbed evaluations, each closing the fingers, locating the
contacts and hulling again through the same engine (after Dex-Net, Mahler et al. 2016/2017):

* hand position + N(0, translation_sigma^2) per axis (metres, object frame);
* hand orientation composed with a rotation by the vector N(0, rotation_sigma^2) per axis
  (radians, axis-angle, object frame);
* every friction coefficient times max(0, 1 + friction_sigma * N(0, 1)) (one factor a sample).

The normal draws come from ``numpy.random.default_rng(seed)``, six (and one) per sample in
sample order, whatever the sigmas: a seed gives the same samples, and a sigma of 0 leaves its
part exactly as given (no arithmetic is done on it), so with all sigmas 0 every sample is the
nominal evaluation and the robust epsilons equal the nominal epsilon exactly. A sample in
collision, or not force closure, has epsilon 0.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from grasp_quality.engine import Engine, GraspEvaluation, Status
from grasp_quality.wrench_space.measures import (
    MEASURES,
    MeasureRequest,
    MeasureValue,
    compute,
)

#: The robust measures' percentile.
P05 = 5.0


@dataclass(frozen=True, eq=False)
class RobustResult:
    """epsilons (samples,) and force_closure (samples,) of the perturbed evaluations; mean, p05
    and probability of force closure over them."""

    epsilons: np.ndarray
    force_closure: np.ndarray
    mean: float
    p05: float
    probability: float


@dataclass(frozen=True, eq=False)
class MeasuredEvaluation:
    """The nominal GraspEvaluation and its measures {name: MeasureValue} in request order."""

    evaluation: GraspEvaluation
    measures: dict


def perturbations(samples: int, seed: int) -> np.ndarray:
    """(samples, 7) standard normal draws: 3 translation, 3 rotation, 1 friction per sample."""
    return np.random.default_rng(int(seed)).standard_normal((int(samples), 7))


def perturbed_pose(
    position: ArrayLike,
    quaternion: ArrayLike,
    draw: np.ndarray,
    translation_sigma: float,
    rotation_sigma: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(position, quaternion, friction draw) of one sample; a zero sigma leaves its part as
    given (the same array values)."""
    p = np.asarray(position, dtype=float)
    q = np.asarray(quaternion, dtype=float)
    if translation_sigma > 0:
        p = p + translation_sigma * draw[:3]
    if rotation_sigma > 0:
        turn = Rotation.from_rotvec(rotation_sigma * np.asarray(draw[3:6], dtype=float))
        q = (turn * Rotation.from_quat(q)).as_quat()
    return p, q


def shifted_mean(values: np.ndarray) -> float:
    """Mean as v0 + mean(v - v0): exact when all values are equal (a plain sum can round)."""
    if len(values) == 0:
        return 0.0
    return float(values[0] + np.mean(values - values[0]))


def robust_quality(
    engine: Engine,
    hand: str,
    object_id: str,
    position: ArrayLike,
    quaternion: ArrayLike,
    joints: Mapping[str, float] | None = None,
    *,
    close: bool = True,
    cone_edges: int | None = None,
    contact_model: str | None = None,
    samples: int,
    translation_sigma: float = 0.0,
    rotation_sigma: float = 0.0,
    friction_sigma: float = 0.0,
    seed: int = 0,
) -> RobustResult:
    """`samples` perturbed evaluations of one configuration (module docstring)."""
    draws = perturbations(samples, seed)
    eps = np.zeros(len(draws))
    fc = np.zeros(len(draws), dtype=bool)
    for i, draw in enumerate(draws):
        p, q = perturbed_pose(position, quaternion, draw, translation_sigma, rotation_sigma)
        scale = max(0.0, 1.0 + friction_sigma * float(draw[6])) if friction_sigma > 0 else 1.0
        ev = engine.evaluate(
            hand,
            object_id,
            p,
            q,
            dict(joints or {}),
            close=close,
            cone_edges=cone_edges,
            contact_model=contact_model,
            friction_scale=scale,
        )
        if ev.status == Status.OK and ev.quality.force_closure:
            eps[i], fc[i] = ev.quality.epsilon, True
    return RobustResult(
        epsilons=eps,
        force_closure=fc,
        mean=shifted_mean(eps),
        p05=float(np.percentile(eps, P05)) if len(eps) else 0.0,
        probability=float(np.count_nonzero(fc) / len(fc)) if len(fc) else 0.0,
    )


def evaluate_measured(
    engine: Engine,
    hand: str,
    object_id: str,
    position: ArrayLike,
    quaternion: ArrayLike,
    joints: Mapping[str, float] | None = None,
    *,
    close: bool = True,
    cone_edges: int | None = None,
    contact_model: str | None = None,
    request: MeasureRequest | None = None,
) -> MeasuredEvaluation:
    """The nominal evaluation and the measures of `request` (None: the paper's two). A pose in
    collision has no measures."""
    request = request or MeasureRequest()
    ev = engine.evaluate(
        hand,
        object_id,
        position,
        quaternion,
        dict(joints or {}),
        close=close,
        cone_edges=cone_edges,
        contact_model=contact_model,
    )
    if ev.status != Status.OK:
        return MeasuredEvaluation(ev, {})
    values = compute(request, ev.wrench_groups, ev.quality, ev.max_radius)
    if request.robust:
        r = robust_quality(
            engine,
            hand,
            object_id,
            position,
            quaternion,
            joints,
            close=close,
            cone_edges=cone_edges,
            contact_model=contact_model,
            samples=request.samples,
            translation_sigma=request.translation_sigma,
            rotation_sigma=request.rotation_sigma,
            friction_sigma=request.friction_sigma,
            seed=request.seed,
        )
        note = (
            f"{request.samples} samples, seed {request.seed}, sigmas {request.translation_sigma:g}"
            f" m, {request.rotation_sigma:g} rad, {request.friction_sigma:g} (friction)"
        )
        for name, value in (
            ("robust_epsilon_mean", r.mean),
            ("robust_epsilon_p05", r.p05),
            ("force_closure_probability", r.probability),
        ):
            values[name] = MeasureValue(name, value, MEASURES[name].unit, note)
    return MeasuredEvaluation(ev, {n: values[n] for n in request.names})


__all__ = [
    "RobustResult",
    "MeasuredEvaluation",
    "robust_quality",
    "evaluate_measured",
    "perturbations",
    "perturbed_pose",
    "shifted_mean",
]
