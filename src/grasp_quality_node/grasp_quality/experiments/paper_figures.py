"""The paper's figure set (Miller & Allen 1999, figures 2 to 8), beside its presets (paper.py).

`paper_figures` draws, from the evaluations of the presets of config/examples.yaml and the grid
search's records, the figures `make demo` writes to out/figures/: which panels, their views
(`VIEWS`), titles and captions. The drawing itself (hands, objects, pyramids, slices, panels) is
`grasp_quality.experiments.drawing`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from grasp_quality.engine import GraspEvaluation
from grasp_quality.experiments.drawing import (
    cones_panel,
    contact_summary,
    hand_panel,
    panels_figure,
    quality_line,
    quality_surface_figure,
    slice_panel,
    slices_figure,
)
from grasp_quality.experiments.paper import PAPER_GRID_VALID, Example
from grasp_quality.model import registry
from grasp_quality.status import RecordStatus
from grasp_quality.wrench_space.slices import standard_slices

#: views (elevation, azimuth) of the example grasps: the fingertips' side of the handset
VIEWS = {
    "grasp1": (20, -130),
    "grasp3": (20, -130),
    "figure3": (12, -70),
    "grasp2": (12, -70),
    "grasp4": (12, -160),
}


def paper_figures(
    out_dir: str | Path,
    evaluations: Mapping[str, GraspEvaluation],
    examples: Mapping[str, Example],
    *,
    grid: Mapping | None = None,
    large_grid: Mapping | None = None,
) -> list[tuple[Path, str]]:
    """Write the paper's figures 2 to 8 (and the four slices of each force-closure example) to
    `out_dir`; returns [(path, one line on what it shows)].

    evaluations : name -> GraspEvaluation for the presets of config/examples.yaml ('grasp1',
    'figure3', 'grasp2', 'grasp3', 'grasp4'; missing ones skip their figures); examples :
    name -> paper.Example (labels, and the joints set before closing); grid : None, or a
    mapping with 'positions' (n, 3), 'epsilon' (n,), 'status' (n,) and optionally 'best'
    (index) of the grid search's records; large_grid : None, or the same for the larger grid
    (config/search_large.yaml), drawn below it in figure 5.
    """
    out_dir = Path(out_dir)
    written = []
    cut = {
        name: {s.name: s for s in standard_slices(ev.quality)}
        for name, ev in evaluations.items()
        if ev.quality is not None and ev.quality.equations is not None
    }

    def parts(name):
        ev = evaluations[name]
        return ev, registry.load_hand_by_id(ev.hand), registry.load_object_by_id(ev.object)

    def have(*names):
        return all(n in evaluations for n in names)

    def write(filename, title, panels, what, **kwargs):
        written.append((panels_figure(out_dir / filename, title, panels, **kwargs), what))

    if have("grasp1"):
        ev, hand, obj = parts("grasp1")
        s = cut.get("grasp1", {})
        write(
            "fig2_grasp1.png",
            "Figure 2: Barrett grasp 1, palm flat against the side face",
            [
                hand_panel(
                    ev,
                    hand,
                    obj,
                    "(1) initial (faint) and final configuration",
                    VIEWS["grasp1"],
                    joints_set=examples["grasp1"].joints,
                ),
                cones_panel(
                    ev, hand, obj, "(2) friction pyramids at the contact vertices", VIEWS["grasp1"]
                ),
            ]
            + [
                slice_panel(s[n], ev.quality, t)
                for n, t in (
                    ("force_at_worst_torque", "(3) hull 1, force space at the worst-case torque"),
                    ("torque_at_worst_force", "(4) hull 1, torque space at the worst-case force"),
                )
                if n in s
            ],
            "figure 2: Barrett grasp 1: initial and final hand, friction pyramids and the "
            "worst-case directions; hull 1 sliced at the worst-case wrench",
            caption=_caption(ev),
        )
    if have("figure3", "grasp2"):
        pairs = [parts("figure3"), parts("grasp2")]
        f3 = pairs[0][0].quality
        up = float(np.min(f3.wrenches[:, 2])) if len(f3.wrenches) else 0.0
        write(
            "fig3_unstable_grip_and_grasp2.png",
            "Figure 3: left, the unstable grip; right, Barrett grasp 2 (from farther above)",
            [
                hand_panel(ev, hand, obj, f"{examples[n].label}: final configuration", VIEWS[n])
                for n, (ev, hand, obj) in zip(("figure3", "grasp2"), pairs)
            ]
            + [
                cones_panel(ev, hand, obj, "friction pyramids", VIEWS[n])
                for n, (ev, hand, obj) in zip(("figure3", "grasp2"), pairs)
            ],
            "figure 3: the unstable grip (distal links hooked under the handset) beside "
            "grasp 2 (three distal-link line contacts on the side faces)",
            size=(12.4, 11.2),
            caption=f"Unstable grip: the distal links hook under the handset and every "
            f"contact faces up (the smallest f_z over its hull is {up:+.3f}): it "
            f"carries the handset's weight but cannot resist an upward push.\n"
            f"Grasp 2: {_caption(pairs[1][0])}",
        )
    if have("grasp2") and "grasp2" in cut:
        ev = evaluations["grasp2"]
        write(
            "fig4_grasp2_hull.png",
            "Figure 4: hull 2 sliced at zero torque (left) and zero force (right)",
            [
                slice_panel(
                    cut["grasp2"]["force_at_zero_torque"],
                    ev.quality,
                    "hull 2, force space at torque = 0",
                ),
                slice_panel(
                    cut["grasp2"]["torque_at_zero_force"],
                    ev.quality,
                    "hull 2, torque space at force = 0",
                ),
            ],
            "figure 4: hull 2 as forces at zero torque and torques at zero force",
            caption=_caption(ev),
            size=(12.4, 6.0),
        )
    if grid is not None:
        obj = (
            registry.load_object_by_id(next(iter(evaluations.values())).object)
            if evaluations
            else None
        )
        n_valid = int(np.sum(np.asarray(grid["status"]) == RecordStatus.EVALUATED))
        caption = (
            f"{n_valid} valid positions of {len(grid['status'])} on the side-face grid "
            "(config/search.yaml)"
        )
        more = []
        if large_grid is not None:
            n_large = int(np.sum(np.asarray(large_grid["status"]) == RecordStatus.EVALUATED))
            caption += (
                f"; {n_large} of {len(large_grid['status'])} on the larger grid "
                "(config/search_large.yaml, below), most past the handset's ends"
            )
            more = [{**large_grid, "label": "larger grid"}]
        caption += (
            f". The paper: {PAPER_GRID_VALID} valid positions. The highest quality position is "
            "marked with the larger ball."
        )
        written.append(
            (
                quality_surface_figure(
                    out_dir / "fig5_quality_surface.png",
                    grid["positions"],
                    grid["epsilon"],
                    grid["status"],
                    obj=obj,
                    best=grid.get("best"),
                    title="Figure 5: quality surface of the grid search (palm flat against the "
                    "+x side face, spread 0, 15 mm steps in y and z)",
                    caption=caption,
                    more=more,
                ),
                "figure 5: epsilon over the grid search's positions, the best one marked"
                + ("; the larger grid below" if more else ""),
            )
        )
    if have("grasp3"):
        ev, hand, obj = parts("grasp3")
        write(
            "fig6_grasp3.png",
            "Figure 6: Barrett grasp 3, the best of the grid search",
            [
                hand_panel(
                    ev,
                    hand,
                    obj,
                    "initial (faint) and final configuration",
                    VIEWS["grasp3"],
                    joints_set=examples["grasp3"].joints,
                ),
                cones_panel(ev, hand, obj, "friction pyramids", VIEWS["grasp3"]),
            ],
            "figure 6: Barrett grasp 3, the best grid position: hand and friction pyramids",
            caption=_caption(ev),
            size=(12.4, 6.0),
        )
    if have("grasp4"):
        ev, hand, obj = parts("grasp4")
        write(
            "fig7_dlr_grasp4.png",
            "Figure 7: DLR grasp 4, palm on one side, rounded fingertips on the other",
            [
                hand_panel(
                    ev,
                    hand,
                    obj,
                    "initial (faint) and final configuration",
                    VIEWS["grasp4"],
                    joints_set=examples["grasp4"].joints,
                ),
                cones_panel(ev, hand, obj, "friction pyramids", VIEWS["grasp4"]),
            ],
            "figure 7: DLR grasp 4: hand; friction pyramids (small on the metal palm lines, "
            "large on the rubber fingertips)",
            caption=_caption(ev),
            size=(12.4, 6.2),
        )
        if "grasp4" in cut:
            write(
                "fig8_grasp4_hull.png",
                "Figure 8: hull 4 sliced at the worst-case wrench",
                [
                    slice_panel(
                        cut["grasp4"]["force_at_worst_torque"],
                        ev.quality,
                        "hull 4, force space at the worst-case torque",
                    ),
                    slice_panel(
                        cut["grasp4"]["torque_at_worst_force"],
                        ev.quality,
                        "hull 4, torque space at the worst-case force",
                    ),
                ],
                "figure 8: hull 4 sliced at the worst-case torque and force",
                caption=_caption(ev),
                size=(12.4, 6.0),
            )
    for name in ("grasp1", "grasp2", "grasp3", "grasp4"):
        if name in cut:
            ev = evaluations[name]
            written.append(
                (
                    slices_figure(
                        out_dir / f"slices_{name}.png",
                        f"{examples[name].label}: the four slices of the grasp wrench space",
                        ev.quality,
                        slices=list(cut[name].values()),
                        caption=_caption(ev),
                    ),
                    f"the four hull slices of {examples[name].label}, maximal ball at the origin",
                )
            )
    return written


def _caption(ev: GraspEvaluation) -> str:
    """The caption of one grasp: its contacts, its quality, the hardest disturbance."""
    q = ev.quality
    text = f"{contact_summary(ev.patches)} contacts; {quality_line(q)}"
    if q is not None and q.worst_wrench is not None:
        f, t = -np.asarray(q.worst_force), -np.asarray(q.worst_torque)
        text += (
            "; hardest disturbance: force along ["
            + ", ".join(f"{v:+.2f}" for v in f / np.linalg.norm(f))
            + "], torque about ["
            + ", ".join(f"{v:+.2f}" for v in t / np.linalg.norm(t))
            + "]"
        )
    return text


__all__ = ["VIEWS", "paper_figures"]
