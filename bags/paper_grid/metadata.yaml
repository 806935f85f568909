rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 5797192855
  files:
  - duration:
      nanoseconds: 5797192855
    message_count: 138
    path: paper_grid.mcap
    starting_time:
      nanoseconds_since_epoch: 1797445185244665599
  message_count: 138
  relative_file_paths:
  - paper_grid.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1797445185244665599
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 105
    topic_metadata:
      name: /search_records
      offered_qos_profiles: []
      serialization_format: cdr
      type: grasp_quality_msgs/msg/SearchRecord
      type_description_hash: 
        RIHS01_321ad76bbd6aad428bddac1b3ca5c26ee1eb163ee33e8862158588a98dfaaa3f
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
        RIHS01_321ad76bbd6aad428bddac1b3ca5c26ee1eb163ee33e8862158588a98dfaaa3f
  version: 9
