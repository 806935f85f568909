# Parameters of the grasp_analyzer node (src/grasp_quality_node/grasp_quality_node/analyzer.py).
#
#   grasp_analyzer --ros-args --params-file config/analyzer.yaml
#   ros2 launch grasp_quality_node analyzer.launch.xml          (uses this file, installed)
#
# "/**/grasp_analyzer" applies to a node named grasp_analyzer in any namespace (several servers).
# hand, object, object_frame, close_fingers and ignore_unknown_joints may also be changed at
# runtime (ros2 param set); an unknown hand or object id is rejected and the old one kept.
/**/grasp_analyzer:
  ros__parameters:
    # topic path (hand_pose + joint_states -> grasp_quality, closed_joint_states, grasp_markers)
    hand: barrett               # installed hand id (src/hand_description/hands/<id>/)
    object: phone               # installed object id (src/hand_description/objects/<id>/)
    object_frame: object        # frame id of the object frame: hand_pose must be in it (or empty)
    close_fingers: true         # true: close the fingers as in the paper; false: evaluate the
                                # measured joint_states as given
    # left to the launch argument (set before this file: a value here wins over it):
    # ignore_unknown_joints: false  # false: joint_states naming a joint the hand lacks is an error
                                # (warned, not evaluated); true: such joints are left out with
                                # one warning naming them (a robot's /joint_states with its arm)
    max_rate: 10.0              # at most this many topic evaluations per second (Hz)
    # engine (read at start; also the evaluate_grasp service's defaults)
    materials_file: ""          # friction table YAML; "": the installed config/materials.yaml
    cone_edges: 8               # sides of the friction pyramids; a request's cone_edges 0 means this
    contact_tolerance: 0.0001   # metres: a link this close to the object is in contact
    contact_smooth_angle: 0.3490658503988659  # rad (20 deg): contact regions (README)
    # extra model roots, each holding hands/<id>/ and objects/<id>/, searched before the
    # installed models (requests still name models by id only), e.g. [/home/me/models]
    # model_paths: []
