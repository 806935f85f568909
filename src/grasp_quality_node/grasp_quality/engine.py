"""The one grasp engine: configuration -> pre-check -> closing -> contacts -> quality.

The ROS topic path, the evaluate_grasp service and the grid search all call `Engine.evaluate`
(Miller & Allen 1999: sections 3.1 to 3.3). Models are loaded by id from the installed model
directories (see `models`) and cached with their collision scenes.
"""

import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from grasp_quality import validate
from grasp_quality.contact.closing import close_fingers, coupled_gaps
from grasp_quality.contact.collision import build_scene, link_distance, penetrating_links
from grasp_quality.contact.patches import ContactPatch, DroppedContact, find_patches
from grasp_quality.defaults import (
    DEFAULT_CONE_EDGES,
    DEFAULT_CONTACT_MODEL,
    DEFAULT_CONTACT_TOLERANCE,
    DEFAULT_SMOOTH_ANGLE,
    MAX_REGION_VERTICES,
)
from grasp_quality.model import registry
from grasp_quality.model.configuration import make_configuration
from grasp_quality.model.hand import Hand, full_joint_values, link_poses
from grasp_quality.model.materials import load_friction_table
from grasp_quality.model.objects import GraspObject
from grasp_quality.status import ContactModel, PatchType, Status
from grasp_quality.wrench_space.contact_models import contact_wrench_groups
from grasp_quality.wrench_space.quality import (
    QualityResult,
    evaluate_contacts,
    evaluate_wrenches,
)

#: Status of an evaluation that was scored; of a configuration whose open hand penetrates the
#: object (not scored).
OK, COLLISION = Status.OK, Status.COLLISION


@dataclass(frozen=True, eq=False)
class GraspEvaluation:
    """Result of one engine call; every pose is in the object frame.

    hand, object : ids of the models.
    status : OK or COLLISION; message : a one-line summary or why the pose is in collision.
    pose : (4, 4) hand base link in the object frame.
    joints : final value of every movable joint (radians or metres).
    link_poses : link -> (4, 4) pose in the object frame, at the final joints.
    patches, dropped : contact patches (palm included) and unstable contacts dropped.
    quality : QualityResult (None when status is COLLISION).
    torque_origin : (3,) object frame, metres; max_radius : torque scale r, metres.
    cone_edges : sides of every friction pyramid.
    timings : seconds per phase: 'configuration', 'precheck', 'closing', 'contacts', 'quality'.
    contact_model : 'hard' or 'soft'; wrench_groups : (n, g, 6) every point contact's edge
    wrenches (wrench_space.contact_models), whose rows `quality` hulled; None in collision.
    friction_scale : the factor applied to every friction coefficient (robust sampling).
    """

    hand: str
    object: str
    status: Status
    message: str
    pose: np.ndarray
    joints: dict
    link_poses: dict = field(repr=False)
    patches: tuple = ()
    dropped: tuple = ()
    quality: QualityResult | None = None
    torque_origin: np.ndarray | None = None
    max_radius: float = 0.0
    cone_edges: int = DEFAULT_CONE_EDGES
    colliding_links: tuple = ()
    timings: dict = field(default_factory=dict)
    contact_model: str = DEFAULT_CONTACT_MODEL
    wrench_groups: np.ndarray | None = field(default=None, repr=False)
    friction_scale: float = 1.0


#: collision scenes (hand, object pairs) an Engine keeps, oldest dropped first
MAX_SCENES = 64


class Engine:
    """Evaluates hand configurations against objects; models and collision scenes are cached.

    materials_path : friction table YAML (None: the installed config/materials.yaml).
    cone_edges : default sides of the friction pyramids; tolerance : contact tolerance, metres.
    smooth_angle : object edges with a dihedral angle at most this (rad) are smooth, and one
    link's contacts on a smooth part of the object form one region (0: off; `contact.regions`);
    max_region_vertices : most vertices of a curved region.
    Thread-safe: one evaluation at a time (the collision scenes hold mutable transforms).
    """

    def __init__(
        self,
        materials_path: str | Path | None = None,
        *,
        cone_edges: int = DEFAULT_CONE_EDGES,
        tolerance: float = DEFAULT_CONTACT_TOLERANCE,
        smooth_angle: float = DEFAULT_SMOOTH_ANGLE,
        max_region_vertices: int = MAX_REGION_VERTICES,
    ) -> None:
        self.materials_path = materials_path or registry.materials_path()
        self.friction = load_friction_table(self.materials_path)
        self.cone_edges = validate.cone_edges(cone_edges, capped=True)
        self.tolerance = validate.tolerance(tolerance)
        self.smooth_angle = validate.smooth_angle(smooth_angle)
        self.max_region_vertices = validate.region_vertices(max_region_vertices)
        self._scenes = {}
        self._lock = threading.Lock()

    def load(self, hand_id: str, object_id: str) -> tuple[Hand, GraspObject]:
        """(Hand, GraspObject) for two installed ids (GraspInputError if unknown), checked
        against this engine's friction table; loads them now (e.g. at node start)."""
        with self._lock:
            hand, obj, _ = self._models(hand_id, object_id)
            return hand, obj

    def _models(self, hand_id, object_id):
        """(Hand, GraspObject, CollisionScene); call with the lock held (the scene's fcl
        transforms change with every query). A model whose files changed is reloaded by
        `models`, and its scene rebuilt here."""
        hand = registry.load_hand_by_id(hand_id, self.materials_path)
        obj = registry.load_object_by_id(object_id, self.materials_path)
        key = (hand_id, object_id)
        cached = self._scenes.get(key)
        if cached is None or cached[0] is not hand or cached[1] is not obj:
            for link in hand.links.values():  # an unknown pair fails here, naming both
                self.friction.mu(link.material, obj.material)
            self._scenes.pop(key, None)
            while len(self._scenes) >= MAX_SCENES:  # bounded: registered objects come and go
                self._scenes.pop(next(iter(self._scenes)))
            self._scenes[key] = (hand, obj, build_scene(hand, obj.mesh))
        return self._scenes[key]

    def precheck(
        self,
        hand_id: str,
        object_id: str,
        position: ArrayLike,
        quaternion: ArrayLike,
        joints: Mapping[str, float] | None = None,
        *,
        close: bool = True,
    ) -> tuple[str, ...]:
        """Links of the open hand that penetrate the object at this configuration (tuple).
        `close` as for `evaluate`: False checks the configuration as given (closing joints
        may be given)."""
        with self._lock:
            hand, _, scene = self._models(hand_id, object_id)
            config = make_configuration(
                hand, position, quaternion, joints or {}, allow_closing=not close
            )
            return self._colliding(
                hand, scene, config.pose, full_joint_values(hand, config.joints)
            )[1]

    def prechecker(
        self, hand_id: str, object_id: str, *, close: bool = True
    ) -> Callable[[ArrayLike, ArrayLike, Mapping[str, float] | None], tuple[str, ...]]:
        """`precheck` of one hand on one object (and `close`) with the models looked up once:
        a function (position, quaternion, joints) -> links penetrating the object, as
        `precheck` gives, for the many points of one search (the model files are not located
        again per point; a model changed on disk meanwhile is seen by the next `prechecker` or
        `precheck`).
        The links' poses in the hand frame are kept for the last joint values: a grid of hand
        poses at fixed joints computes the forward kinematics once."""
        with self._lock:
            hand, _, scene = self._models(hand_id, object_id)
        last = {}  # joint values (items) -> link poses in the base frame, one entry

        def check(position, quaternion, joints=None):
            with self._lock:
                config = make_configuration(
                    hand, position, quaternion, joints or {}, allow_closing=not close
                )
                q = full_joint_values(hand, config.joints)
                key = tuple(q.items())
                in_base = last.get(key)
                if in_base is None:
                    last.clear()
                    in_base = last[key] = link_poses(hand, q)
                    for T in in_base.values():  # shared by the next points: read-only
                        T.setflags(write=False)
                return self._colliding(hand, scene, config.pose, q, in_base)[1]

        return check

    def _colliding(self, hand, scene, pose, q, in_base=None):
        """(link poses in the object frame, links penetrating the object) at joints q (their
        link poses in the base frame `in_base` when known)."""
        poses = _in_object(pose, link_poses(hand, q) if in_base is None else in_base)
        return poses, tuple(penetrating_links(scene, poses, tolerance=self.tolerance))

    def evaluate(
        self,
        hand_id: str,
        object_id: str,
        position: ArrayLike,
        quaternion: ArrayLike,
        joints: Mapping[str, float] | None = None,
        *,
        close: bool = True,
        cone_edges: int | None = None,
        contact_model: str | None = None,
        friction_scale: float = 1.0,
    ) -> GraspEvaluation:
        """Evaluate one configuration.

        position : (3,) hand base link position in the object frame, metres.
        quaternion : (4,) its orientation (x, y, z, w), unit length within 1e-6.
        joints : {name: value} for the joints the caller sets; others take their open values.
        close : True closes each finger until contact (section 3.2); False evaluates `joints`
          exactly as given (closing and coupled joints included).
        cone_edges : sides of the friction pyramids (None or 0: the engine's default).
        contact_model : 'hard' (None, '': the paper's point contacts) or 'soft' (also torsion
          about each normal; wrench_space.contact_models).
        friction_scale : factor >= 0 on every friction coefficient of the table (robust
          sampling; 1 leaves them as they are).
        Raises GraspInputError (a ValueError) naming the bad field, joint or id.
        """
        edges = (
            self.cone_edges
            if cone_edges in (None, 0)
            else validate.cone_edges(cone_edges, capped=True)
        )
        model = validate.contact_model(contact_model)
        scale = validate.number(friction_scale, "friction_scale", nonnegative=True)
        with self._lock:
            return self._evaluate(
                hand_id, object_id, position, quaternion, joints or {}, close, edges, model, scale
            )

    def _evaluate(
        self, hand_id, object_id, position, quaternion, joints, close, edges, model, scale
    ):
        timings = {}
        t = time.perf_counter()
        hand, obj, scene = self._models(hand_id, object_id)
        config = make_configuration(hand, position, quaternion, joints, allow_closing=not close)
        q = full_joint_values(hand, config.joints)
        t = _lap(timings, "configuration", t)

        poses, colliding = self._colliding(hand, scene, config.pose, q)
        t = _lap(timings, "precheck", t)
        common = dict(
            hand=hand_id,
            object=object_id,
            pose=config.pose,
            torque_origin=obj.center_of_mass,
            max_radius=obj.max_radius,
            cone_edges=edges,
            contact_model=model,
            friction_scale=scale,
        )
        if colliding:
            return GraspEvaluation(
                status=COLLISION,
                joints=q,
                link_poses=poses,
                message="hand pose in collision: "
                + ", ".join(colliding)
                + " penetrate(s) the object",
                colliding_links=colliding,
                timings=timings,
                **common,
            )
        closing = None
        if close:
            q, closing = close_fingers(
                hand, obj.mesh, config.pose, q, scene, tolerance=self.tolerance
            )
            poses = _in_object(config.pose, link_poses(hand, q))
        t = _lap(timings, "closing", t)

        patches, dropped = [], []
        for name, link in hand.links.items():
            if (
                not link.shapes
                or link_distance(scene, name, poses[name], self.tolerance) > self.tolerance
            ):
                continue
            found, lost = find_patches(
                name,
                link.shapes,
                poses[name],
                obj.mesh,
                mu=self.friction.mu(link.material, obj.material) * scale,
                tolerance=self.tolerance,
                smooth_angle=self.smooth_angle,
                max_region_vertices=self.max_region_vertices,
            )
            patches += found
            dropped += lost
        t = _lap(timings, "contacts", t)

        points = patch_point_contacts(patches)
        groups = contact_wrench_groups(
            *points,
            torque_origin=obj.center_of_mass,
            max_radius=obj.max_radius,
            cone_edges=edges,
            contact_model=model,
        )
        if model == ContactModel.HARD or not patches:  # the paper's path, as it always was
            quality = evaluate_contacts(
                *points,
                torque_origin=obj.center_of_mass,
                max_radius=obj.max_radius,
                cone_edges=edges,
            )
        else:
            quality = evaluate_wrenches(groups.reshape(-1, 6))
        _lap(timings, "quality", t)
        message = summary_line(quality, patches)
        if closing is not None and not quality.force_closure:  # a coupled jaw left open?
            gaps = coupled_gaps(
                hand,
                closing,
                lambda ln: link_distance(scene, ln, poses[ln]),
                self.tolerance,
            )
            message += "".join(f"; {g.describe()}" for g in gaps)
        return GraspEvaluation(
            status=OK,
            message=message,
            joints=q,
            link_poses=poses,
            patches=tuple(patches),
            dropped=tuple(dropped),
            quality=quality,
            timings=timings,
            wrench_groups=groups,
            **common,
        )


def patch_counts(patches: Iterable[ContactPatch]) -> dict[PatchType, int]:
    """{PatchType: how many of `patches` are of it}, in the order point, line, plane."""
    return {kind: sum(p.type == kind for p in patches) for kind in PatchType}


def summary_line(quality: QualityResult, patches: Iterable[ContactPatch]) -> str:
    """The one-line summary of a scored evaluation: verdict, epsilon, volume, patch counts and
    the reason when not force closure (the service's message, the logs, the figures)."""
    counts = patch_counts(patches)
    return (
        f"{'force closure' if quality.force_closure else 'not force closure'}: "
        f"epsilon {quality.epsilon:.4g}, volume {quality.volume:.4g}, "
        + ", ".join(f"{n} {k}" for k, n in counts.items())
        + " contacts"
        + (f" ({quality.reason})" if quality.reason else "")
    )


def patch_point_contacts(
    patches: Iterable[ContactPatch],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nguyen's decomposition: one point contact per patch vertex, with the vertex's own
    normal (a curved region's vertices each have theirs: `ContactPatch.vertex_normals`).

    Returns points (n, 3), normals (n, 3) and mu (n,), grouped by patch in order.
    """
    if not patches:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
    points = np.concatenate([p.vertices for p in patches])
    normals = np.concatenate([p.vertex_normals for p in patches])
    mu = np.concatenate([np.full(len(p.vertices), p.mu) for p in patches])
    return points, normals, mu


def _in_object(pose, poses_in_base):
    return {name: pose @ T for name, T in poses_in_base.items()}


def _lap(timings, name, start):
    now = time.perf_counter()
    timings[name] = now - start
    return now


__all__ = [
    "Engine",
    "GraspEvaluation",
    "OK",
    "COLLISION",
    "patch_point_contacts",
    "patch_counts",
    "summary_line",
    "ContactPatch",
    "DroppedContact",
]
