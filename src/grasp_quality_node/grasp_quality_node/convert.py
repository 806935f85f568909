"""Conversions between ROS messages and the core's inputs and results. Plain functions, no node.

Messages -> core inputs (for `Engine.evaluate(hand, object, position, quaternion, joints,
close=..., cone_edges=...)`):

* `pose_arrays(pose)`: geometry_msgs/Pose -> position (3,), quaternion (4,) (x, y, z, w). No
  checks here: the core rejects NaN, infinite and non-unit input, naming the field.
* `joint_dict(joint_state, field)`: sensor_msgs/JointState -> {name: position}; names and
  positions of different lengths, repeated or empty names -> GraspInputError naming `field`
  (grasp_quality.model.configuration.joints_from_lists does the work).
* `topic_inputs(pose, joint_state, hand, object, close=..., hand_model=..., ignore_unknown=...)`:
  the topic path's inputs (joints the caller cannot set left out; with `ignore_unknown`, joints
  the hand lacks too, listed in `GraspInputs.ignored`).
* `request_inputs(request)`: EvaluateGrasp.Request (or a GraspRequest message) -> GraspInputs,
  with the request's defaults applied ("" hand -> "barrett", "" object -> "phone",
  cone_edges 0 -> None, i.e. the engine's default).

Core results -> messages:

* `quality_msg(evaluation, frame_id, stamp)`: GraspEvaluation -> grasp_quality_msgs/GraspQuality,
  header.frame_id = the object frame.
* `fill_response(response, evaluation, frame_id, stamp)`: the EvaluateGrasp response of an
  evaluation (success false for a pose in collision); `error_response(response, message)` for a
  request the core refused.
* `joint_state_msg(joints, stamp)`: {name: value} -> sensor_msgs/JointState.
* `pose_msg(matrix)`: (4, 4) homogeneous matrix -> geometry_msgs/Pose (the core's
  matrix -> quaternion); `pose_from_arrays(position, quaternion)`: the inverse of `pose_arrays`
  (`set_pose(pose, position, quaternion)` in place).
* `point_msg(v)` / `vector_msg(v)`: a 3-vector -> geometry_msgs/Point / Vector3 (markers.py too).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from geometry_msgs.msg import Point, Pose, Vector3, Wrench
from sensor_msgs.msg import JointState

from grasp_quality import validate
from grasp_quality.defaults import (
    DEFAULT_CONE_EDGES,
    DEFAULT_HAND,
    DEFAULT_OBJECT,
    MAX_JOINTS,
    MAX_MESSAGE_LENGTH,
    MAX_OBJECT_TRIANGLES,
)
from grasp_quality.engine import Status
from grasp_quality.errors import GraspInputError
from grasp_quality.geometry.transforms import matrix_to_quaternion
from grasp_quality.model.configuration import joints_from_lists
from grasp_quality.model.objects import GraspObject, object_from_mesh, primitive_mesh
from grasp_quality.status import PatchType, RecordStatus
from grasp_quality_msgs.msg import Contact, GraspQuality, GraspRequest, SearchRecord

if TYPE_CHECKING:
    from builtin_interfaces.msg import Time
    from numpy.typing import ArrayLike

    from grasp_quality.contact.patches import ContactPatch
    from grasp_quality.engine import Engine, GraspEvaluation
    from grasp_quality.model.hand import Hand
    from grasp_quality.robustness import MeasuredEvaluation
    from grasp_quality.wrench_space.measures import MeasureRequest, MeasureValue
    from grasp_quality_msgs.msg import Measure
    from grasp_quality_msgs.srv import EvaluateGrasp

#: Contact patch type of the core (grasp_quality.status.PatchType) -> Contact.msg constant.
CONTACT_TYPES = {
    PatchType.POINT: Contact.POINT,
    PatchType.LINE: Contact.LINE,
    PatchType.PLANE: Contact.PLANE,
}

#: Engine status (grasp_quality.status.Status) -> GraspQuality.msg status_code constant.
STATUS_CODES = {Status.OK: GraspQuality.OK, Status.COLLISION: GraspQuality.COLLISION}
#: Search record status (grasp_quality.status.RecordStatus) -> SearchRecord.msg constant.
RECORD_STATUS_CODES = {
    RecordStatus.EVALUATED: SearchRecord.EVALUATED,
    RecordStatus.COLLISION: SearchRecord.COLLISION,
    RecordStatus.ERROR: SearchRecord.ERROR,
}


def set_record_status(record: SearchRecord, status: str) -> SearchRecord:
    """Set a SearchRecord's status word and its status_code constant from a RecordStatus."""
    status = RecordStatus(status)
    record.status = str(status)
    record.status_code = RECORD_STATUS_CODES[status]
    return record


@dataclass(frozen=True)
class GraspInputs:
    """The arguments of one `Engine.evaluate` call, taken from a message.

    `call(engine)` makes the call.
    """

    hand: str
    object: str
    position: np.ndarray
    quaternion: np.ndarray
    joints: dict = field(default_factory=dict)
    close: bool = True
    cone_edges: int | None = None  # None: the engine's default
    ignored: tuple = ()  # joint names left out: the hand lacks them (topic_inputs)

    def call(self, engine: Engine) -> GraspEvaluation:
        return engine.evaluate(
            self.hand,
            self.object,
            self.position,
            self.quaternion,
            self.joints,
            close=self.close,
            cone_edges=self.cone_edges,
        )


# ---------------------------------------------------------------------------------------------
# messages -> core inputs


def pose_arrays(pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """geometry_msgs/Pose -> (position (3,), quaternion (4,) as (x, y, z, w)), floats as given."""
    p, q = pose.position, pose.orientation
    return (np.array([p.x, p.y, p.z], dtype=float), np.array([q.x, q.y, q.z, q.w], dtype=float))


def pose_from_arrays(position: ArrayLike, quaternion: ArrayLike) -> Pose:
    """position (3,), quaternion (4,) (x, y, z, w) -> geometry_msgs/Pose, floats as given (the
    inverse of `pose_arrays`; no normalisation)."""
    return set_pose(Pose(), position, quaternion)


def set_pose(pose: Pose, position: ArrayLike, quaternion: ArrayLike) -> Pose:
    """Set geometry_msgs/Pose `pose` in place (as `pose_from_arrays` builds one); returns it."""
    p, o = pose.position, pose.orientation
    p.x, p.y, p.z = float(position[0]), float(position[1]), float(position[2])
    o.x, o.y, o.z, o.w = (float(v) for v in quaternion)
    return pose


def joint_dict(joint_state: JointState, field_name: str = "joints") -> dict[str, float]:
    """sensor_msgs/JointState -> {name: position}
    (grasp_quality.model.configuration.joints_from_lists).

    Raises GraspInputError naming `field_name` when there are more than MAX_JOINTS names or
    positions (checked on the lengths alone, before any list is built), names and positions
    differ in length, or a name is empty, too long or repeated. velocity and effort are ignored.
    """
    n_names, n_positions = len(joint_state.name), len(joint_state.position)
    try:
        validate.joint_counts(n_names, n_positions, field_name)  # the message's own fields
    except GraspInputError as exc:
        if n_names != n_positions and max(n_names, n_positions) <= MAX_JOINTS:
            raise GraspInputError(f"{exc} (names {validate.excerpt(joint_state.name)})") from None
        raise
    names, positions = list(joint_state.name), [float(v) for v in joint_state.position]
    try:
        return joints_from_lists(names, positions)
    except GraspInputError as exc:
        raise GraspInputError(f"{field_name}.name: {exc}") from None


def request_inputs(request: EvaluateGrasp.Request | GraspRequest) -> GraspInputs:
    """EvaluateGrasp.Request (or GraspRequest) -> GraspInputs, request defaults applied."""
    position, quaternion = pose_arrays(request.hand_pose)
    edges = int(request.cone_edges)
    if edges:
        validate.cone_edges(edges, capped=True)
    return GraspInputs(
        hand=request.hand or DEFAULT_HAND,
        object=request.object or DEFAULT_OBJECT,
        position=position,
        quaternion=quaternion,
        joints=joint_dict(request.joints, "joints"),
        close=not request.as_given,
        cone_edges=edges or None,
    )


def topic_inputs(
    pose: Pose,
    joint_state: JointState,
    hand: str,
    object_id: str,
    *,
    close: bool,
    hand_model: Hand | None = None,
    ignore_unknown: bool = False,
) -> GraspInputs:
    """Inputs for the topic path: the latest hand pose (geometry_msgs/Pose) and measured
    joint_states.

    A measured joint state usually lists every joint of the hand. With `hand_model` (the core
    Hand) given, joints the caller cannot set are left out: fixed joints always, and the closing
    and coupled (mimic) joints when `close` (the fingers are closed from open; evaluated as
    given, a distal joint that broke away keeps its measured value). Names the hand does not
    have are kept, so the engine reports them; with `ignore_unknown` they are left out too and
    listed, in the message's order, in the result's `ignored` (a robot's joint_states also
    carries its arm's joints).
    """
    position, quaternion = pose_arrays(pose)
    joints = joint_dict(joint_state, "joint_states")
    ignored = []
    if hand_model is not None:
        settable = set(hand_model.caller_joints(as_given=not close))
        keep = {}
        for name, value in joints.items():
            if name not in hand_model.joints:
                if ignore_unknown:
                    ignored.append(name)
                    continue
            elif name not in settable:
                continue
            keep[name] = value
        joints = keep
    return GraspInputs(
        hand=hand,
        object=object_id,
        position=position,
        quaternion=quaternion,
        joints=joints,
        close=close,
        ignored=tuple(ignored),
    )


# ---------------------------------------------------------------------------------------------
# core results -> messages


def pose_msg(matrix: ArrayLike) -> Pose:
    """(4, 4) homogeneous matrix -> geometry_msgs/Pose (quaternion with w >= 0, by the core's
    matrix_to_quaternion)."""
    T = np.asarray(matrix, dtype=float)
    return pose_from_arrays(T[:3, 3], matrix_to_quaternion(T[:3, :3]) + 0.0)  # no -0.0


def joint_state_msg(joints: Mapping[str, float], stamp: Time | None = None) -> JointState:
    """{name: value} -> sensor_msgs/JointState (the mapping's order)."""
    msg = JointState()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.name = [str(n) for n in joints]
    msg.position = [float(v) for v in joints.values()]
    return msg


def contact_msg(patch: ContactPatch, cone_edges: int) -> Contact:
    """A core ContactPatch -> grasp_quality_msgs/Contact, with its friction pyramid edges.

    Edges are `friction_cone_edges` of the patch normal at every vertex (vertex-major). A
    frictionless patch has one edge per vertex, its normal (Contact.msg: edges_per_vertex 1).
    """
    vertices = np.asarray(patch.vertices, dtype=float).reshape(-1, 3)
    normal = np.asarray(patch.normal, dtype=float)
    mu = float(patch.mu)
    msg = Contact(link=str(patch.link), friction=mu)
    try:
        msg.type = CONTACT_TYPES[patch.type]
    except KeyError:
        raise GraspInputError(
            f"contact on {patch.link}: unknown patch type {patch.type!r}"
        ) from None
    msg.vertices = [Point(x=x, y=y, z=z) for x, y, z in vertices.tolist()]  # floats as given
    position = getattr(patch, "position", None)
    msg.position = point_msg(vertices.mean(axis=0) if position is None else position)
    msg.normal = vector_msg(normal)
    if patch.transmits_friction:
        msg.edges_per_vertex = int(cone_edges)
        edges = patch.cone_edges(int(cone_edges)).reshape(-1, 3)
    else:
        msg.edges_per_vertex = 1
        edges = np.repeat(normal[None] / np.linalg.norm(normal), len(vertices), axis=0)
    msg.cone_edges = [Vector3(x=x, y=y, z=z) for x, y, z in edges.tolist()]
    return msg


def quality_msg(
    evaluation: GraspEvaluation, frame_id: str, stamp: Time | None = None
) -> GraspQuality:
    """GraspEvaluation -> grasp_quality_msgs/GraspQuality.

    header.frame_id: `frame_id` (the object frame); header.stamp: `stamp` (the time of the
    evaluated input). A pose in collision (status 'collision') has no contacts and no quality:
    force_closure false, epsilon and volume 0, reason = the evaluation's message.
    """
    ev = evaluation
    msg = GraspQuality(hand=str(ev.hand), object=str(ev.object), status=str(ev.status))
    msg.status_code = STATUS_CODES[Status(ev.status)]
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.hand_pose = pose_msg(ev.pose)
    msg.joint_state = joint_state_msg(ev.joints, stamp)
    edges = int(getattr(ev, "cone_edges", 0) or DEFAULT_CONE_EDGES)
    msg.cone_edges = edges
    msg.contacts = [contact_msg(p, edges) for p in ev.patches]
    msg.dropped = [f"{d.link}: {d.reason}" for d in ev.dropped]
    origin = getattr(ev, "torque_origin", None)
    msg.torque_origin = point_msg(np.zeros(3) if origin is None else origin)
    msg.max_radius = float(getattr(ev, "max_radius", 0.0) or 0.0)
    timings = getattr(ev, "timings", None) or {}
    msg.compute_time = float(sum(timings.values()))
    q = ev.quality
    if q is None:
        msg.reason = str(ev.message)
        return msg
    msg.force_closure = bool(q.force_closure)
    msg.epsilon = float(q.epsilon)
    msg.volume = float(q.volume)
    msg.reason = str(q.reason)
    if q.worst_wrench is not None:
        # the hull's wrench is (force, torque / r); worst_wrench in N and N m: torque times r
        w = np.asarray(q.worst_wrench, dtype=float)
        msg.worst_wrench.force = vector_msg(w[:3])
        msg.worst_wrench.torque = vector_msg(w[3:] * msg.max_radius)
        msg.worst_wrench_torque_over_r.force = vector_msg(w[:3])
        msg.worst_wrench_torque_over_r.torque = vector_msg(w[3:])
    return msg


def fill_response(
    response: EvaluateGrasp.Response,
    evaluation: GraspEvaluation,
    frame_id: str,
    stamp: Time | None = None,
) -> EvaluateGrasp.Response:
    """Fill an EvaluateGrasp response from an evaluation; returns the response.

    success is true when the configuration was evaluated (force closure or not), false when the
    hand pose is in collision; message is the engine's one-line summary (or why in collision).
    """
    response.quality = quality_msg(evaluation, frame_id, stamp)
    response.success = evaluation.status == Status.OK
    response.message = str(evaluation.message)
    response.epsilon = response.quality.epsilon
    response.volume = response.quality.volume
    response.force_closure = response.quality.force_closure
    return response


def error_response(response: EvaluateGrasp.Response, message: str) -> EvaluateGrasp.Response:
    """An EvaluateGrasp response for a refused request: success false, `message` (at most
    MAX_MESSAGE_LENGTH characters); returns it."""
    response.success = False
    response.message = validate.clamp(str(message), MAX_MESSAGE_LENGTH)
    response.epsilon = 0.0
    response.volume = 0.0
    response.force_closure = False
    return response


#: shape_msgs/SolidPrimitive type -> grasp_quality.model.objects.primitive_mesh kind
PRIMITIVE_KINDS = {1: "box", 2: "sphere", 3: "cylinder"}


def registration_mesh(request: object) -> tuple[np.ndarray, np.ndarray, str]:
    """RegisterObject.Request -> (vertices (n, 3) m, faces (m, 3), which field they came from):
    the mesh when it has triangles, else the primitive (BOX, SPHERE, CYLINDER). GraspInputError
    naming the field (more triangles than MAX_OBJECT_TRIANGLES are refused unread)."""
    mesh = request.mesh
    if len(mesh.triangles):
        if len(mesh.triangles) > MAX_OBJECT_TRIANGLES:
            raise GraspInputError(
                f"mesh: {len(mesh.triangles)} triangles is more than {MAX_OBJECT_TRIANGLES} "
                f"(decimate it)"
            )
        vertices = np.array([(v.x, v.y, v.z) for v in mesh.vertices], dtype=float).reshape(-1, 3)
        faces = np.array([tuple(t.vertex_indices) for t in mesh.triangles], dtype=np.int64).reshape(
            -1, 3
        )
        return vertices, faces, "mesh"
    if len(mesh.vertices):
        raise GraspInputError(
            f"mesh: {len(mesh.vertices)} vertices but no triangles (send its triangles, or an "
            "empty mesh and a primitive)"
        )
    kind = PRIMITIVE_KINDS.get(int(request.primitive.type))
    if kind is None:
        raise GraspInputError(
            f"mesh has no triangles and primitive.type {request.primitive.type} is not "
            f"BOX (1), SPHERE (2) or CYLINDER (3)"
        )
    vertices, faces = primitive_mesh(kind, list(request.primitive.dimensions))
    return vertices, faces, f"primitive ({kind})"


def registration_digest(request: object, vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """16 bytes that identify what a RegisterObject.Request registers: its id, material, mass
    and `registration_mesh` arrays (equal digests: the same object)."""
    h = hashlib.blake2b(digest_size=16)
    for part in (str(request.id), str(request.material), float(request.mass).hex()):
        h.update(part.encode("utf-8", "surrogatepass") + b"\0")
    for a, dtype in ((vertices, np.float64), (faces, np.int64)):
        a = np.ascontiguousarray(a, dtype=dtype)
        h.update(str(a.shape).encode() + a.tobytes())
    return h.digest()


def registered_object(
    request: object,
    friction_table: object = None,
    mesh: tuple[np.ndarray, np.ndarray, str] | None = None,
) -> GraspObject:
    """RegisterObject.Request -> a checked GraspObject (grasp_quality.model.objects) from its
    `registration_mesh` (given as `mesh`, or read here). GraspInputError naming the field."""
    vertices, faces, where = registration_mesh(request) if mesh is None else mesh
    return object_from_mesh(
        request.id,
        vertices,
        faces,
        request.material,
        request.mass,
        friction_table=friction_table,
        where=f"register_object {where}",
    )


def point_msg(v: ArrayLike) -> Point:
    """A 3-vector -> geometry_msgs/Point."""
    return Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def vector_msg(v: ArrayLike) -> Vector3:
    """A 3-vector -> geometry_msgs/Vector3."""
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


# ---------------------------------------------------------------------------------------------
# measures beyond the paper (issue 13): small, self-contained additions


def measure_request_of(request: EvaluateGrasp.Request | GraspRequest) -> MeasureRequest:
    """EvaluateGrasp.Request (or GraspRequest) -> a validated
    grasp_quality.wrench_space.measures.MeasureRequest (GraspInputError naming the field)."""
    from grasp_quality.wrench_space.measures import measure_request

    g = request.gravity_direction
    return measure_request(
        list(request.measures),
        gravity_direction=[g.x, g.y, g.z],
        task_wrenches=[
            [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]
            for w in request.task_wrenches
        ],
        samples=int(request.samples),
        translation_sigma=float(request.translation_sigma),
        rotation_sigma=float(request.rotation_sigma),
        friction_sigma=float(request.friction_sigma),
        seed=int(request.seed),
    )


def set_measure_fields(
    request: EvaluateGrasp.Request | GraspRequest, measures: MeasureRequest, contact_model: str
) -> EvaluateGrasp.Request | GraspRequest:
    """Set the measure fields of `request` (an EvaluateGrasp.Request or a GraspRequest: the
    same fields) from a validated MeasureRequest (the inverse of `measure_request_of`; a search
    sends its configured measures with every point and records them)."""
    request.measures = [str(n) for n in measures.names]
    request.contact_model = str(contact_model)
    g = measures.gravity_direction
    g = (0.0, 0.0, 0.0) if g is None else g
    request.gravity_direction.x, request.gravity_direction.y, request.gravity_direction.z = (
        float(v) for v in g
    )
    if measures.task_wrenches is not None:
        request.task_wrenches = [
            Wrench(force=vector_msg(w[:3]), torque=vector_msg(w[3:]))
            for w in measures.task_wrenches
        ]
    request.samples = int(measures.samples)
    request.translation_sigma = float(measures.translation_sigma)
    request.rotation_sigma = float(measures.rotation_sigma)
    request.friction_sigma = float(measures.friction_sigma)
    request.seed = int(measures.seed)
    return request


def measured_call(
    inputs: GraspInputs, engine: Engine, measure_request: MeasureRequest, contact_model: str
) -> MeasuredEvaluation:
    """`GraspInputs` evaluated with its measures (grasp_quality.robustness.evaluate_measured)."""
    from grasp_quality.robustness import evaluate_measured

    return evaluate_measured(
        engine,
        inputs.hand,
        inputs.object,
        inputs.position,
        inputs.quaternion,
        inputs.joints,
        close=inputs.close,
        cone_edges=inputs.cone_edges,
        contact_model=contact_model,
        request=measure_request,
    )


def measure_msgs(measures: Mapping[str, MeasureValue]) -> list[Measure]:
    """{name: MeasureValue} -> [grasp_quality_msgs/Measure] in order."""
    from grasp_quality_msgs.msg import Measure

    return [
        Measure(name=m.name, value=float(m.value), unit=m.unit, note=m.note)
        for m in measures.values()
    ]


def add_measures(
    quality: GraspQuality, evaluation: GraspEvaluation, measures: Mapping[str, MeasureValue]
) -> GraspQuality:
    """Set GraspQuality.contact_model and .measures from an evaluation and its measures;
    returns the message."""
    quality.contact_model = str(getattr(evaluation, "contact_model", "") or "hard")
    quality.measures = measure_msgs(measures)
    return quality
