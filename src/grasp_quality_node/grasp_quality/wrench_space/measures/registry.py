"""The names of every quality measure, in one place: what each needs, its unit and source.

`MEASURES` maps a name (EvaluateGrasp.measures) to a `MeasureInfo`. Pure measures of one wrench
set are computed by `wrench_space.measures.compute`; the robust ones (kind 'robust') need the
engine and are computed by `grasp_quality.robustness`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from grasp_quality.errors import GraspInputError
from grasp_quality.validate import excerpt


@dataclass(frozen=True)
class MeasureInfo:
    """name; unit (text); needs: request inputs it requires ('gravity_direction',
    'task_wrenches', 'samples'); kind: 'l1', 'linf', 'ray', 'matrix' or 'robust'; definition
    and source (README table)."""

    name: str
    unit: str
    needs: tuple
    kind: str
    definition: str
    source: str


_WRENCH = "N per N of total normal force (torque / r)"
MEASURES = {
    m.name: m
    for m in (
        MeasureInfo(
            "epsilon_l1",
            _WRENCH,
            (),
            "l1",
            "radius of the largest origin-centred ball in the L1 wrench space (sum of normal "
            "forces <= 1); 0 unless force closure",
            "Ferrari & Canny 1992; Miller & Allen 1999 (the paper's epsilon)",
        ),
        MeasureInfo(
            "volume_l1",
            "(wrench units)^6",
            (),
            "l1",
            "6-D volume of the L1 wrench space (hull of the edge wrenches)",
            "Miller & Allen 1999 (the paper's volume)",
        ),
        MeasureInfo(
            "epsilon_linf",
            _WRENCH.replace("total", "each contact's"),
            (),
            "linf",
            "epsilon of the L-infinity wrench space: Minkowski sum of the contacts' cones "
            "conv(0, edges), every contact's normal force <= 1",
            "Ferrari & Canny 1992; GraspIt (Miller & Allen 2004) L-infinity quality",
        ),
        MeasureInfo(
            "volume_linf",
            "(wrench units)^6",
            (),
            "linf",
            "6-D volume of the L-infinity wrench space (exact when small, else estimated)",
            "GraspIt volume quality over the L-infinity space",
        ),
        MeasureInfo(
            "gravity_resistance",
            "N per N of total normal force",
            ("gravity_direction",),
            "ray",
            "largest k with the force -k g/|g| at zero torque about the centre of gravity in "
            "the L1 space (sum of normal forces <= 1); 0 when it cannot",
            "GraspIt gravity option; the paper's figure-3 discussion",
        ),
        MeasureInfo(
            "task_scale",
            "per N of total normal force (times the task wrenches)",
            ("task_wrenches",),
            "ray",
            "largest s with s times every task wrench [f, tau / r] in the L1 space",
            "task-oriented quality (Li & Sastry 1988; Borst et al. 2004)",
        ),
        MeasureInfo(
            "robust_epsilon_mean",
            _WRENCH,
            ("samples",),
            "robust",
            "mean epsilon_l1 over perturbed evaluations (pose and friction), 0 for a sample "
            "not force closure or in collision",
            "Dex-Net robust epsilon (Mahler et al. 2016, 2017)",
        ),
        MeasureInfo(
            "robust_epsilon_p05",
            _WRENCH,
            ("samples",),
            "robust",
            "5th percentile of epsilon_l1 over the perturbed evaluations",
            "Dex-Net robust quality (Mahler et al. 2017)",
        ),
        MeasureInfo(
            "force_closure_probability",
            "fraction 0..1",
            ("samples",),
            "robust",
            "fraction of perturbed evaluations that are force closure",
            "Dex-Net probability of force closure (Mahler et al. 2016)",
        ),
        MeasureInfo(
            "min_singular_value",
            "N per N of normal force",
            (),
            "matrix",
            "smallest singular value of the wrench matrix (k x 6 edge wrenches)",
            "Li & Sastry 1988; Roa & Suarez 2015 survey",
        ),
        MeasureInfo(
            "isotropy",
            "1 (ratio)",
            (),
            "matrix",
            "smallest over largest singular value of the wrench matrix",
            "Kim, Oh, Yang 2004; Roa & Suarez 2015 survey",
        ),
    )
}

#: What an empty `measures` list means: the paper's two.
DEFAULT_MEASURES = ("epsilon_l1", "volume_l1")


def measure_names(names: Sequence[str] | None) -> tuple[str, ...]:
    """The requested names in order, duplicates dropped; empty -> DEFAULT_MEASURES.
    GraspInputError naming `measures` for an unknown name."""
    out = []
    for i, name in enumerate(names or ()):
        if name not in MEASURES:
            raise GraspInputError(
                f"measures[{i}]: unknown measure {excerpt(name)}; known: {', '.join(MEASURES)}"
            )
        if name not in out:
            out.append(name)
    return tuple(out) or DEFAULT_MEASURES
