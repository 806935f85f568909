# One grid point of a grasp search: where the hand was, and what the evaluation gave.

uint8 EVALUATED=0                 # status_code: a server scored it
uint8 COLLISION=1                 # status_code: the open hand penetrates the object
uint8 ERROR=2                     # status_code: refused, or no server answered

std_msgs/Header header            # frame_id: the object frame; stamp: when the answer arrived
uint32 index                      # flat index of the grid point (optimize: the evaluation's
                                  # number in the run), 0 .. total - 1
string[] coordinates              # names of the varied pose coordinates, e.g. ["y", "z"]
float64[] values                  # their values at this point (metres or radians), same order
geometry_msgs/Pose hand_pose      # the hand base link's pose in the object frame
string status                     # "evaluated", "collision" (skipped by the pre-check) or "error"
uint8 status_code                 # the same as a constant: EVALUATED, COLLISION or ERROR
string message                    # the error or pre-check message ("" when evaluated)
string server                     # name of the evaluate_grasp service that answered
string strategy                   # how the point was chosen: "grid" or "optimize"
uint32 iteration                  # grid: 0; optimize: the generation (0: the first)
GraspRequest request              # what was asked
GraspQuality quality              # the full result (empty unless status is "evaluated")
