rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 3200001000
  files:
  - duration:
      nanoseconds: 3200001000
    message_count: 33
    path: barrett_phone_approach.mcap
    starting_time:
      nanoseconds_since_epoch: 1000000000000
  message_count: 33
  relative_file_paths:
  - barrett_phone_approach.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 9
    topic_metadata:
      name: /joint_states
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 8
    topic_metadata:
      name: /hand_pose
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 16
    topic_metadata:
      name: /grasp_quality
      offered_qos_profiles: []
      serialization_format: cdr
      type: grasp_quality_msgs/msg/GraspQuality
      type_description_hash: 
        RIHS01_159456f029b983996d628ede7f284dfe39441a022655687dd68482a460e0a1f6
  version: 9
