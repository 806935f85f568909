# The fields of one EvaluateGrasp request, as a message: what a search sent for one grid point
# (recorded beside the answer). Field meanings as in srv/EvaluateGrasp.

string hand                       # installed hand id
string object                     # installed object id
geometry_msgs/Pose hand_pose      # the hand base link's pose in the object frame, metres
sensor_msgs/JointState joints     # joints the caller set, by name
bool as_given                     # true: joints evaluated as given; false: fingers closed
uint32 cone_edges                 # sides of the friction pyramids (0: the server's default)
# measures beyond the paper, as in srv/EvaluateGrasp
string[] measures
string contact_model
geometry_msgs/Vector3 gravity_direction
geometry_msgs/Wrench[] task_wrenches
uint32 samples
float64 translation_sigma
float64 rotation_sigma
float64 friction_sigma
uint32 seed
