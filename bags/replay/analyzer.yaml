# grasp_analyzer parameters the replay bag's expected answers were computed with
# (written by tools/make_replay_bag.py; test/ros/test_replay.py starts the analyzer
# with this file).
/**/grasp_analyzer:
  ros__parameters:
    hand: barrett
    object: phone
    object_frame: object
    close_fingers: false
    max_rate: 10.0
    cone_edges: 8
    contact_tolerance: 0.0001
    materials_file: ''
