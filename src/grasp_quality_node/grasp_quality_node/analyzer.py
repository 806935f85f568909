"""The `grasp_analyzer` node: live grasp quality of a streamed hand pose, and the evaluate_grasp
service, both served by one `grasp_quality.engine.Engine`.

    ros2 run grasp_quality_node grasp_analyzer --ros-args --params-file config/analyzer.yaml

Topics and services (relative names: push the node into a namespace to run several):

* subscribes ``hand_pose`` (geometry_msgs/PoseStamped: the hand base link's pose in the object
  frame; frame_id must be ``object_frame`` or empty: a pose in another frame is warned about and
  refused, and the last pose is dropped with it, so nothing stale is re-evaluated and the markers
  are deleted)
  and ``joint_states`` (sensor_msgs/JointState: the measured joints; joints the caller cannot set
  are left out, see convert.topic_inputs; names the hand lacks are an error, or, with
  ``ignore_unknown_joints`` true, left out with one warning naming them, as a robot's
  /joint_states also carries its arm's joints; a joint state of more than MAX_JOINTS names or
  positions is refused with one warning before anything is built from it, and drops the last
  joint state; a message on either topic of more than MAX_TOPIC_MESSAGE_BYTES is refused the
  same way before it is deserialized);
* evaluates the latest (pose, joint state) pair at most ``max_rate`` times a second, and only when
  it differs from the last evaluated pair (a new stamp, pose or joint values) or a parameter
  changed; the callbacks mark new input, so an unchanged pair costs the timer nothing. The timer
  runs on the steady clock: rate limiting is the same with ``use_sim_time`` true (outputs then
  carry simulated stamps when the input has none); the outputs carry the pose's stamp (the joint
  state's if the pose has none);
* publishes ``grasp_quality`` (grasp_quality_msgs/GraspQuality), ``closed_joint_states``
  (sensor_msgs/JointState: every movable joint after closing, for robot_state_publisher / RViz)
  and ``grasp_markers`` (visualization_msgs/MarkerArray, see markers.py; computed only while
  someone subscribes, since the four hull slices cost more than the evaluation);
* serves ``evaluate_grasp`` (grasp_quality_msgs/srv/EvaluateGrasp) for any installed hand and
  object named in the request;
* serves ``register_object`` (grasp_quality_msgs/srv/RegisterObject): an object sent at runtime
  (a mesh, or a box / sphere / cylinder), checked as an object file is, held in this process's
  model registry (grasp_quality.model.registry.register_object) and from then on usable by
  evaluate_grasp, the topic path (parameter ``object``) and searches served by this analyzer
  like an installed object. An installed id is refused; at most MAX_REGISTERED_OBJECTS are
  held, the oldest registration dropped when one more comes. The same request again (the same id,
  material, mass and mesh: a client's resend after a slow answer, a perception stack's periodic
  update of an object that did not change) is answered at once from the object held, which
  becomes the newest.

Bad input never stops the node. On the service a bad request (unknown hand or object, NaN in the
pose, a non-unit quaternion, unknown joints, joint values out of limits, names and positions of
different lengths) or a pose in collision is answered with success false and a message naming the
problem; on the topic path it is logged as one warning, no grasp_quality or closed_joint_states
is published, and the markers of the last good evaluation are deleted (once: they no longer
apply). Requests name installed models by id only (grasp_quality.model.registry refuses anything
else), never a path.

Parameters (PARAMETERS below, config/analyzer.yaml) are read at start; ``hand``, ``object``,
``object_frame``, ``close_fingers``, ``ignore_unknown_joints`` and the topic path's
``measures``, ``contact_model`` and ``gravity_direction`` may change at runtime (ros2 param
set, or a SetParameters call). A new ``hand`` or ``object`` is loaded before it is accepted: an
unknown id is rejected with the reason and the parameter keeps its value. ``object_frame`` must be
1 to MAX_FRAME_ID_LENGTH characters, at start and at runtime. A measure parameter must be a
usable value on its own when it changes; the three together must fit at start (a
``gravity_resistance`` needs a direction), and while a change in steps leaves them apart each
input is refused with a warning naming them.

Every message that quotes input (ids, joint names, frame ids) quotes at most a short, marked
excerpt (grasp_quality.validate.excerpt), and every warning and error answer is at most
MAX_MESSAGE_LENGTH characters.

No algorithm lives here: every callback converts messages (convert.py), calls Engine.evaluate
and publishes the conversions of its result.
"""

from __future__ import annotations

import ctypes
import functools
import sys
import traceback

import rclpy
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from grasp_quality import validate
from grasp_quality.defaults import (
    DEFAULT_CONE_EDGES,
    DEFAULT_HAND,
    DEFAULT_OBJECT,
    MAX_CONE_EDGES,
    MAX_JOINTS,
    MAX_MESSAGE_LENGTH,
    MAX_RATE_RANGE,
    MAX_TOPIC_MESSAGE_BYTES,
    MIN_CONE_EDGES,
)
from grasp_quality.errors import GraspInputError
from grasp_quality.model import registry
from grasp_quality.status import Status
from grasp_quality.wrench_space.slices import standard_slices
from grasp_quality_msgs.msg import GraspQuality
from grasp_quality_msgs.srv import EvaluateGrasp, RegisterObject

from . import convert, markers, params, startup
from .params import ConfigError

NODE_NAME = "grasp_analyzer"

#: Parameters: name -> (default, read_only, description), declared by params.declare (a default
#: of None is a string array without a default; unset means empty).
PARAMETERS = {
    "hand": (DEFAULT_HAND, False, "installed hand id evaluated on the topic path"),
    "object": (DEFAULT_OBJECT, False, "installed object id evaluated on the topic path"),
    "object_frame": (
        "object",
        False,
        "frame id of the object frame: hand_pose must be in it; outputs carry it",
    ),
    "cone_edges": (
        DEFAULT_CONE_EDGES,
        True,
        f"default sides of the friction pyramids "
        f"({MIN_CONE_EDGES} to {MAX_CONE_EDGES}); a request's "
        "cone_edges 0 means this",
        (MIN_CONE_EDGES, MAX_CONE_EDGES),
    ),
    "close_fingers": (
        True,
        False,
        "topic path: true closes the fingers as in the paper, false "
        "evaluates the measured joints as given",
    ),
    "ignore_unknown_joints": (
        False,
        False,
        "topic path: false refuses joint_states naming joints the hand "
        "lacks; true leaves them out (one warning naming them), e.g. a "
        "robot's /joint_states with its arm joints",
    ),
    "max_rate": (
        10.0,
        True,
        "topic path: at most this many evaluations per second (Hz)",
        MAX_RATE_RANGE,
    ),
    "measures": (
        None,
        False,
        "topic path: measure names (README, Measures) published in grasp_quality.measures; "
        "unset or empty: epsilon_l1 and volume_l1",
    ),
    "contact_model": ("hard", False, "topic path: 'hard' (the paper's) or 'soft' contacts"),
    "gravity_direction": (
        [0.0, 0.0, 0.0],
        False,
        "topic path: gravity direction in the object frame for gravity_resistance (zero: none)",
    ),
    **params.ENGINE_PARAMETERS,  # materials_file, contact_tolerance, model_paths
}
#: the topic path's measure parameters (each checked when it changes; together at start, per input)
MEASURE_PARAMETERS = ("measures", "contact_model", "gravity_direction")


class GraspAnalyzer(Node):
    def __init__(self, **kwargs: object) -> None:
        super().__init__(NODE_NAME, **kwargs)
        params.declare(self, PARAMETERS)
        self.engine = self._make_engine()
        self._pose = None  # latest PoseStamped in the object frame
        self._joints = None  # latest JointState
        self._pose_key = self._joints_key = None  # what identifies each (see _mark_input)
        self._fresh = False  # the latest pair differs from the last evaluated one
        self._release = False  # bad input was seen: release the memory it took (_on_timer)
        self._last_warning = None
        self._ignored_joints = ()  # joint names last warned about as ignored
        self._tracker = markers.MarkerTracker()
        # id -> (digest of the request, friction table, object, message) of each registration
        self._registrations = {}

        self._pending_markers = None  # (evaluation, frame, stamp) whose markers nobody asked for
        # latched (transient local, depth 1): a late subscriber (RViz, Foxglove) gets the last
        self.quality_pub = self.create_publisher(GraspQuality, "grasp_quality", params.LATCHED_QOS)
        self.joints_pub = self.create_publisher(
            JointState, "closed_joint_states", params.LATCHED_QOS
        )
        self.markers_pub = self.create_publisher(MarkerArray, "grasp_markers", params.LATCHED_QOS)
        # depth 1: only the latest input matters; a deeper queue would make the outputs lag
        # behind a stream faster than max_rate
        # raw: a message's size is checked before it is turned into Python (_on_raw)
        self.create_subscription(PoseStamped, "hand_pose", self._on_pose_raw, 1, raw=True)
        self.create_subscription(JointState, "joint_states", self._on_joints_raw, 1, raw=True)
        self.create_service(
            EvaluateGrasp, "evaluate_grasp", self._on_evaluate, qos_profile=params.service_qos()
        )
        self.create_service(RegisterObject, "register_object", self._on_register)
        # the steady clock: ROS time stands still under use_sim_time without /clock, and a
        # simulated clock must not change how often the node may evaluate
        self.create_timer(
            1.0 / self.param("max_rate"),
            self._on_timer,
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self.get_logger().info(
            f"ready: hand '{self.param('hand')}', object '{self.param('object')}' in frame "
            f"'{self.param('object_frame')}', cone_edges {self.engine.cone_edges}, "
            f"close_fingers {self.param('close_fingers')}, ignore_unknown_joints "
            f"{self.param('ignore_unknown_joints')}, max_rate {self.param('max_rate')} Hz; "
            f"installed hands {', '.join(registry.hand_ids())}; "
            f"objects {', '.join(registry.object_ids())}"
        )

    # ---- set-up ---------------------------------------------------------------------------
    def param(self, name: str) -> object:
        """The current value of a declared parameter (an unset string array is [])."""
        return params.get(self, PARAMETERS, name)

    def _make_engine(self):
        rate = self.param("max_rate")
        try:
            validate.number(rate, "max_rate", positive=True)
        except GraspInputError:
            raise ConfigError(f"parameter max_rate: {rate} must be > 0 (Hz)") from None
        problem = self._object_frame_problem(self.param("object_frame"))
        if problem:
            raise ConfigError(problem)
        try:
            self._measure_settings({n: self.param(n) for n in MEASURE_PARAMETERS})
        except GraspInputError as exc:
            raise ConfigError(str(exc)) from None
        return params.make_engine(
            hand=self.param("hand"),
            object_id=self.param("object"),
            materials_file=self.param("materials_file"),
            model_paths=self.param("model_paths"),
            tolerance=self.param("contact_tolerance"),
            cone_edges=self.param("cone_edges"),
            smooth_angle=self.param("contact_smooth_angle"),
        )

    def _check_parameters(self, parameters):
        """Before a runtime change is applied: a new hand or object must load (engine.load, the
        same check as at start), an object_frame and each measure parameter must be usable;
        otherwise the change is rejected with the reason (at most MAX_MESSAGE_LENGTH
        characters) and the parameters keep their values."""
        new = {p.name: p.value for p in parameters}
        problem = None
        if "object_frame" in new:
            problem = self._object_frame_problem(new["object_frame"])
        if problem is None and any(n in new for n in MEASURE_PARAMETERS):
            problem = self._measure_problem(new)
        if problem:
            problem = validate.clamp(problem, MAX_MESSAGE_LENGTH)
            self.get_logger().warning(f"parameter change rejected: {problem}")
            return SetParametersResult(successful=False, reason=problem)
        if "hand" not in new and "object" not in new:
            return SetParametersResult(successful=True)
        hand = new.get("hand", self.param("hand"))
        obj = new.get("object", self.param("object"))
        try:
            self.engine.load(hand, obj)
        except Exception as exc:  # noqa: BLE001 - bad ids, and broken model files alike
            reason = validate.clamp(
                f"hand {validate.excerpt(hand)} / object {validate.excerpt(obj)} not loaded: {exc}",
                MAX_MESSAGE_LENGTH,
            )
            self.get_logger().warning(f"parameter change rejected: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    @staticmethod
    def _object_frame_problem(value):
        """Why `value` cannot be the object_frame (empty, too long, not a string), or None."""
        try:
            validate.frame_id(value, "parameter object_frame")
        except GraspInputError as exc:
            return str(exc)
        return None

    def _on_parameters_set(self, parameters):
        self._fresh = True  # re-evaluate the latest pair with the new settings
        self._ignored_joints = ()  # and warn again about joints it leaves out

    # ---- topic path -----------------------------------------------------------------------
    def _on_pose_raw(self, data):
        self._on_raw("pose", "hand_pose", PoseStamped, data, self._on_pose)

    def _on_joints_raw(self, data):
        self._on_raw("joints", "joint_states", JointState, data, self._on_joints)

    def _on_raw(self, kind, topic, msg_type, data, handle):
        """A serialized topic message: refused unread above MAX_TOPIC_MESSAGE_BYTES (turning a
        1M-name joint state into Python costs 0.2 s and 120 MB), else deserialized and handled."""
        if len(data) > MAX_TOPIC_MESSAGE_BYTES:
            self._refuse_input(
                kind,
                f"{topic}: a message of {len(data)} bytes, more than the {MAX_TOPIC_MESSAGE_BYTES} "
                f"one may have: refused unread, the last {topic} dropped",
            )
            return
        handle(deserialize_message(data, msg_type))

    def _on_pose(self, msg):
        frame = self.param("object_frame")
        if msg.header.frame_id and msg.header.frame_id != frame:
            self._refuse_input(
                "pose",
                f"hand_pose in frame {validate.excerpt(msg.header.frame_id, 60)}, expected the "
                f"object frame '{frame}' (no transform is done): pose refused, the last pose "
                f"dropped",
            )
            return
        p, q, s = msg.pose.position, msg.pose.orientation, msg.header.stamp
        self._mark_input("pose", msg, repr((s.sec, s.nanosec, p.x, p.y, p.z, q.x, q.y, q.z, q.w)))

    def _on_joints(self, msg):
        if len(msg.name) > MAX_JOINTS or len(msg.position) > MAX_JOINTS:
            self._refuse_input(
                "joints",
                f"joint_states: {len(msg.name)} names and {len(msg.position)} positions, at "
                f"most {MAX_JOINTS} joints are accepted: refused, the last joint state dropped",
            )
            return
        s = msg.header.stamp
        # positions as bytes: cheap for any length, and a NaN equals itself
        key = (s.sec, s.nanosec, tuple(msg.name), bytes(memoryview(msg.position)))
        self._mark_input("joints", msg, key)

    def _mark_input(self, kind, msg, key):
        """Keep `msg` as the latest pose or joint state; `key` identifies it (stamp and values):
        a message with a new key marks the pair as not yet evaluated. Keys are made here, once
        per message, so the timer never looks at the messages' contents."""
        if kind == "pose":
            self._pose, changed, self._pose_key = msg, key != self._pose_key, key
        else:
            self._joints, changed, self._joints_key = msg, key != self._joints_key, key
        self._fresh = self._fresh or changed
        self._release = self._release or self._last_warning is not None  # bad input replaced

    def _refuse_input(self, kind, text):
        """A pose or joint state that cannot be used: warn (once), drop the last one of its
        kind (a later message of the other kind must not re-evaluate a stale pair) and delete
        the markers, which no longer apply."""
        if kind == "pose":
            self._pose = self._pose_key = None
        else:
            self._joints = self._joints_key = None
        self._not_evaluated(text, self.param("object_frame"), self.get_clock().now().to_msg())

    def _release_freed_memory(self):
        """After bad input (often large): give the memory its messages took back to the system,
        at most once per timer tick. glibc keeps freed small blocks for reuse, so one refused
        request of 1M joint names would otherwise leave the server 47 MB larger."""
        if self._release:
            self._release = False
            release_freed_memory()

    def _on_timer(self):
        self._release_freed_memory()
        if self._pending_markers is not None and self.markers_pub.get_subscription_count():
            self._publish_markers(*self._pending_markers)  # a subscriber came: draw the last
        if not self._fresh or self._pose is None or self._joints is None:
            return
        self._fresh = False
        hand, obj, close = self.param("hand"), self.param("object"), self.param("close_fingers")
        frame = self.param("object_frame")
        stamp = self._input_stamp()
        try:
            inputs = convert.topic_inputs(
                self._pose.pose,
                self._joints,
                hand,
                obj,
                close=close,
                hand_model=self.engine.load(hand, obj)[0],
                ignore_unknown=self.param("ignore_unknown_joints"),
            )
            self._warn_ignored(inputs.ignored, hand)
            evaluation, measures = self._topic_measured(inputs)
        except GraspInputError as exc:
            self._not_evaluated(f"topic input not evaluated: {exc}", frame, stamp)
            return
        except Exception as exc:  # noqa: BLE001 - a core bug must not stop the node
            self._not_evaluated(
                f"topic input not evaluated: internal error "
                f"{type(exc).__name__}: {exc}\n" + traceback.format_exc(),
                frame,
                stamp,
            )
            return
        if evaluation.status != Status.OK:
            self._not_evaluated(f"topic input not evaluated: {evaluation.message}", frame, stamp)
            return
        try:
            quality, joints = (
                convert.add_measures(
                    convert.quality_msg(evaluation, frame, stamp), evaluation, measures
                ),
                convert.joint_state_msg(evaluation.joints, stamp),
            )
        except Exception as exc:  # noqa: BLE001 - a conversion bug must not stop the node
            self._not_evaluated(
                f"topic input not converted: internal error "
                f"{type(exc).__name__}: {exc}\n" + traceback.format_exc(),
                frame,
                stamp,
            )
            return
        self._last_warning = None
        self.quality_pub.publish(quality)
        self.joints_pub.publish(joints)
        if self.markers_pub.get_subscription_count() == 0:
            # the slices cost more than the evaluation: only on demand (the timer draws them
            # when a subscriber comes)
            self._pending_markers = (evaluation, frame, stamp, measures)
            return
        self._publish_markers(evaluation, frame, stamp, measures)

    def _publish_markers(self, evaluation, frame, stamp, measures=()):
        self._pending_markers = None
        try:
            slices = (
                standard_slices(evaluation.quality)
                if evaluation.quality.equations is not None
                else None
            )
            hand_model, object_model = self.engine.load(evaluation.hand, evaluation.object)
            found = markers.evaluation_markers(
                evaluation, frame, stamp, slices=slices, hand=hand_model, obj=object_model
            )
            found += markers.measure_markers(evaluation, measures, frame, stamp)
        except Exception as exc:  # noqa: BLE001
            self._warn(f"markers not published: {type(exc).__name__}: {exc}")
            self._clear_markers(frame, stamp)
            return
        self.markers_pub.publish(self._tracker.update(found, frame, stamp))

    def _topic_measured(self, inputs):
        """(evaluation, measures) of the topic path's inputs with the measure parameters
        (measures, contact_model, gravity_direction); GraspInputError naming the parameter."""
        request, model = self._measure_settings({n: self.param(n) for n in MEASURE_PARAMETERS})
        measured = convert.measured_call(inputs, self.engine, request, model)
        return measured.evaluation, measured.measures

    @staticmethod
    def _measure_settings(values):
        """(MeasureRequest, contact model) of the measure parameters' `values` {name: value as
        params.get gives it}; GraspInputError naming the parameters."""
        from grasp_quality.wrench_space.measures import measure_request

        try:
            request = measure_request(
                values["measures"], gravity_direction=values["gravity_direction"]
            )
            return request, validate.contact_model(values["contact_model"])
        except GraspInputError as exc:
            raise GraspInputError(
                f"parameters measures/contact_model/gravity_direction: {exc}"
            ) from None

    @staticmethod
    def _measure_problem(new):
        """Why one of the measure parameters changed in `new` {name: raw value} is no value
        the topic path can use (an unknown measure or contact model, a gravity_direction that
        is not 3 finite numbers), or None. Each is checked alone: their combination (a
        gravity_resistance needs a direction) is checked at start and with every input, so
        that they can be changed one at a time, in any order."""
        from grasp_quality.wrench_space.measures import measure_names, measure_request

        try:
            for name in MEASURE_PARAMETERS:
                if name not in new:
                    continue
                value = params.coerce(PARAMETERS, name, new[name])
                if name == "measures":
                    measure_names(value)
                elif name == "contact_model":
                    validate.contact_model(value)
                else:
                    measure_request((), gravity_direction=value)
        except (GraspInputError, ConfigError) as exc:
            return str(exc)
        return None

    def _not_evaluated(self, text, frame, stamp):
        """The latest input is bad or in collision: warn (once) and delete the markers of the
        last good evaluation, which no longer apply; nothing else is published."""
        self._release = True
        self._warn(text)
        self._clear_markers(frame, stamp)

    def _clear_markers(self, frame, stamp):
        """Delete every marker published so far (once: nothing is published when none is
        live)."""
        self._pending_markers = None
        if self._tracker.live:
            self.markers_pub.publish(self._tracker.clear(frame, stamp))

    def _warn_ignored(self, names, hand):
        """One warning per new set of joint names left out (ignore_unknown_joints); a stream
        carrying the same extra joints is not warned about again."""
        if names and tuple(names) != self._ignored_joints:
            self._ignored_joints = tuple(names)
            self.get_logger().warning(
                f"joint_states: ignoring joints hand '{hand}' does not have: "
                f"{validate.excerpt(', '.join(names), 200)} (ignore_unknown_joints)"
            )

    def _input_stamp(self):
        for msg in (self._pose, self._joints):
            if msg.header.stamp.sec or msg.header.stamp.nanosec:
                return msg.header.stamp
        return self.get_clock().now().to_msg()

    def _warn(self, text):
        """Log `text` as a warning once: an identical repeat (a stream of the same bad input)
        goes to the debug log. At most MAX_MESSAGE_LENGTH characters are logged."""
        text = validate.clamp(text, MAX_MESSAGE_LENGTH)
        if text == self._last_warning:
            self.get_logger().debug(text)
            return
        self._last_warning = text
        self.get_logger().warning(text)

    # ---- service --------------------------------------------------------------------------
    def _on_evaluate(self, request, response):
        try:
            evaluation = self._evaluate_request(request, response)
        except GraspInputError as exc:
            self._release = True
            self.get_logger().info(f"evaluate_grasp refused: {exc}")
            return convert.error_response(response, str(exc))
        except Exception as exc:  # noqa: BLE001 - a core bug must not stop the node
            self.get_logger().error("evaluate_grasp failed:\n" + traceback.format_exc())
            return convert.error_response(
                response, f"internal error: {type(exc).__name__}: {validate.clamp(str(exc), 500)}"
            )
        self.get_logger().debug(f"evaluate_grasp: {evaluation.message}")
        return response

    def _evaluate_request(self, request, response):
        """Evaluate one EvaluateGrasp request with its measures and fill `response`."""
        from grasp_quality import validate

        inputs = convert.request_inputs(request)
        wanted = convert.measure_request_of(request)
        model = validate.contact_model(request.contact_model)
        measured = convert.measured_call(inputs, self.engine, wanted, model)
        convert.fill_response(
            response,
            measured.evaluation,
            self.param("object_frame"),
            self.get_clock().now().to_msg(),
        )
        convert.add_measures(response.quality, measured.evaluation, measured.measures)
        response.measures = list(response.quality.measures)
        return measured.evaluation

    def _on_register(self, request, response):
        # the same request again (a client's resend after a slow answer, a perception stack's
        # periodic update of an unchanged object): the object already held, not checked again
        try:
            mesh = convert.registration_mesh(request)
            digest = convert.registration_digest(request, *mesh[:2])
            seen = self._registrations.get(request.id)
            if (
                seen is not None
                and seen[:2] == (digest, self.engine.friction)
                and registry.registered_object(request.id) is seen[2]
            ):
                registry.register_object(seen[2])  # the newest again, as a new registration
                response.success = True
                response.message = f"{seen[3]} (unchanged: the same request again)"
                return response
            obj = convert.registered_object(request, self.engine.friction, mesh)
            dropped = registry.register_object(obj)
        except GraspInputError as exc:
            self._release = True
            self.get_logger().info(f"register_object refused: {exc}")
            response.success = False
            response.message = validate.clamp(str(exc), MAX_MESSAGE_LENGTH)
            return response
        except Exception as exc:  # noqa: BLE001 - a core bug must not stop the node
            self.get_logger().error("register_object failed:\n" + traceback.format_exc())
            response.success = False
            response.message = f"internal error: {type(exc).__name__}: {exc}"
            return response
        self._fresh = True  # the topic path may be evaluating this id: evaluate again
        response.success = True
        what = (
            f"registered object '{obj.id}': {len(obj.mesh.faces)} triangles, "
            f"{obj.volume * 1e6:.4g} cm^3, {obj.mass:g} kg, material {obj.material}"
        )
        held = set(registry.registered_object_ids())
        self._registrations = {k: v for k, v in self._registrations.items() if k in held}
        self._registrations[obj.id] = (digest, self.engine.friction, obj, what)
        response.message = what + (f"; dropped the oldest: {', '.join(dropped)}" if dropped else "")
        self.get_logger().info(response.message)
        return response


@functools.cache
def _malloc_trim():
    """glibc's malloc_trim, or None (another C library)."""
    try:
        return ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):
        return None


def release_freed_memory() -> None:
    """Return the C heap's free memory to the system (glibc malloc_trim; a no-op elsewhere)."""
    trim = _malloc_trim()
    if trim is not None:
        trim(0)


def main(args: list[str] | None = None) -> int:
    text = params.help_text(args, __doc__, PARAMETERS)
    if text is not None:
        print(text)
        return 0
    profile = startup.init(args, bounded_memory=True)
    node = None
    code = 0
    try:
        node = GraspAnalyzer()
        startup.release()
        if profile is not None:
            node.get_logger().info(f"Fast DDS profile {profile} (history memory DYNAMIC)")
        rclpy.spin(node)
    except startup.INTERRUPTS as exc:
        if not startup.is_interrupt(exc):
            raise
    except ConfigError as exc:
        rclpy.logging.get_logger(NODE_NAME).fatal(f"cannot start: {exc}")
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
