# The quality of one grasp: the hand configuration after closing, its contacts and the measures of
# the grasp wrench space (Miller & Allen 1999, section 3.3.2: sum of normal forces <= 1).
# The hull is built from wrenches (force, torque / r): force in newtons per unit total normal force,
# torque divided by the torque scale r (max_radius), so both parts share the unit of force (the
# paper's lambda = 1/r); epsilon and volume are measured in that space.

uint8 OK=0                        # status_code: evaluated (force closure or not)
uint8 COLLISION=1                 # status_code: the hand penetrates the object, not scored

std_msgs/Header header            # frame_id: the object frame; stamp: time of the evaluated input
string hand                       # installed hand id, e.g. "barrett"
string object                     # installed object id, e.g. "phone"
geometry_msgs/Pose hand_pose      # the hand base link's pose in the object frame, metres
sensor_msgs/JointState joint_state  # final value of every movable joint (radians or metres)

string status                     # "ok" (evaluated) or "collision" (hand penetrates the object)
uint8 status_code                 # the same as a constant: OK or COLLISION
string reason                     # why the grasp is not force closure ("" when it is)
Contact[] contacts                # contact patches, palm included
string[] dropped                  # unstable contacts dropped (vertex on edge or vertex), with why

bool force_closure                # the origin lies strictly inside the grasp wrench space
float64 epsilon                   # radius of the largest origin-centred ball in the hull (0 if not FC)
float64 volume                    # 6-D volume of the hull (0 when the wrenches span fewer than 6 dims)
# The wrench the grasp can apply least: epsilon times the outward unit normal of the hull facet
# nearest the origin. The hardest external disturbance to resist is its opposite. Zero if not FC.
geometry_msgs/Wrench worst_wrench # physical units per unit total normal force: force in N, torque
                                  # in N m about torque_origin (the hull's torque part times r)
geometry_msgs/Wrench worst_wrench_torque_over_r  # the same in the hull's space: force in N,
                                  # torque / r in N (as epsilon is measured)
geometry_msgs/Point torque_origin # torque origin, object frame (the object's centre of gravity)
float64 max_radius                # torque scale r, metres: largest distance from the torque origin
                                  # to an object vertex
uint32 cone_edges                 # m, sides of every friction pyramid
float64 compute_time              # seconds the engine spent on this evaluation

# Measures beyond the paper (EvaluateGrasp.measures; empty: epsilon_l1 and volume_l1)
string contact_model              # "hard" (point contacts, the paper's) or "soft" (torsion too)
Measure[] measures                # every computed measure, in the order asked
