"""Every default and limit of the suite, in one place (SI units, radians).

The core, the nodes, the command-line tools, the launch defaults and the tests import these
names; nothing else writes the numbers down.
"""

from __future__ import annotations

#: Sides of a friction pyramid when a caller gives none (the paper's figures use 8).
DEFAULT_CONE_EDGES = 8
#: A pyramid needs at least three sides to have an interior.
MIN_CONE_EDGES = 3
#: Largest pyramid an engine request may ask for. The 6-D hull's cost grows steeply with the
#: number of edges (palm-flat Barrett grasp: 8 edges 0.18 s, 16 edges 0.29 s, 24 edges 1.1 s,
#: 64 edges 52 s), and a request must not be able to wedge a server; at 16 sides the pyramid's
#: inscribed radius is within 2 % of the cone's (cos(pi/16)).
MAX_CONE_EDGES = 16

#: Contact distance tolerance, metres: a link this close to the object touches it; one
#: penetrating it deeper is in collision (the pre-check).
DEFAULT_CONTACT_TOLERANCE = 1e-4

#: Contact regions (contact/regions.py): object edges whose dihedral angle is at most this (rad,
#: 20 deg) are smooth, and one link's contacts on one smooth part of the object form one region
#: (a 32-sided cylinder has 11.25 deg edges, a 320-triangle icosphere about 14 deg; the paper's
#: handset has none below 72 deg). 0 turns regions off (every facet its own patch).
DEFAULT_SMOOTH_ANGLE = 0.3490658503988659
#: Most vertices of a curved region's outline (each is one point contact of Nguyen's
#: decomposition); largest smooth angle accepted (rad, 60 deg).
MAX_REGION_VERTICES = 8
MIN_REGION_VERTICES = 3
MAX_SMOOTH_ANGLE = 1.0471975511965976

#: |norm - 1| above this rejects a quaternion.
QUATERNION_NORM_TOL = 1e-6
#: Slack on joint limits (radians or metres); values within it are clipped to the limit.
JOINT_LIMIT_SLACK = 1e-9

#: The hand and object of a request that names none (srv/EvaluateGrasp.srv).
DEFAULT_HAND = "barrett"
DEFAULT_OBJECT = "phone"

#: Grids larger than this are refused (a typo in a step should not start a year-long search).
MAX_GRID_POINTS = 1_000_000

# ---- bounds on what one input may cost (issue 11) ----------------------------------------
#: Longest hand or object id. Ids become file names (<id>.urdf, <id>.yaml, at most 255 bytes on
#: common file systems): a longer id is refused before any path is built.
MAX_ID_LENGTH = 128
#: Most joints one request or joint_states message may name (a robot's /joint_states with its
#: arm and hand has tens); a larger message is refused before it is turned into a mapping.
MAX_JOINTS = 1024
#: Longest joint name accepted.
MAX_JOINT_NAME_LENGTH = 256
#: Longest frame id accepted (hand_pose's header.frame_id, the object_frame parameter).
MAX_FRAME_ID_LENGTH = 256
#: Largest serialized hand_pose or joint_states message the analyzer reads, bytes: a joint state
#: of MAX_JOINTS joints with names of MAX_JOINT_NAME_LENGTH, positions, velocities and efforts
#: takes about 300 kB. A larger one is refused before it is deserialized.
MAX_TOPIC_MESSAGE_BYTES = 512 * 1024
#: Largest |coordinate| of a hand base position, metres: objects are at most 10 m across
#: (model.objects.MAX_EXTENT_M), so a hand farther than this from the object frame's origin is
#: a unit or sign error (1e308 was accepted and answered "no contacts").
MAX_POSITION = 100.0
#: Characters of user input an error or log message quotes at most (validate.excerpt).
EXCERPT_LENGTH = 80
#: Longest error answer or warning a node sends or logs (validate.clamp): a safety net behind
#: the excerpts (a message names a field, a model file and the known ids: a few hundred).
MAX_MESSAGE_LENGTH = 2000

#: Largest model or config file (YAML, URDF) read, bytes; a larger file is refused unread.
MAX_MODEL_FILE_BYTES = 1_000_000
#: Most YAML aliases (*name) one file may use: a handful is normal; an alias "bomb" nests them
#: so that every level multiplies the size of the value.
MAX_YAML_ALIASES = 100
#: Deepest nesting of YAML collections in one file.
MAX_YAML_DEPTH = 32
#: Most values (scalars and collections) one YAML file may hold with its aliases expanded (the
#: shipped files hold a few hundred; an 8-line alias bomb holds 43 million).
MAX_YAML_NODES = 100_000
# ---- measures beyond the paper (wrench_space/measures, robustness.py) -----------------------
#: Contact models of a request: the paper's hard point contact, or a soft finger that also
#: applies a torsional moment about its normal (wrench_space/contact_models.py).
DEFAULT_CONTACT_MODEL = "hard"
#: Soft finger: radius a of the (assumed circular) contact patch of one point contact, metres.
#: The torsional friction limit is SOFT_TORSION_FACTOR * mu * a per unit normal force.
DEFAULT_SOFT_CONTACT_RADIUS = 5e-3
#: Uniform pressure over a disc of radius a: max torsion = (2/3) mu a f_n (Coulomb friction
#: integrated over the disc; Howe & Cutkosky 1996, eq. for the "uniform pressure" patch).
SOFT_TORSION_FACTOR = 2.0 / 3.0
#: Largest number of perturbed samples one request may ask for (each closes the fingers, finds
#: the contacts and hulls again: about 0.1 to 0.3 s each on the paper's grasps).
MAX_ROBUST_SAMPLES = 256
#: L-infinity: the exact Minkowski sum (pruned to hull vertices after every contact) is built
#: while the candidate sums of the next step stay at most this many; beyond it epsilon_linf comes
#: from support-function refinement (exact to LINF_EPSILON_RTOL) and volume_linf is estimated.
LINF_EXACT_CANDIDATES = 4000
#: epsilon_linf refinement stops when its upper and lower bounds differ by at most this (relative).
LINF_EPSILON_RTOL = 1e-9
#: epsilon_linf refinement gives up after this many rounds (the bounds are then reported).
LINF_MAX_ROUNDS = 500
#: Directions (antithetic pairs) of the volume_linf estimate, and its seed (fixed: the estimate is
#: a deterministic function of the contacts).
LINF_VOLUME_DIRECTIONS = 256
LINF_VOLUME_SEED = 20260101
#: volume_linf estimate: the space is first whitened (a linear map making the covariance of its
#: support points along LINF_WHITEN_DIRECTIONS directions the identity) LINF_WHITEN_ROUNDS times,
#: and the exactly hulled inner polytope of its ratio estimator holds the support points along
#: LINF_INNER_DIRECTIONS directions besides the origin and the edge wrenches.
LINF_WHITEN_ROUNDS = 2
LINF_WHITEN_DIRECTIONS = 64
LINF_INNER_DIRECTIONS = 512

#: Search strategies (grasp_quality.status.SearchStrategy): the grid by default (the paper's).
DEFAULT_STRATEGY = "grid"
#: The optimiser's budget when none is given: the paper's grid of config/search.yaml has 105
#: points.
DEFAULT_EVALUATIONS = 105
#: Budgets above this are refused (as MAX_GRID_POINTS for grids).
MAX_EVALUATIONS = 100_000
#: The optimiser's seed when none is given.
DEFAULT_SEED = 0
#: Measures of an answer a search can maximise (fields of grasp_quality_msgs/GraspQuality);
#: every name of the measure registry (wrench_space/measures/registry.py) is one too, read from
#: the answer's GraspQuality.measures (experiments.planner.objective_names).
OBJECTIVES = ("epsilon", "volume")
DEFAULT_OBJECTIVE = "epsilon"
#: The optimiser's score of a collision or a failed evaluation: below every measure (epsilon
#: and volume are >= 0, and 0 when not force closure).
FAILURE_SCORE = -1.0

#: Link colours (RGB in [0, 1]) when a grasp profile gives none (its `colors` and the fingers'
#: `color`): the palm and base link, finger k from FINGER_PALETTE (cycled; links light, the tip
#: link dark), any other link.
PALM_COLOR = (0.95, 0.85, 0.25)
FINGER_PALETTE = (
    (0.85, 0.30, 0.30),
    (0.25, 0.40, 0.85),
    (0.20, 0.65, 0.25),
    (0.70, 0.35, 0.80),
    (0.90, 0.55, 0.15),
)
DEFAULT_LINK_COLOR = (0.6, 0.6, 0.6)
#: A SearchGrasps goal (anyone on the network may send one) may ask for at most this many grid
#: points: the paper's grid has 105; 10,000 points at ~0.2 s each is half an hour on one server.
MAX_GOAL_GRID_POINTS = 10_000

#: Ranges the nodes declare in their parameter descriptors (inclusive): the analyzer's topic
#: rate in Hz and the contact tolerance in metres (a positive length up to 5 cm).
MAX_RATE_RANGE = (0.01, 1000.0)
CONTACT_TOLERANCE_RANGE = (1e-9, 0.05)

#: Objects registered at runtime (register_object): at most this many triangles each (the
#: shipped handset has 2,000; collision and contact cost grow with the triangles) ...
MAX_OBJECT_TRIANGLES = 100_000
#: ... and at most this many held at once: registering one more drops the oldest.
MAX_REGISTERED_OBJECTS = 16
#: Object mesh files: at most this many triangles (the first evaluation builds the mesh's
#: features: about 17 s and 1.1 GB at 330,000 triangles, 70 s and 4.2 GB at 1.3 million, in
#: which time the node answers nothing else)
MAX_OBJECT_FILE_TRIANGLES = 500_000
#: A closed body of an object mesh smaller than this fraction of its largest body's volume,
#: apart from every other body (a scan's speck), is refused: it would move the torque radius r
STRAY_BODY_VOLUME_FRACTION = 1e-3

#: How evaluate_wrenches builds the hull: "fast" (a perturbed hull whose nearest facet is made
#: exact from the original wrenches; falls back to "exact" when it cannot certify) or "exact"
#: (Qhull on the wrenches themselves, the reference).
QUALITY_METHODS = ("fast", "exact")
DEFAULT_QUALITY_METHOD = "fast"

#: Clients of the suite's services (grasp_quality_node.clients): seconds to spin after a
#: service or action server is first seen, before the first request (ROS 2's service discovery
#: race can lose the answer to a request sent at once) ...
DISCOVERY_SETTLE = 0.25
#: ... and seconds without an answer after which the same (idempotent) request is sent again.
SERVICE_RESEND_AFTER = 5.0

#: A search publishes its progress (search_progress, the action's feedback, and the bag's copy)
#: at most once per this many seconds while it runs, and always when it ends: a grid settles
#: hundreds of points a second in its pre-check, and a message per point cost the search node
#: more CPU than its records. Every record is still written and published at once.
PROGRESS_PERIOD = 0.1
