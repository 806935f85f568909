"""Drawing grasps and wrench spaces with matplotlib (PNG files), for any hand and object.

No ROS, no pyplot: every figure is a `matplotlib.figure.Figure` drawn on the Agg canvas, so this
works headless and leaves matplotlib's global state alone. The paper's own figure set is
`grasp_quality.experiments.paper_figures`.

Pieces (each draws on a 3-D axes):

* `draw_grasp`: the object and the hand's links at their poses in the object frame (boxes,
  cylinders and meshes as they are, spheres as icospheres), each link in its colour from the
  grasp profile (`Link.color`), optionally the open hand before closing (faint), the friction
  pyramids at every contact vertex and the directions of the disturbance the grasp resists
  worst, with axes through the centre of gravity.
* `draw_slice`: one 3-D slice of the 6-D grasp wrench space (wrench_space/slices.py) as a
  polyhedron, with the maximal 6-D ball cut by the slice at the origin and the point where it
  touches the hull.

Friction pyramids are drawn as the paper draws them (its figure 1 caption): inverted, apex at
the contact and opening out of the object, so that they are not hidden inside it. The cone of
forces a contact applies points into the object. The worst-case directions are those of the
"most difficult wrench for the grasp to resist", the opposite of the hull point nearest the
origin (`QualityResult.worst_wrench`).

Figures (`panels_figure` of `Panel`s, `slices_figure`, `quality_surface_figure`,
`convergence_figure`: the grid search against the planner) take core objects: a
`GraspEvaluation` (engine.py) or anything with its attributes (hand, pose, joints, link_poses,
patches, quality, torque_origin, cone_edges), the `Hand` and `GraspObject` models, and for the
quality surface plain arrays of the grid search's records. Lengths are drawn in millimetres (MM
per metre).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import trimesh
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from grasp_quality.contact.patches import ContactPatch
from grasp_quality.defaults import DEFAULT_CONE_EDGES
from grasp_quality.engine import GraspEvaluation, patch_counts
from grasp_quality.model.hand import Hand, full_joint_values
from grasp_quality.model.hand import link_poses as hand_link_poses
from grasp_quality.model.objects import GraspObject
from grasp_quality.status import PatchType, RecordStatus
from grasp_quality.wrench_space.quality import QualityResult
from grasp_quality.wrench_space.slices import Slice, standard_slices

if TYPE_CHECKING:
    from mpl_toolkits.mplot3d.axes3d import Axes3D

MM = 1000.0  # figures of the hand and handset are drawn in millimetres
PYRAMID_HEIGHT_MM = 9.0  # height of a drawn friction pyramid (unit normal force)
OBJECT_COLOR = (0.80, 0.80, 0.84)
FORCE_COLOR = (0.85, 0.05, 0.05)
TORQUE_COLOR = (0.05, 0.25, 0.85)
BALL_COLOR = (0.95, 0.55, 0.0)


# ------------------------------------------------------------------------------------ helpers
def new_figure(width: float, height: float) -> Figure:
    """A Figure on the Agg canvas (no pyplot)."""
    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path: str | Path) -> Path:
    """Write `fig` as PNG to `path` (parents created); returns the Path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=fig.dpi, facecolor="white")
    return path


def link_color(hand: Hand, link: str) -> tuple[float, float, float]:
    """The colour of a link in drawings (RGB): its grasp profile's (`Link.color`)."""
    return hand.links[link].color


_SPHERE = trimesh.creation.icosphere(subdivisions=1)


def link_triangles(hand: Hand, poses: Mapping[str, np.ndarray]) -> list[tuple[str, np.ndarray]]:
    """[(link, (T, 3, 3) triangles in millimetres, object frame)] of every shape of every link
    with geometry. `poses`: link -> (4, 4) in the object frame."""
    out = []
    for name, link in hand.links.items():
        if name not in poses:
            continue
        for shape in link.shapes:
            T = poses[name] @ shape.origin
            if shape.kind == "sphere":
                v, f = _SPHERE.vertices * shape.radius, _SPHERE.faces
            else:
                v, f = np.asarray(shape.mesh.vertices), np.asarray(shape.mesh.faces)
            world = (v @ T[:3, :3].T + T[:3, 3]) * MM
            out.append((name, world[f]))
    return out


def _add_mesh(ax, triangles, color, alpha, edge_alpha=0.5, lw=0.3):
    pc = Poly3DCollection(
        triangles,
        facecolors=[(*color, alpha)],
        edgecolors=[(0.1, 0.1, 0.1, edge_alpha * alpha)],
        linewidths=lw,
    )
    ax.add_collection3d(pc)
    return pc


def _feature_edges(mesh, angle_deg=1.0):
    """Segments (k, 2, 3) of a mesh's sharp edges (boundary between faces at an angle)."""
    adj = mesh.face_adjacency_edges[mesh.face_adjacency_angles > math.radians(angle_deg)]
    return mesh.vertices[adj]


def _set_equal(ax, points, pad=0.05):
    """Equal scale on the three axes around `points` (k, 3)."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    lo, hi = lo - pad * span, hi + pad * span
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))


def _arrow(ax, start, vector, color, label=None, lw=2.5, head=0.18):
    """A 3-D arrow from `start` along `vector` (a line with a small cone of lines as its head)."""
    start, vector = np.asarray(start, float), np.asarray(vector, float)
    end = start + vector
    ax.plot(*zip(start, end), color=color, lw=lw, label=label)
    length = np.linalg.norm(vector)
    if length == 0:
        return
    d = vector / length
    a = np.eye(3)[int(np.argmin(np.abs(d)))]
    t1 = np.cross(d, a)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(d, t1)
    back = end - head * length * d
    for k in range(6):
        phi = 2 * math.pi * k / 6
        side = back + 0.4 * head * length * (math.cos(phi) * t1 + math.sin(phi) * t2)
        ax.plot(*zip(end, side), color=color, lw=lw * 0.6)


# ------------------------------------------------------------------------------------ grasps
def open_link_poses(
    hand: Hand, pose: np.ndarray, joints: Mapping[str, float]
) -> dict[str, np.ndarray]:
    """Link poses (object frame) of the hand at `pose` with only the caller's `joints` set: the
    initial configuration, before closing."""
    q = full_joint_values(hand, {k: v for k, v in joints.items() if k in hand.settable_joints})
    return {n: pose @ T for n, T in hand_link_poses(hand, q).items()}


def draw_grasp(
    ax: Axes3D,
    evaluation: GraspEvaluation,
    hand: Hand,
    obj: GraspObject,
    *,
    initial: Mapping[str, np.ndarray] | None = None,
    cones: bool = True,
    worst: bool = True,
    axes_length: float | None = None,
) -> None:
    """Draw a grasp on a 3-D axes (millimetres, object frame).

    evaluation : GraspEvaluation (link_poses, patches, quality, torque_origin, cone_edges).
    hand, obj : the Hand and GraspObject models.
    initial : link poses of the initial (open) hand, drawn faint; None: not drawn.
    cones : False draws the hand at its final configuration (and `initial`); True draws the
      handset with the contact patches and their friction pyramids instead, coloured by link
      (the paper's figure 2 (2)), without the hand.
    worst : draw the directions of the disturbance the grasp resists worst (when force closure).
    """
    mesh = obj.mesh
    _add_mesh(
        ax, mesh.vertices[mesh.faces] * MM, OBJECT_COLOR, 0.3 if cones else 0.6, edge_alpha=0.0
    )
    ax.add_collection3d(
        Line3DCollection(_feature_edges(mesh) * MM, colors=[(0.2, 0.2, 0.25, 0.9)], linewidths=0.8)
    )
    points = [mesh.vertices * MM]
    if not cones:
        if initial is not None:
            for name, tri in link_triangles(hand, initial):
                _add_mesh(ax, tri, link_color(hand, name), 0.10, edge_alpha=2.5, lw=0.4)
                points.append(tri.reshape(-1, 3))
        for name, tri in link_triangles(hand, evaluation.link_poses):
            _add_mesh(ax, tri, link_color(hand, name), 0.9, edge_alpha=0.6)
            points.append(tri.reshape(-1, 3))
    origin = (
        np.asarray(
            evaluation.torque_origin if evaluation.torque_origin is not None else np.zeros(3)
        )
        * MM
    )
    r = axes_length or float(obj.max_radius) * MM * 0.75
    for k, name in enumerate("xyz"):
        e = np.eye(3)[k] * r
        ax.plot(*zip(origin - e * 0.6, origin + e), color="0.25", lw=0.8, ls="--")
        ax.text(*(origin + e * 1.05), name, color="0.2", fontsize=9)
    if cones:
        _draw_pyramids(ax, evaluation, hand)
        for p in evaluation.patches:
            points.append(np.asarray(p.vertices) * MM)
    q = evaluation.quality
    if worst and q is not None and q.worst_wrench is not None:
        f, t = -np.asarray(q.worst_force), -np.asarray(q.worst_torque)
        if np.linalg.norm(f) > 0:
            _arrow(
                ax,
                origin,
                f / np.linalg.norm(f) * r * 0.8,
                FORCE_COLOR,
                label="hardest disturbance: force",
            )
        if np.linalg.norm(t) > 0:
            _arrow(
                ax,
                origin,
                t / np.linalg.norm(t) * r * 0.8,
                TORQUE_COLOR,
                label="hardest disturbance: torque axis",
            )
    _set_equal(ax, np.concatenate(points), pad=0.04)
    ax.set_xlabel("x (mm)", fontsize=8, labelpad=-2)
    ax.set_ylabel("y (mm)", fontsize=8, labelpad=-2)
    ax.set_zlabel("z (mm)", fontsize=8, labelpad=-2)
    ax.tick_params(labelsize=7, pad=0)


def _draw_pyramids(ax, evaluation, hand):
    edges = int(getattr(evaluation, "cone_edges", 0) or DEFAULT_CONE_EDGES)
    for patch in evaluation.patches:
        verts = np.asarray(patch.vertices, dtype=float)
        color = link_color(hand, patch.link)
        dark = tuple(0.6 * np.asarray(color))
        f = patch.cone_edges(edges)
        for v, fe in zip(verts * MM, f):
            tips = v - PYRAMID_HEIGHT_MM * fe  # inverted: opening out of the object
            sides = [[v, tips[j], tips[(j + 1) % edges]] for j in range(edges)]
            ax.add_collection3d(
                Poly3DCollection(
                    sides, facecolors=[(*color, 0.55)], edgecolors=[(*dark, 0.9)], linewidths=0.5
                )
            )
        loop = verts * MM if patch.type != PatchType.PLANE else np.vstack([verts, verts[:1]]) * MM
        ax.plot(
            *loop.T,
            color=dark,
            lw=2.0,
            marker="o",
            ms=2.5,
            label=f"{patch.link}: {patch.type} (mu {patch.mu:g})",
        )


def contact_summary(patches: Sequence[ContactPatch]) -> str:
    """'2 plane, 4 line, 0 point' style counts of the contact types."""
    counts = patch_counts(patches)
    return ", ".join(f"{n} {k}" for k, n in counts.items())


def quality_line(q: QualityResult | None) -> str:
    """One line on a quality: force closure with epsilon and volume, or not."""
    if q is None:
        return "not evaluated"
    if q.force_closure:
        return f"force closure, epsilon {q.epsilon:.3f}, volume {q.volume:.3f}"
    return f"not force closure (volume {q.volume:.3g})"


# ------------------------------------------------------------------------------------ slices
SLICE_TITLES = {
    "force_at_zero_torque": "force space, torque = 0",
    "torque_at_zero_force": "torque space, force = 0",
    "force_at_worst_torque": "force space, torque = $w_{min}^{\\tau}$",
    "torque_at_worst_force": "torque space, force = $w_{min}^{f}$",
}
_SLICE_AXES = {
    "force": ("$f_x$", "$f_y$", "$f_z$"),
    "torque": ("$\\tau_x/r$", "$\\tau_y/r$", "$\\tau_z/r$"),
}


def draw_slice(
    ax: Axes3D,
    sl: Slice,
    quality: QualityResult | None,
    *,
    color: tuple[float, float, float] = (0.35, 0.6, 0.85),
) -> None:
    """One slice as a polyhedron, with the maximal ball cut by the slice and its touching point.

    The 6-D ball of radius epsilon at the origin, cut by the slice's fixed coordinates c, is a
    3-D ball of radius sqrt(epsilon^2 - |c|^2) at the origin; for the slices at the worst-case
    wrench it touches the slice's boundary at the worst wrench's free part.
    """
    ax.set_title(SLICE_TITLES.get(sl.name, sl.name), fontsize=10)
    labels = _SLICE_AXES[sl.space]
    ax.set_xlabel(labels[0], fontsize=9, labelpad=-3)
    ax.set_ylabel(labels[1], fontsize=9, labelpad=-3)
    ax.set_zlabel(labels[2], fontsize=9, labelpad=-3)
    ax.tick_params(labelsize=7, pad=0)
    if sl.empty:
        ax.text2D(
            0.5,
            0.5,
            "empty slice:\n" + _wrap(sl.reason, 40),
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=8,
        )
        return
    tri = sl.vertices[sl.triangles]
    ax.add_collection3d(
        Poly3DCollection(
            tri, facecolors=[(*color, 0.22)], edgecolors=[(*color, 0.0)], linewidths=0.0
        )
    )
    hull = trimesh.Trimesh(sl.vertices, sl.triangles, process=False)
    ax.add_collection3d(
        Line3DCollection(_feature_edges(hull, 2.0), colors=[(0.1, 0.2, 0.4, 0.55)], linewidths=0.5)
    )
    pts = [sl.vertices, -0.05 * np.abs(sl.vertices).max() * np.eye(3)]
    extent = float(np.abs(sl.vertices).max())
    for k in range(3):
        e = np.eye(3)[k] * extent * 1.1
        ax.plot(*zip(-e, e), color="0.3", lw=0.7, ls="--")
    eps = float(quality.epsilon) if quality is not None else 0.0
    radius = math.sqrt(max(eps**2 - float(np.dot(sl.fixed, sl.fixed)), 0.0))
    if radius > 0:
        ax.add_collection3d(_shaded_ball(radius))
        pts.append(_SPHERE.vertices * radius)
        free = slice(0, 3) if sl.space == "force" else slice(3, 6)
        if sl.name.endswith("worst_torque") or sl.name.endswith("worst_force"):
            touch = np.asarray(quality.worst_wrench)[free]
            ax.scatter(*touch, color="k", s=14, depthshade=False)
            ax.plot(*zip(np.zeros(3), touch), color="k", lw=1.2)
    ax.text2D(
        0.02,
        0.98,
        f"ball radius {radius:.3g}"
        + (f" (epsilon {eps:.3g})" if eps else "")
        + "\nfixed "
        + ("torque" if sl.space == "force" else "force")
        + " ["
        + ", ".join(f"{v:.3g}" for v in sl.fixed)
        + "]",
        transform=ax.transAxes,
        fontsize=7,
        va="top",
    )
    _set_equal(ax, np.concatenate(pts), pad=0.08)


_BALL = trimesh.creation.icosphere(subdivisions=2)


def _shaded_ball(radius, color=BALL_COLOR):
    light = np.array([0.4, -0.5, 0.75]) / np.linalg.norm([0.4, -0.5, 0.75])
    shade = 0.45 + 0.55 * np.clip(_BALL.face_normals @ light, 0.0, 1.0)
    colors = np.column_stack([np.outer(shade, color), np.full(len(shade), 0.95)])
    return Poly3DCollection(
        _BALL.vertices[_BALL.faces] * radius, facecolors=colors, edgecolors="none"
    )


def _wrap(text, width):
    words, lines, line = text.split(), [], ""
    for w in words:
        if len(line) + len(w) + 1 > width and line:
            lines.append(line)
            line = w
        else:
            line = f"{line} {w}".strip()
    return "\n".join(lines + [line])


# ------------------------------------------------------------------------------------ figures
@dataclass(frozen=True)
class Panel:
    """One 3-D panel of a figure: its title, `draw(ax)` and the view (elevation, azimuth)."""

    title: str
    draw: Callable
    view: tuple = (20.0, -60.0)


def panels_figure(
    path: str | Path,
    title: str,
    panels: Sequence[Panel],
    *,
    caption: str | None = None,
    size: tuple[float, float] | None = None,
) -> Path:
    """A figure of 3-D panels (two per row; three in a row when there are three); returns the
    written Path."""
    n = len(panels)
    cols = min(n, 2) if n != 3 else 3
    rows = math.ceil(n / cols)
    fig = new_figure(*(size or (6.2 * cols, 5.4 * rows + (0.5 if caption else 0))))
    for k, panel in enumerate(panels):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        ax.view_init(*panel.view)
        panel.draw(ax)
        if panel.title:
            ax.set_title(panel.title, fontsize=10)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(5))
    fig.suptitle(title, fontsize=12, y=0.995)
    if caption:
        fig.text(0.5, 0.01, caption, ha="center", va="bottom", fontsize=8.5, wrap=True)
    fig.subplots_adjust(
        left=0.02,
        right=0.98,
        top=1.0 - 0.75 / fig.get_figheight(),
        bottom=(0.55 if caption else 0.15) / fig.get_figheight(),
        wspace=0.05,
        hspace=0.15,
    )
    return save(fig, path)


def hand_panel(
    evaluation: GraspEvaluation,
    hand: Hand,
    obj: GraspObject,
    title: str,
    view: tuple[float, float],
    *,
    joints_set: Mapping[str, float] | None = None,
) -> Panel:
    """The hand at its final configuration on the handset; with `joints_set` (the joints the
    caller set) also the initial, open hand, faint."""
    initial = None if joints_set is None else open_link_poses(hand, evaluation.pose, joints_set)
    return Panel(
        title,
        lambda ax: draw_grasp(ax, evaluation, hand, obj, initial=initial, cones=False, worst=False),
        view,
    )


def cones_panel(
    evaluation: GraspEvaluation,
    hand: Hand,
    obj: GraspObject,
    title: str,
    view: tuple[float, float],
) -> Panel:
    """The handset with the contacts, their friction pyramids and the worst-case directions."""
    title = (f"{title}\n" if title else "") + (
        f"{contact_summary(evaluation.patches)}; {quality_line(evaluation.quality)}"
    )

    def draw(ax):
        draw_grasp(ax, evaluation, hand, obj, cones=True, worst=True)
        _legend(ax)

    return Panel(title, draw, view)


def _legend(ax):
    handles, labels = ax.get_legend_handles_labels()
    seen = {}
    for h, text in zip(handles, labels):
        seen.setdefault(text, h)
    if seen:
        ax.legend(
            list(seen.values()),
            list(seen),
            loc="upper left",
            fontsize=6.5,
            framealpha=0.75,
            ncol=1 if len(seen) < 9 else 2,
        )


def slice_panel(sl: Slice, quality: QualityResult | None, title: str | None = None) -> Panel:
    """One slice (slices.Slice) of `quality`'s wrench space, seen side on where the maximal
    ball touches it."""
    return Panel(
        title if title is not None else SLICE_TITLES.get(sl.name, sl.name),
        lambda ax: draw_slice(ax, sl, quality),
        slice_view(sl, quality),
    )


def slice_view(sl: Slice, quality: QualityResult | None, elev: float = 20.0) -> tuple[float, float]:
    """(elev, azim) that shows where the maximal ball touches the slice's boundary side on:
    the view direction perpendicular to the worst wrench's free part (default for the slices
    at zero)."""
    if (
        quality is None
        or quality.worst_wrench is None
        or not sl.name.endswith(("worst_torque", "worst_force"))
    ):
        return (elev, -60.0)
    d = np.asarray(quality.worst_wrench)[slice(0, 3) if sl.space == "force" else slice(3, 6)]
    if math.hypot(d[0], d[1]) < 1e-12 * (np.linalg.norm(d) + 1e-300):
        return (elev, -60.0)
    # 25 deg off the exact side view, which would hide one axis
    return (elev, math.degrees(math.atan2(d[1], d[0])) - 65.0)


def slices_figure(
    path: str | Path,
    title: str,
    quality: QualityResult,
    *,
    slices: Sequence[Slice] | None = None,
    caption: str | None = None,
) -> Path:
    """All four standard slices of a grasp's wrench space (2 x 2); `slices`: the result of
    `standard_slices(quality)` when already computed."""
    cut = slices if slices is not None else standard_slices(quality)
    return panels_figure(
        path, title, [slice_panel(s, quality) for s in cut], caption=caption, size=(11.5, 10.5)
    )


def quality_surface_figure(
    path: str | Path,
    positions: np.ndarray,
    epsilon: np.ndarray,
    status: np.ndarray,
    *,
    obj: GraspObject | None = None,
    best: int | None = None,
    face_axis: int = 0,
    title: str = "Quality surface",
    caption: str | None = None,
    more: Sequence[Mapping] = (),
) -> Path:
    """The paper's figure 5: the quality of every grid position of the search.

    positions : (n, 3) palm centre (hand base link) positions in the object frame, metres.
    epsilon : (n,) epsilon of each point (0 when not force closure or not evaluated).
    status : (n,) 'evaluated' | 'collision' | 'error'.
    obj : the GraspObject (its side face outline is drawn behind the map); best : index of the
    best point (marked with the larger ball), None: the highest epsilon.
    face_axis : the object axis the side face is normal to (0: x, the paper's search).
    more : further grids drawn below, each a mapping with 'positions', 'epsilon', 'status' and
    optionally 'best' and 'label' (e.g. the larger grid of config/search_large.yaml).
    Per grid, one row: left the surface epsilon(y, z) over the valid positions in 3-D; right the
    map over the side face (collision points as crosses, evaluated points coloured by epsilon).
    """
    rows = [{"positions": positions, "epsilon": epsilon, "status": status, "best": best}]
    rows += [dict(m) for m in more]
    fig = new_figure(13.5, 6.0 * len(rows))
    for r, row in enumerate(rows):
        _surface_row(fig, r, len(rows), row, obj, face_axis)
    fig.suptitle(title, fontsize=12)
    if caption:
        fig.text(0.5, 0.01, caption, ha="center", va="bottom", fontsize=8.5, wrap=True)
    n = len(rows)
    fig.subplots_adjust(
        left=0.03,
        right=0.97,
        top=1 - 0.1 / n,
        bottom=(0.1 if caption else 0.06) / n,
        wspace=0.12,
        hspace=0.25,
    )
    return save(fig, path)


def _surface_row(fig, r, nrows, row, obj, face_axis):
    positions = np.asarray(row["positions"], dtype=float) * MM
    eps = np.asarray(row["epsilon"], dtype=float)
    status = np.asarray(row["status"])
    best = row.get("best")
    label = row.get("label", "")
    valid = status == RecordStatus.EVALUATED
    a, b = [k for k in range(3) if k != face_axis]
    names = "xyz"
    if best is None and valid.any():
        best = int(np.flatnonzero(valid)[np.argmax(eps[valid])])
    ax = fig.add_subplot(nrows, 2, 2 * r + 1, projection="3d")
    ax.view_init(28, -62)
    u, v = positions[:, a], positions[:, b]
    vmax = max(eps.max(initial=0), 1e-9)
    for c in _grid_quads(u, v, eps, valid, vmax):
        ax.add_collection3d(c)
    ax.scatter(
        u[valid],
        v[valid],
        eps[valid],
        c=eps[valid],
        cmap="viridis",
        s=22,
        depthshade=False,
        edgecolors="k",
        linewidths=0.3,
        vmin=0,
        vmax=vmax,
    )
    for k in np.flatnonzero(valid):
        ax.plot([u[k], u[k]], [v[k], v[k]], [0, eps[k]], color="0.5", lw=0.5)
    ax.set_xlim(u.min(), u.max())
    ax.set_ylim(v.min(), v.max())
    ax.set_zlim(0, vmax * 1.1)
    if best is not None:
        ax.scatter(
            [u[best]],
            [v[best]],
            [eps[best]],
            color="red",
            s=160,
            depthshade=False,
            edgecolors="k",
            label=f"best: epsilon {eps[best]:.3f}",
        )
        ax.legend(loc="upper left", fontsize=8)
    ax.set_xlabel(f"palm centre {names[a]} (mm)", fontsize=8)
    ax.set_ylabel(f"palm centre {names[b]} (mm)", fontsize=8)
    ax.set_zlabel("epsilon", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(
        (f"{label}: " if label else "") + f"epsilon over the {valid.sum()} valid grid positions",
        fontsize=10,
    )

    ax2 = fig.add_subplot(nrows, 2, 2 * r + 2)
    if obj is not None:
        m = obj.mesh
        side = m.face_normals[:, face_axis] > 0.99
        for tri in m.vertices[m.faces[side]] * MM:
            ax2.fill(tri[:, a], tri[:, b], color=OBJECT_COLOR, lw=0)
        ax2.add_collection(_outline(m, face_axis, a, b))
    coll = status == RecordStatus.COLLISION
    ax2.scatter(u[coll], v[coll], marker="x", color="0.45", s=22, label="open hand in collision")
    other = ~valid & ~coll
    if other.any():
        ax2.scatter(u[other], v[other], marker="s", color="orange", s=22, label="error")
    fc = valid & (eps > 0)
    nfc = valid & ~(eps > 0)
    sc = ax2.scatter(
        u[fc],
        v[fc],
        c=eps[fc],
        cmap="viridis",
        s=70,
        edgecolors="k",
        linewidths=0.4,
        vmin=0,
        vmax=max(eps.max(initial=0), 1e-9),
        label="force closure (colour: epsilon)",
    )
    ax2.scatter(
        u[nfc],
        v[nfc],
        facecolors="none",
        edgecolors="k",
        s=50,
        label="evaluated, not force closure",
    )
    if best is not None:
        ax2.scatter(
            [u[best]],
            [v[best]],
            s=320,
            facecolors="none",
            edgecolors="red",
            linewidths=2.2,
            label="best position",
        )
        ax2.annotate(
            f"best: epsilon {eps[best]:.3f}\n({names[a]} {u[best]:.0f}, "
            f"{names[b]} {v[best]:.0f}) mm",
            (u[best], v[best]),
            textcoords="offset points",
            xytext=(12, 14),
            fontsize=8,
            color="darkred",
        )
    fig.colorbar(sc, ax=ax2, shrink=0.8, label="epsilon")
    ax2.set_aspect("equal")
    ax2.set_xlabel(f"palm centre {names[a]} (mm)")
    ax2.set_ylabel(f"palm centre {names[b]} (mm)")
    ax2.legend(loc="lower left", fontsize=7, framealpha=0.85)
    ax2.set_title(
        (f"{label}: " if label else "")
        + f"grid over the side face ({names[face_axis]} side), handset outline behind",
        fontsize=10,
    )
    ax2.grid(alpha=0.3)


def convergence_figure(
    path: str | Path,
    curves: Sequence[tuple[str, np.ndarray]],
    *,
    title: str = "Best epsilon against evaluations",
    caption: str | None = None,
) -> Path:
    """Best score so far against the number of evaluations, one line per search.

    curves : [(label, (n,) best score after each of n evaluations)], e.g. the grid search in
    index order and the optimiser's runs (planner.best_so_far); every proposed point counts,
    collisions included (they cost a pre-check, not a server's evaluation).
    """
    fig = new_figure(8.5, 5.2)
    ax = fig.add_subplot(1, 1, 1)
    styles = ["-", "--", "-.", ":"]
    for k, (label, curve) in enumerate(curves):
        y = np.asarray(curve, dtype=float)
        x = np.arange(1, len(y) + 1)
        ax.step(
            x,
            y,
            where="post",
            lw=2.6 if k == 0 else 1.8,
            ls=styles[k % len(styles)],
            color="0.25" if k == 0 else None,
            label=f"{label}: {y[-1]:.4f}" if len(y) else label,
        )
    ax.set_xlabel("evaluations (points proposed, collisions included)")
    ax.set_ylabel("best epsilon so far")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title, fontsize=11)
    if caption:
        fig.text(0.5, 0.01, caption, ha="center", va="bottom", fontsize=8, wrap=True)
    fig.subplots_adjust(left=0.09, right=0.97, top=0.92, bottom=0.2 if caption else 0.11)
    return save(fig, path)


def _grid_quads(u, v, eps, valid, vmax):
    """Quads of the regular grid whose four corners are all valid, coloured by their mean
    epsilon, and segments between valid neighbours (the surface over the valid positions)."""
    from matplotlib import colormaps

    us, vs = np.unique(np.round(u, 6)), np.unique(np.round(v, 6))
    grid = np.full((len(us), len(vs)), -1)
    for k, (x, y) in enumerate(zip(np.round(u, 6), np.round(v, 6))):
        if valid[k]:
            grid[np.searchsorted(us, x), np.searchsorted(vs, y)] = k
    quads, colors = [], []
    cmap = colormaps["viridis"]
    for i in range(len(us) - 1):
        for j in range(len(vs) - 1):
            ks = [grid[i, j], grid[i + 1, j], grid[i + 1, j + 1], grid[i, j + 1]]
            if min(ks) >= 0:
                quads.append([(u[k], v[k], eps[k]) for k in ks])
                colors.append((*cmap(float(np.mean(eps[ks])) / vmax)[:3], 0.6))
    segments = []
    for i in range(len(us)):
        for j in range(len(vs)):
            k = grid[i, j]
            for n in (
                (grid[i + 1, j] if i + 1 < len(us) else -1),
                (grid[i, j + 1] if j + 1 < len(vs) else -1),
            ):
                if k >= 0 and n >= 0:
                    segments.append([(u[k], v[k], eps[k]), (u[n], v[n], eps[n])])
    out = [Poly3DCollection(quads, facecolors=colors or "none", edgecolors="none")]
    if segments:
        out.append(Line3DCollection(segments, colors=[(0.2, 0.2, 0.2, 0.7)], linewidths=0.8))
    return out


def _outline(mesh, face_axis, a, b):
    from matplotlib.collections import LineCollection

    seg = _feature_edges(mesh)
    top = mesh.vertices[:, face_axis].max()
    on_face = np.all(np.abs(seg[:, :, face_axis] - top) < 1e-9, axis=1)
    return LineCollection(seg[on_face][:, :, [a, b]] * MM, colors="0.35", linewidths=1.0)


__all__ = [
    "Panel",
    "draw_grasp",
    "draw_slice",
    "panels_figure",
    "hand_panel",
    "cones_panel",
    "slice_panel",
    "slice_view",
    "slices_figure",
    "quality_surface_figure",
    "convergence_figure",
    "open_link_poses",
    "link_color",
    "link_triangles",
    "contact_summary",
    "quality_line",
    "new_figure",
    "save",
]


def measures_figure(
    path: str | Path,
    values: Mapping[str, Mapping[str, float]],
    names: Sequence[str],
    *,
    units: Mapping[str, str] | None = None,
    title: str = "The measures of the paper's grasps",
    caption: str | None = None,
) -> Path:
    """The measures side by side: one panel per measure (own scale and unit), one bar per
    grasp, each bar labelled with its value; a grasp without the measure gets no bar.

    values : {grasp label: {measure name: value}} in drawing order; names : measure names, one
    panel each in this order; units : {name: unit text} under each panel's title.
    """
    from matplotlib import colormaps

    grasps = list(values)
    cols = min(4, max(1, len(names)))
    rows = math.ceil(len(names) / cols)
    fig = new_figure(3.3 * cols, 2.9 * rows + (0.9 if caption else 0.3) + 0.5)
    colors = [colormaps["tab10"](k % 10) for k in range(len(grasps))]
    x = np.arange(len(grasps))
    for k, name in enumerate(names):
        ax = fig.add_subplot(rows, cols, k + 1)
        got = [values[g].get(name) for g in grasps]
        y = np.array([np.nan if v is None else float(v) for v in got])
        ax.bar(x, np.nan_to_num(y), color=colors, width=0.7)
        top = float(np.nanmax(y)) if np.any(np.isfinite(y)) else 0.0
        for xi, yi in zip(x, y):
            if np.isfinite(yi):
                ax.text(xi, yi, f"{yi:.3g}", ha="center", va="bottom", fontsize=7)
        ax.set_ylim(0, top * 1.18 if top > 0 else 1.0)
        ax.set_xticks(x)
        ax.set_xticklabels([str(i + 1) for i in range(len(grasps))], fontsize=8)
        unit = (units or {}).get(name, "")
        ax.set_title(name + (f"\n({unit})" if unit else ""), fontsize=8.5)
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(axis="y", alpha=0.3)
    handles = [_bar_handle(colors[i], f"{i + 1}: {g}") for i, g in enumerate(grasps)]
    fig.legend(
        handles=handles,
        loc="upper center",
        ncol=min(len(grasps), 3),
        fontsize=8,
        frameon=False,
        bbox_to_anchor=(0.5, 1.0 - 0.35 / fig.get_figheight()),
    )
    fig.suptitle(title, fontsize=11, y=1.0 - 0.05 / fig.get_figheight(), va="top")
    if caption:
        fig.text(0.5, 0.01, caption, ha="center", va="bottom", fontsize=8, wrap=True)
    h = fig.get_figheight()
    fig.subplots_adjust(
        left=0.06,
        right=0.98,
        top=1.0 - 1.15 / h,
        bottom=(0.95 if caption else 0.3) / h,
        hspace=0.62,
        wspace=0.3,
    )
    return save(fig, path)


def _bar_handle(color, label):
    from matplotlib.patches import Patch

    return Patch(facecolor=color, label=label)
