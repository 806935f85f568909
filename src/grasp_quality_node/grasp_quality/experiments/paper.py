"""The paper's example grasps and what must hold for them (Miller & Allen 1999, section 4).

The presets live in config/examples.yaml (hand, object, hand pose in the object frame, the joints
the caller sets, and the paper's words for each). Our hand and handset models are not the
paper's, so epsilon and volume differ from its Table 1; what must hold are the comparisons the
paper draws (`paper_checks`):

* grasp 3 (the best of the grid search) has the highest epsilon of the Barrett grasps;
* grasp 1 beats grasp 2 (the palm helps);
* the unstable grip of figure 3 is not force closure, and its hull holds no wrench with a force
  along -z (max over the hull of -f_z is <= 0: it "cannot resist upward pushing forces"), yet it
  holds the handset against gravity (a pure +z force at zero torque is in its wrench cone);
* the DLR grasp 4 is force closure with an epsilon well below grasp 1's (below half of it).

Whether volume ranks the grasps as epsilon does (the paper found it did) is reported by
`volume_ranking`, not checked. No ROS here: the demo, the benchmark and the tests share this.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml
from scipy.optimize import linprog

from grasp_quality.errors import GraspInputError
from grasp_quality.installed import NODE_PACKAGE, installed
from grasp_quality.model.yaml_files import load_yaml

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from grasp_quality.engine import Engine, GraspEvaluation
    from grasp_quality.wrench_space.quality import QualityResult

#: The paper's Table 1: grasp -> (epsilon, volume).
PAPER_TABLE = {
    "grasp1": (0.258, 0.849),
    "grasp2": (0.197, 0.113),
    "grasp3": (0.335, 1.09),
    "grasp4": (0.0966, 0.0783),
}
#: Valid (collision-free) positions of the paper's grid search (section 4.1.1).
PAPER_GRID_VALID = 82
#: Wall time of the paper's grid search: 1 h 28 min for the 82 positions, on 1999 hardware.
PAPER_SEARCH_SECONDS = 88 * 60.0
#: Grasp 4's epsilon must be below this fraction of grasp 1's ("well below"; the paper: 0.37).
WELL_BELOW = 0.5
#: A hull force component counts as zero below this (times the largest wrench norm).
ZERO_FORCE_RTOL = 1e-9

_SOURCE_CONFIG = Path(__file__).resolve().parents[4] / "config" / "examples.yaml"


@dataclass(frozen=True, eq=False)
class Example:
    """One preset of config/examples.yaml.

    name : key in the file ('grasp1', 'figure3', ...); label : e.g. 'Barrett grasp 1'.
    hand, object : installed model ids. position (3,) m and quaternion (4,) (x, y, z, w): the hand
    base link in the object frame. joints : {name: value} the caller sets. figure : the paper's
    figure number; quote : the paper's description; note : how the pose follows from it.
    """

    name: str
    label: str
    hand: str
    object: str
    position: np.ndarray
    quaternion: np.ndarray
    joints: dict
    figure: int
    quote: str
    note: str = ""
    paper: tuple | None = field(default=None)  # (epsilon, volume) of Table 1, or None

    def evaluate(self, engine: Engine, **kwargs: object) -> GraspEvaluation:
        """`engine.evaluate` of this preset (fingers closed as in the paper)."""
        return engine.evaluate(
            self.hand, self.object, self.position, self.quaternion, dict(self.joints), **kwargs
        )


def examples_path() -> Path:
    """config/examples.yaml: installed (share/grasp_quality_node/config), else the source tree."""
    p = installed("share", NODE_PACKAGE, "config", "examples.yaml", kind="file")
    if p is not None:
        return p
    if _SOURCE_CONFIG.is_file():
        return _SOURCE_CONFIG
    raise GraspInputError(
        "config/examples.yaml not found (install grasp_quality_node or run from the source tree)"
    )


def load_examples(path: str | Path | None = None) -> dict[str, Example]:
    """name -> Example, in file order. GraspInputError naming the file and field when bad."""
    path = Path(path) if path else examples_path()
    try:
        data = load_yaml(path)
    except (OSError, yaml.YAMLError) as exc:
        raise GraspInputError(f"{path}: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("examples"), dict):
        raise GraspInputError(f"{path}: expected a mapping 'examples: {{name: preset}}'")
    out = {}
    for name, spec in data["examples"].items():
        where = f"{path}: examples.{name}"
        try:
            position = np.array(spec["position"], dtype=float)
            quaternion = np.array(spec["orientation"], dtype=float)
            joints = {str(k): float(v) for k, v in (spec.get("joints") or {}).items()}
            ex = Example(
                name=str(name),
                label=str(spec["label"]),
                hand=str(spec["hand"]),
                object=str(spec["object"]),
                position=position,
                quaternion=quaternion,
                joints=joints,
                figure=int(spec["figure"]),
                quote=" ".join(str(spec["quote"]).split()),
                note=" ".join(str(spec.get("note", "")).split()),
                paper=PAPER_TABLE.get(str(name)),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise GraspInputError(f"{where}: missing or bad field ({exc})") from None
        if position.shape != (3,) or quaternion.shape != (4,):
            raise GraspInputError(f"{where}: position needs 3 numbers, orientation 4 (x, y, z, w)")
        out[ex.name] = ex
    return out


# ------------------------------------------------------------------------------------ checks
@dataclass(frozen=True)
class Check:
    """One comparison that must hold: passed, and the numbers behind it."""

    name: str
    passed: bool
    detail: str


def search_params(path: str | Path) -> dict:
    """The ros__parameters of a node's params file (e.g. config/search.yaml), nested keys
    flattened to ROS's dotted names ({'grid.step': [...], ...})."""
    data = load_yaml(path)
    flat = {}

    def walk(prefix, value):
        if isinstance(value, dict):
            for k, v in value.items():
                walk(f"{prefix}{k}.", v)
        else:
            flat[prefix[:-1]] = value

    walk("", next(iter(data.values()))["ros__parameters"])
    return flat


def paper_wrench_sets(engine: Engine, search_file: str | Path) -> dict[str, np.ndarray]:
    """{name: (k, 6) wrenches} of the real grasps the benchmarks and the fast-hull tests use:
    every point of the search in `search_file` (e.g. config/search.yaml) whose open hand is
    clear of the object ('grid <index>'), and every example of config/examples.yaml."""
    from grasp_quality.experiments.grid import grid_from_params

    p = search_params(search_file)
    grid = grid_from_params(p)
    joints = dict(zip(p["joint_names"], p["joint_positions"]))
    hand, obj = p.get("hand", "barrett"), p.get("object", "phone")
    sets = {}
    for g in grid:
        if not engine.precheck(hand, obj, g.position, g.quaternion, joints):
            ev = engine.evaluate(hand, obj, g.position, g.quaternion, joints)
            sets[f"grid {g.index}"] = np.array(ev.quality.wrenches)
    for name, example in load_examples().items():
        ev = example.evaluate(engine)
        if ev.quality is not None:
            sets[name] = np.array(ev.quality.wrenches)
    return sets


def max_force_along(quality: QualityResult, direction: ArrayLike) -> float:
    """max over the grasp wrench space of direction . f (force part). The hull's vertices are
    the contact wrenches, so the maximum of a linear function is attained at one of them.
    -inf when there are no wrenches."""
    w = np.asarray(quality.wrenches, dtype=float)
    if not len(w):
        return -math.inf
    return float(np.max(w[:, :3] @ np.asarray(direction, dtype=float)))


def holds_pure_wrench(quality: QualityResult, wrench: ArrayLike) -> bool:
    """True when `wrench` (6,) is a non-negative combination of the contact wrenches, i.e. the
    contacts can apply it with some total normal force (an LP feasibility problem)."""
    w = np.asarray(quality.wrenches, dtype=float)
    if not len(w):
        return False
    target = np.asarray(wrench, dtype=float)
    lp = linprog(
        np.zeros(len(w)), A_eq=w.T, b_eq=target, bounds=[(0, None)] * len(w), method="highs"
    )
    return lp.status == 0


def paper_checks(results: Mapping) -> list[Check]:
    """The comparisons of the paper that must hold for our models.

    results : name -> QualityResult for 'grasp1', 'grasp2', 'grasp3', 'figure3', 'grasp4'
    (missing ones fail their checks).
    """

    def q(name):
        return results.get(name)

    def eps(name):
        r = q(name)
        return r.epsilon if r is not None else math.nan

    out = []
    barrett = {n: eps(n) for n in ("grasp1", "grasp2", "figure3")}
    e3 = eps("grasp3")
    out.append(
        Check(
            "grasp 3 has the highest epsilon of the Barrett grasps",
            all(e3 > v for v in barrett.values()),
            f"grasp 3 {e3:.4f} vs " + ", ".join(f"{_short(n)} {v:.4f}" for n, v in barrett.items()),
        )
    )
    e1, e2 = eps("grasp1"), eps("grasp2")
    fc2 = q("grasp2") is not None and q("grasp2").force_closure
    out.append(
        Check(
            "grasp 1 beats grasp 2 (the palm helps)",
            fc2 and e1 > e2,
            f"grasp 1 {e1:.4f} > grasp 2 {e2:.4f}"
            + ("" if fc2 else " (grasp 2 is not force closure)"),
        )
    )
    f3 = q("figure3")
    if f3 is None:
        out += [
            Check("figure-3 grip is not force closure", False, "not evaluated"),
            Check("figure-3 grip: no wrench with a force along -z", False, "not evaluated"),
            Check("figure-3 grip holds the handset against gravity", False, "not evaluated"),
        ]
    else:
        out.append(
            Check(
                "figure-3 grip is not force closure",
                not f3.force_closure,
                f3.reason or "force closure",
            )
        )
        down = max_force_along(f3, (0.0, 0.0, -1.0))
        scale = float(np.max(np.linalg.norm(f3.wrenches, axis=1))) if len(f3.wrenches) else 1.0
        out.append(
            Check(
                "figure-3 grip: no wrench with a force along -z",
                bool(len(f3.wrenches)) and down <= ZERO_FORCE_RTOL * scale,
                f"max over the hull of -f_z = {down:.3g} (<= 0: every contact "
                "wrench pushes up or sideways)",
            )
        )
        lifts = holds_pure_wrench(f3, (0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
        out.append(
            Check(
                "figure-3 grip holds the handset against gravity",
                lifts,
                "a pure +z force at zero torque is "
                + ("" if lifts else "not ")
                + "in its wrench cone",
            )
        )
    r4 = q("grasp4")
    e4 = eps("grasp4")
    fc4 = r4 is not None and r4.force_closure
    out.append(
        Check(
            "grasp 4 (DLR) is force closure",
            fc4,
            (r4.reason if r4 is not None and r4.reason else f"epsilon {e4:.4f}"),
        )
    )
    out.append(
        Check(
            f"grasp 4 epsilon well below grasp 1's (< {WELL_BELOW:g} x)",
            fc4 and e4 < WELL_BELOW * e1,
            f"grasp 4 {e4:.4f} vs {WELL_BELOW:g} x grasp 1 = {WELL_BELOW * e1:.4f}",
        )
    )
    return out


def volume_ranking(
    results: Mapping[str, QualityResult],
    names: Sequence[str] = ("grasp1", "grasp2", "grasp3", "grasp4"),
) -> tuple[bool, list[str], list[str]]:
    """(same, by_epsilon, by_volume): the grasps of Table 1 ranked best first by each measure,
    and whether the two rankings agree (the paper: they did)."""
    names = [n for n in names if n in results]
    by_eps = sorted(names, key=lambda n: -results[n].epsilon)
    by_vol = sorted(names, key=lambda n: -results[n].volume)
    return by_eps == by_vol, by_eps, by_vol


def _short(name):
    return {"figure3": "figure-3 grip"}.get(name, name.replace("grasp", "grasp "))


__all__ = [
    "PAPER_TABLE",
    "PAPER_GRID_VALID",
    "PAPER_SEARCH_SECONDS",
    "WELL_BELOW",
    "Example",
    "examples_path",
    "load_examples",
    "Check",
    "max_force_along",
    "holds_pure_wrench",
    "paper_checks",
    "volume_ranking",
]
