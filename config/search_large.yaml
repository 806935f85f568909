# grasp_search: the paper's grid search on the larger grid its 82 valid positions call for.
#
#   ros2 run grasp_quality_node grasp_search --ros-args --params-file config/search_large.yaml
#   ros2 launch grasp_quality_node search.launch.xml \
#       params_file:=$(ros2 pkg prefix grasp_quality_node)/share/grasp_quality_node/config/search_large.yaml
#
# Everything as config/search.yaml (the palm flat against the handset's +x side face, spread 0,
# 15 mm steps in y and z; see there for the frames and the base pose) except the grid's extent:
# y -150..150 mm and z -90..90 mm, 21 x 13 = 273 points. The paper reports 82 valid (collision
# free) positions and does not give its grid's extent. On config/search.yaml's grid (105 points
# over the side face) our Barrett hand is clear of the handset at 25 points, and so is a rebuild
# of GraspIt's own Barrett (its DH table and link meshes), on our handset and on GraspIt's; on
# this larger grid that rebuild is clear at 88 to 91 points and our hand at 91, most of them with
# the hand past the handset's ends (y < -105 mm or y > 93 mm), where the fingers close on
# nothing or on the handset's end. So the paper's grid was larger than the side face, not its
# hand different from ours. test/core/test_search.py checks the count against the models.
/**/grasp_search:
  ros__parameters:
    hand: barrett
    object: phone
    object_frame: object
    base_position: [0.02805, 0.0, 0.0]          # m, hand base link (palm) in the object frame
    base_orientation: [0.5, -0.5, -0.5, 0.5]    # (x, y, z, w), fixed
    grid.coordinates: ["y", "z"]                # quoted: rcl reads a bare y as true (YAML 1.1)
    grid.minimum: [-0.15, -0.09]                # m, offsets from base_position
    grid.maximum: [0.15, 0.09]
    grid.step: [0.015, 0.015]
    grid.frame: object
    strategy: grid                              # grid: every grid point (the paper's);
                                                # optimize: differential evolution within the
                                                # grid's minimum and maximum (or optimize.*:
                                                # coordinates, minimum, maximum, which may also
                                                # name roll, pitch, yaw and spread)
    evaluations: 105                            # optimize: points proposed in all
    seed: 0                                     # optimize: the same seed, the same points
    objective: epsilon                          # optimize: the measure maximised (or volume)
    joint_names: [spread]
    joint_positions: [0.0]
    close_fingers: true
    cone_edges: 0
    precheck: true
    contact_tolerance: 0.0001
    # services: [evaluate_grasp]                # left to the launch arguments
    in_flight: 2
    request_timeout: 30.0
    retries: 3
    server_wait: 30.0
    # bag_path: ""
    materials_file: ""
