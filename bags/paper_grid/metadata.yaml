rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 2406886182
  files:
  - duration:
      nanoseconds: 2406886182
    message_count: 138
    path: paper_grid.mcap
    starting_time:
      nanoseconds_since_epoch: 1797195653378906381
  message_count: 138
  relative_file_paths:
  - paper_grid.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1797195653378906381
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 105
    topic_metadata:
      name: /search_records
      offered_qos_profiles: []
      serialization_format: cdr
      type: grasp_quality_msgs/msg/SearchRecord
      type_description_hash: 
        RIHS01_661b636a3b2bae6cc0eddcc674edd9ef222f122fd1d444ebf6d0a9db3c8d5a56
  - message_count: 26
    topic_metadata:
      name: /search_progress
      offered_qos_profiles: []
      serialization_format: cdr
      type: grasp_quality_msgs/msg/SearchProgress
      type_description_hash: 
        RIHS01_54376ff04e012701e5599d0f30c7b9eee180c157832fa436c0e497c56438ed5b
  - message_count: 7
    topic_metadata:
      name: /best_grasp
      offered_qos_profiles: []
      serialization_format: cdr
      type: grasp_quality_msgs/msg/SearchRecord
      type_description_hash: 
        RIHS01_661b636a3b2bae6cc0eddcc674edd9ef222f122fd1d444ebf6d0a9db3c8d5a56
  version: 9
