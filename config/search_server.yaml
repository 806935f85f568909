# grasp_search_server: the grasp search as the action `search_grasps`
# (grasp_quality_msgs/action/SearchGrasps).
#
#   ros2 run grasp_quality_node grasp_search_server --ros-args --params-file config/search_server.yaml
#   ros2 launch grasp_quality_node search_server.launch.xml
#   (needs one or more grasp_analyzer nodes serving evaluate_grasp)
#
# A goal gives the hand, object, base pose, grid, joints, cone_edges and bag path; these
# parameters are the server's for every goal (meanings as in config/search.yaml).
/**/grasp_search_server:
  ros__parameters:
    object_frame: object
    grid.frame: object                          # goal offsets along the object frame's axes
    close_fingers: true
    precheck: true
    contact_tolerance: 0.0001                   # m, the pre-check's (as the servers')
    # left to the launch arguments (set before this file: a value here wins over them):
    # services: [evaluate_grasp]
    in_flight: 2
    request_timeout: 30.0
    retries: 3
    server_wait: 30.0
    # bag_directory: bags                         # bags of goals with an empty bag_path
    materials_file: ""
    # model_paths: [/path/to/my_models]           # the servers' own model roots (or set
    #                                             # GRASP_QUALITY_MODEL_PATH for every node):
    #                                             # a goal's hand must load here too
