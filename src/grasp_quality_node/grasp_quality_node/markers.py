"""RViz markers of one grasp evaluation (visualization_msgs/MarkerArray), all in the object frame.

Namespaces (each can be switched on and off in RViz's MarkerArray display):

* ``contact_points``: one sphere per patch vertex (the point contacts of Nguyen's
  decomposition), coloured by contact type (point red, line orange, plane yellow).
* ``contact_patches``: line patches as segments, plane patches as filled polygons.
* ``friction_pyramids``: every vertex's friction pyramid, coloured by mu (blue = frictionless ...
  red = MU_COLOR_MAX or more). The cone of forces a finger can apply points *into* the object;
  it is drawn mirrored through the contact point (apex at the contact, opening out of the object,
  height ``PYRAMID_HEIGHT`` times the object's max radius) so it is not hidden inside the object.
  A frictionless contact is a single line along its normal.
* ``worst_force``, ``worst_torque``: the directions of the worst-case wrench's force and torque
  parts, arrows from the torque origin (the object's centre of gravity). The external disturbance
  hardest to resist is the opposite of this wrench.
* ``summary``: text above the object (epsilon, volume, force closure or why not).
* ``hand_links``: the closed hand, one TRIANGLE_LIST per link (its collision shapes at the final
  joints; id = the link's index in the hand), grey; and ``object``: the object's mesh
  (TRIANGLE_LIST, id 0), translucent blue. Both in the object frame, so RViz shows the grasp
  without TF or robot_state_publisher (given the hand and object models).
* ``force_at_zero_torque``, ``torque_at_zero_force``, ``force_at_worst_torque``,
  ``torque_at_worst_force``: the four 3-D slices of the grasp wrench space (slices.py) as
  TRIANGLE_LIST meshes, id 0; id 1 is a small sphere at the wrench-space origin, id 2 the label.

Slice placement and scale: the slices stand in a row beside the object along the object frame's
+x axis, centred at x = (k + 1) * SLICE_SPACING * r (k = 0..3, r the object's max radius, so the
first starts half a radius clear of the object). Wrench coordinates map to the object frame's axes
(fx or tx along x, and so on). All four slices share one scale, chosen so that the largest vertex
norm among them is drawn at SLICE_SIZE * r metres: their sizes compare, and the origin sphere shows
how far the origin is from each slice's boundary. Forces and torques share a unit (torque / r,
see GraspQuality.msg), so force and torque slices compare too.

Markers that no longer apply are deleted by `MarkerTracker`: the first array it publishes starts
with DELETEALL (clearing an earlier run's markers), every later one deletes the (namespace, id)
pairs of the previous array that the new one lacks.
"""

from __future__ import annotations

import colorsys
import functools
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from grasp_quality.defaults import DEFAULT_CONE_EDGES
from grasp_quality.model.shapes import shape_to_mesh
from grasp_quality.status import PatchType
from grasp_quality.wrench_space.slices import standard_slices

from .convert import point_msg

if TYPE_CHECKING:
    from builtin_interfaces.msg import Time
    from numpy.typing import ArrayLike

    from grasp_quality.engine import GraspEvaluation
    from grasp_quality.model.hand import Hand
    from grasp_quality.model.objects import GraspObject
    from grasp_quality.wrench_space.measures import MeasureValue
    from grasp_quality.wrench_space.slices import Slice

NS_POINTS = "contact_points"
NS_PATCHES = "contact_patches"
NS_PYRAMIDS = "friction_pyramids"
NS_WORST_FORCE = "worst_force"
NS_WORST_TORQUE = "worst_torque"
NS_SUMMARY = "summary"
NS_HAND = "hand_links"
NS_OBJECT = "object"
#: The slice namespaces: the names of grasp_quality.wrench_space.slices.standard_slices, in its
#: order.
SLICE_NAMESPACES = (
    "force_at_zero_torque",
    "torque_at_zero_force",
    "force_at_worst_torque",
    "torque_at_worst_force",
)

#: mu at and above which a pyramid is drawn fully red.
MU_COLOR_MAX = 1.5
#: Pyramid height (along the normal), times the object's max radius.
PYRAMID_HEIGHT = 0.15
#: Worst-case force and torque arrow length, times the object's max radius.
ARROW_LENGTH = 0.8
#: Distance between slice centres (and from the object's origin to the first), times r.
SLICE_SPACING = 2.5
#: Drawn radius of the largest slice vertex, times r.
SLICE_SIZE = 1.0
#: Contact point sphere diameter, metres.
POINT_DIAMETER = 0.004

_TYPE_COLORS = {
    PatchType.POINT: (1.0, 0.1, 0.1),
    PatchType.LINE: (1.0, 0.55, 0.0),
    PatchType.PLANE: (1.0, 0.9, 0.0),
}
_SLICE_COLORS = {
    "force_at_zero_torque": (0.2, 0.6, 1.0),
    "torque_at_zero_force": (1.0, 0.4, 0.8),
    "force_at_worst_torque": (0.2, 0.9, 0.6),
    "torque_at_worst_force": (0.9, 0.6, 1.0),
}


def mu_color(mu: float, alpha: float = 0.6) -> ColorRGBA:
    """Colour of a friction coefficient: hue from blue (mu = 0) to red (mu >= MU_COLOR_MAX)."""
    t = min(max(float(mu) / MU_COLOR_MAX, 0.0), 1.0)
    return _color(colorsys.hsv_to_rgb((1.0 - t) * 2.0 / 3.0, 1.0, 1.0), alpha)


def evaluation_markers(
    evaluation: GraspEvaluation,
    frame_id: str,
    stamp: Time | None = None,
    *,
    slices: Sequence[Slice] | None = None,
    hand: Hand | None = None,
    obj: GraspObject | None = None,
) -> list[Marker]:
    """The markers (a list of ADD markers) of one GraspEvaluation.

    slices: the evaluation's `standard_slices`, if already computed (computed here otherwise;
    none for a pose in collision). hand, obj: the Hand and GraspObject models (engine.load):
    when given, the closed hand's links and the object's mesh are drawn too.
    """
    ev = evaluation
    r = float(getattr(ev, "max_radius", 0.0) or 0.0) or 0.1
    origin = getattr(ev, "torque_origin", None)
    origin = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
    edges = int(getattr(ev, "cone_edges", 0) or DEFAULT_CONE_EDGES)
    new = _Factory(frame_id, stamp)
    out = []

    points, colors = [], []
    for patch in ev.patches:
        for v in np.asarray(patch.vertices, dtype=float).reshape(-1, 3):
            points.append(v)
            colors.append(_color(_TYPE_COLORS.get(patch.type, (1, 1, 1)), 1.0))
    if points:
        m = new(NS_POINTS, 0, Marker.SPHERE_LIST, scale=(POINT_DIAMETER,) * 3)
        m.points = [point_msg(p) for p in points]
        m.colors = colors
        out.append(m)

    for i, patch in enumerate(ev.patches):
        v = np.asarray(patch.vertices, dtype=float).reshape(-1, 3)
        if patch.type == PatchType.LINE and len(v) >= 2:
            m = new(
                NS_PATCHES,
                i,
                Marker.LINE_LIST,
                scale=(POINT_DIAMETER / 2, 0, 0),
                color=_color(_TYPE_COLORS[PatchType.LINE], 1.0),
            )
            m.points = [point_msg(v[0]), point_msg(v[-1])]
            out.append(m)
        elif patch.type == PatchType.PLANE and len(v) >= 3:
            m = new(
                NS_PATCHES,
                i,
                Marker.TRIANGLE_LIST,
                color=_color(_TYPE_COLORS[PatchType.PLANE], 0.8),
            )
            tris = _polygon_triangles(v, np.asarray(patch.normal, float))
            m.points = [point_msg(p) for p in tris]
            out.append(m)

    height = PYRAMID_HEIGHT * r
    for i, patch in enumerate(ev.patches):
        v = np.asarray(patch.vertices, dtype=float).reshape(-1, 3)
        n = np.asarray(patch.normal, dtype=float)
        n = n / np.linalg.norm(n)
        mu = float(patch.mu)
        if patch.transmits_friction:
            pyramid = patch.cone_edges(edges)  # (k, m, 3), unit normal part
            m = new(NS_PYRAMIDS, i, Marker.TRIANGLE_LIST, color=mu_color(mu))
            tris = []
            for apex, f in zip(v, pyramid):
                base = apex - height * f  # mirrored: out of the object
                for j in range(edges):
                    tris += [apex, base[j], base[(j + 1) % edges]]
            m.points = [point_msg(p) for p in tris]
        else:
            m = new(
                NS_PYRAMIDS,
                i,
                Marker.LINE_LIST,
                scale=(POINT_DIAMETER / 2, 0, 0),
                color=mu_color(0.0, 1.0),
            )
            m.points = [point_msg(p) for apex in v for p in (apex, apex - height * n)]
        out.append(m)

    q = ev.quality
    if q is not None and q.worst_wrench is not None:
        w = np.asarray(q.worst_wrench, dtype=float)
        for ns, part, rgb in (
            (NS_WORST_FORCE, w[:3], (1.0, 0.5, 0.0)),
            (NS_WORST_TORQUE, w[3:], (0.8, 0.0, 1.0)),
        ):
            norm = float(np.linalg.norm(part))
            if norm <= 1e-12:
                continue
            m = new(ns, 0, Marker.ARROW, scale=(0.006, 0.012, 0.02), color=_color(rgb, 1.0))
            m.points = [point_msg(origin), point_msg(origin + ARROW_LENGTH * r * part / norm)]
            out.append(m)

    m = new(
        NS_SUMMARY, 0, Marker.TEXT_VIEW_FACING, scale=(0, 0, 0.12 * r), color=_color((1, 1, 1), 1.0)
    )
    m.pose.position = point_msg(origin + [0.0, 0.0, 1.3 * r])
    m.text = summary_text(ev)
    out.append(m)

    if q is not None and q.equations is not None:
        out += slice_markers(standard_slices(q) if slices is None else slices, r, origin, new)
    if hand is not None:
        out += hand_markers(hand, getattr(ev, "link_poses", None) or {}, new)
    if obj is not None:
        out.append(object_marker(obj, new))
    return out


@functools.lru_cache(maxsize=256)
def _shape_triangles(shape: object) -> np.ndarray:
    """(3k, 3) triangle corners of one collision shape in its link frame (cached: shapes are
    immutable model data)."""
    m = shape_to_mesh(shape)
    return np.asarray(m.vertices, dtype=float)[np.asarray(m.faces)].reshape(-1, 3)


def hand_markers(hand: Hand, link_poses: dict, new: Callable[..., Marker]) -> list[Marker]:
    """One TRIANGLE_LIST per link with shapes, at `link_poses` (link -> (4, 4) in the object
    frame; links without a pose are left out)."""
    out = []
    for i, (name, link) in enumerate(hand.links.items()):
        pose = link_poses.get(name)
        if pose is None or not link.shapes:
            continue
        corners = np.concatenate([_shape_triangles(sh) for sh in link.shapes])
        T = np.asarray(pose, dtype=float)
        world = corners @ T[:3, :3].T + T[:3, 3]
        m = new(
            NS_HAND,
            i,
            Marker.TRIANGLE_LIST,
            color=_color(getattr(link, "color", (0.6, 0.6, 0.6)), 1.0),
        )
        m.points = [point_msg(v) for v in world]
        out.append(m)
    return out


def object_marker(obj: GraspObject, new: Callable[..., Marker]) -> Marker:
    """The object's mesh as one TRIANGLE_LIST (object frame)."""
    corners = np.asarray(obj.mesh.vertices, dtype=float)[np.asarray(obj.mesh.faces)]
    m = new(NS_OBJECT, 0, Marker.TRIANGLE_LIST, color=_color((0.3, 0.55, 0.9), 0.5))
    m.points = [point_msg(v) for v in corners.reshape(-1, 3)]
    return m


def slice_markers(
    slices: Sequence[Slice], r: float, origin: ArrayLike, new: Callable[..., Marker]
) -> list[Marker]:
    """Markers of the four slices beside the object (see the module docstring)."""
    out = []
    reach = max(
        (
            float(np.max(np.linalg.norm(s.vertices, axis=1)))
            for s in slices
            if not s.empty and len(s.vertices)
        ),
        default=0.0,
    )
    scale = SLICE_SIZE * r / reach if reach > 0 else 0.0
    for k, s in enumerate(slices):
        centre = origin + [(k + 1) * SLICE_SPACING * r, 0.0, 0.0]
        rgb = _SLICE_COLORS.get(s.name, (0.7, 0.7, 0.7))
        label = new(
            s.name, 2, Marker.TEXT_VIEW_FACING, scale=(0, 0, 0.08 * r), color=_color((1, 1, 1), 1.0)
        )
        label.pose.position = point_msg(centre + [0.0, 0.0, (SLICE_SIZE + 0.3) * r])
        if s.empty or not len(s.triangles):
            label.text = f"{s.name}: empty ({s.reason})"
            out.append(label)
            continue
        label.text = s.name
        mesh = new(s.name, 0, Marker.TRIANGLE_LIST, color=_color(rgb, 0.7))
        corners = np.asarray(s.vertices, dtype=float)[np.asarray(s.triangles).reshape(-1)]
        mesh.points = [point_msg(centre + scale * p) for p in corners]
        zero = new(s.name, 1, Marker.SPHERE, scale=(0.05 * r,) * 3, color=_color((1, 1, 1), 1.0))
        # the wrench-space origin: the fixed part is not drawn, the free part is zero there
        zero.pose.position = point_msg(centre)
        out += [mesh, zero, label]
    return out


def summary_text(evaluation: GraspEvaluation) -> str:
    """One line: epsilon, volume and force closure (or the status and why)."""
    q = evaluation.quality
    if q is None:
        return f"{evaluation.status}: {evaluation.message}"
    head = "force closure" if q.force_closure else "not force closure"
    return (
        f"{head}  epsilon {q.epsilon:.4g}  volume {q.volume:.4g}  "
        f"({len(evaluation.patches)} contacts)"
    )


class MarkerTracker:
    """Turns each evaluation's markers into a MarkerArray that also deletes stale markers.

    The first array starts with a DELETEALL (markers of an earlier run of the node go); each
    later array deletes the (namespace, id) pairs that the previous one had and this one lacks.
    """

    def __init__(self):
        self._live = None

    def update(
        self, markers: Sequence[Marker], frame_id: str, stamp: Time | None = None
    ) -> MarkerArray:
        array = MarkerArray()
        new = _Factory(frame_id, stamp)
        keys = {(m.ns, m.id) for m in markers}
        if self._live is None:
            m = new("", 0, Marker.ARROW)
            m.action = Marker.DELETEALL
            array.markers.append(m)
        else:
            for ns, mid in sorted(self._live - keys):
                m = new(ns, mid, Marker.ARROW)
                m.action = Marker.DELETE
                array.markers.append(m)
        array.markers.extend(markers)
        self._live = keys
        return array

    @property
    def live(self) -> bool:
        """True when markers published through this tracker are still shown (not deleted)."""
        return bool(self._live)

    def clear(self, frame_id: str, stamp: Time | None = None) -> MarkerArray:
        """A MarkerArray deleting every marker published so far."""
        return self.update([], frame_id, stamp)


class _Factory:
    def __init__(self, frame_id, stamp):
        self.frame_id, self.stamp = frame_id, stamp

    def __call__(self, ns, mid, kind, *, scale=(1.0, 1.0, 1.0), color=None):
        m = Marker(ns=ns, id=int(mid), type=kind, action=Marker.ADD)
        m.header.frame_id = self.frame_id
        if self.stamp is not None:
            m.header.stamp = self.stamp
        m.pose.orientation.w = 1.0
        m.scale = Vector3(x=float(scale[0]), y=float(scale[1]), z=float(scale[2]))
        m.color = color or _color((1, 1, 1), 1.0)
        m.lifetime = Duration()  # forever: replaced or deleted by the next array
        m.frame_locked = False
        return m


def _polygon_triangles(vertices, normal):
    """A fan of triangles over a convex planar polygon, corners sorted around its normal."""
    centre = vertices.mean(axis=0)
    a = vertices[0] - centre
    if np.linalg.norm(a) < 1e-12:
        return []
    a = a / np.linalg.norm(a)
    b = np.cross(normal, a)
    angle = np.arctan2((vertices - centre) @ b, (vertices - centre) @ a)
    ring = vertices[np.argsort(angle)]
    tris = []
    for j in range(len(ring)):
        tris += [centre, ring[j], ring[(j + 1) % len(ring)]]
    return tris


def _color(rgb, alpha):
    return ColorRGBA(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=float(alpha))


NS_MEASURES = "measures"


def measures_text(measures: Mapping[str, MeasureValue]) -> str:
    """One line per measure: name and value (the summary's companion)."""
    return "\n".join(f"{m.name} {m.value:.4g}" for m in measures.values())


def measure_markers(
    evaluation: GraspEvaluation,
    measures: Mapping[str, MeasureValue],
    frame_id: str,
    stamp: Time | None = None,
) -> list[Marker]:
    """[a TEXT_VIEW_FACING marker (namespace ``measures``) listing every computed measure, below
    the summary text], or [] when there are none."""
    if not measures:
        return []
    r = float(getattr(evaluation, "max_radius", 0.0) or 0.0) or 0.1
    origin = getattr(evaluation, "torque_origin", None)
    origin = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
    m = _Factory(frame_id, stamp)(
        NS_MEASURES,
        0,
        Marker.TEXT_VIEW_FACING,
        scale=(0, 0, 0.08 * r),
        color=_color((1, 1, 1), 1.0),
    )
    m.pose.position = point_msg(origin + [0.0, 0.0, -1.4 * r])
    m.text = measures_text(measures)
    return [m]
