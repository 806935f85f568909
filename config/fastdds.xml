<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile the grasp_analyzer uses unless FASTRTPS_DEFAULT_PROFILES_FILE (or
  RMW_FASTRTPS_USE_QOS_FROM_XML) is already set (grasp_quality_node/analyzer.py,
  use_bounded_dds_memory; README "Bounded cost per message").

  rmw_fastrtps's own default history memory policy, PREALLOCATED_WITH_REALLOC, grows a history
  slot to the largest sample it ever held and keeps it: a single 10 MB request left the server
  10 MB larger for good. DYNAMIC allocates each sample's payload and frees it when the sample is
  released. The publication modes are the ones rmw_fastrtps uses by default: SYNCHRONOUS for
  topics (since ros2/rmw_fastrtps#571) and ASYNCHRONOUS for the replies of services (profile
  "service"; synchronous replies lost answers of a burst of requests). With
  RMW_FASTRTPS_USE_QOS_FROM_XML=1 both policies come from this file.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="grasp_quality_writer" is_default_profile="true">
    <qos>
      <publishMode>
        <kind>SYNCHRONOUS</kind>
      </publishMode>
    </qos>
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_writer>
  <data_writer profile_name="service">
    <qos>
      <publishMode>
        <kind>ASYNCHRONOUS</kind>
      </publishMode>
    </qos>
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_writer>
  <data_reader profile_name="grasp_quality_reader" is_default_profile="true">
    <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
  </data_reader>
</profiles>
