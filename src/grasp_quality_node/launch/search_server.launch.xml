<?xml version="1.0"?>
<!-- The grasp search as an action: grasp_search_server serves search_grasps
     (grasp_quality_msgs/action/SearchGrasps) with the shipped parameters
     (config/search_server.yaml). It needs evaluate_grasp servers (analyzer.launch.xml).

     ros2 launch grasp_quality_node analyzer.launch.xml
     ros2 launch grasp_quality_node search_server.launch.xml
     ros2 action send_goal /search_grasps grasp_quality_msgs/action/SearchGrasps "{hand: barrett, ...}" -f

  Needs a real ROS 2 Jazzy install (launch, launch_ros); without one, run the installed
  executable install/grasp_quality_node/lib/grasp_quality_node/grasp_search_server directly
  with share/grasp_quality_node/config/search_server.yaml as its ROS params file.
-->
<launch>
  <arg name="params_file" default="$(find-pkg-share grasp_quality_node)/config/search_server.yaml"
       description="parameters of grasp_search_server (services, in_flight, bag_directory, ...)"/>
  <arg name="services" default="['evaluate_grasp']"
       description="evaluate_grasp service names, a YAML list (a params file's services win)"/>
  <arg name="bag_directory" default="bags"
       description="directory of the bags of goals without a bag_path (a params file's wins)"/>
  <arg name="namespace" default="" description="namespace of the server and its action"/>
  <arg name="log_level" default="info" description="ROS log level of the node"/>

  <node pkg="grasp_quality_node" exec="grasp_search_server" name="grasp_search_server"
        namespace="$(var namespace)" output="screen"
        ros_args="--log-level $(var log_level)">
    <param name="services" value="$(var services)"/>
    <param name="bag_directory" value="$(var bag_directory)"/>
    <param from="$(var params_file)"/>
  </node>
</launch>
