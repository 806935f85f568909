rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 3190828020
  files:
  - duration:
      nanoseconds: 3190828020
    message_count: 128
    path: paper_grid.mcap
    starting_time:
      nanoseconds_since_epoch: 1797859011590252087
  message_count: 128
  relative_file_paths:
  - paper_grid.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1797859011590252087
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 16
    topic_metadata:
      name: /search_progress
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: grasp_quality_msgs/msg/SearchProgress
      type_description_hash: 
        RIHS01_54376ff04e012701e5599d0f30c7b9eee180c157832fa436c0e497c56438ed5b
  - message_count: 105
    topic_metadata:
      name: /search_records
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: grasp_quality_msgs/msg/SearchRecord
      type_description_hash: 
        RIHS01_8d5b7d26e7ea118bee500f07488c3bb95d1bdd9dd98cc29f7ef0193a680e599b
  - message_count: 7
    topic_metadata:
      name: /best_grasp
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1
        durability: transient_local
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: grasp_quality_msgs/msg/SearchRecord
      type_description_hash: 
        RIHS01_8d5b7d26e7ea118bee500f07488c3bb95d1bdd9dd98cc29f7ef0193a680e599b
  version: 9
