<?xml version="1.0"?>
<!-- The grid search of Miller & Allen 1999, section 4.1.1, with the shipped parameters
     (config/search.yaml). It needs evaluate_grasp servers: start grasp_analyzer nodes first
     (analyzer.launch.xml, one per namespace to scale out) and name their services.

     ros2 launch grasp_quality_node analyzer.launch.xml
     ros2 launch grasp_quality_node search.launch.xml

     two servers (this machine or others on the same ROS domain):
     ros2 launch grasp_quality_node analyzer.launch.xml namespace:=a
     ros2 launch grasp_quality_node analyzer.launch.xml namespace:=b
     ros2 launch grasp_quality_node search.launch.xml services:="['/a/evaluate_grasp', '/b/evaluate_grasp']"

  Needs a real ROS 2 Jazzy install (`launch` and `launch_ros`); without one, run the installed
  executable install/grasp_quality_node/lib/grasp_quality_node/grasp_search directly, passing
  share/grasp_quality_node/config/search.yaml as its ROS params file (no double dash may appear
  in an XML comment, so the command line is in the module docstring of search_node.py).
  The node exits after the search (summary on screen); the bag goes to bags/ under the current
  directory unless bag_path is given.
-->
<launch>
  <arg name="params_file" default="$(find-pkg-share grasp_quality_node)/config/search.yaml"
       description="parameters of grasp_search (hand, object, base pose, grid, services, ...)"/>
  <arg name="services" default="['evaluate_grasp']"
       description="evaluate_grasp service names, a YAML list (a params file's services win)"/>
  <arg name="bag_path" default=""
       description="output bag directory; empty: bags/search_HAND_OBJECT_TIMESTAMP"/>
  <arg name="namespace" default="" description="namespace of the search node"/>
  <arg name="log_level" default="info" description="ROS log level of the node"/>

  <!-- services and bag_path first: a value in the params file wins over the arguments (the
       shipped search.yaml leaves both to them) -->
  <node pkg="grasp_quality_node" exec="grasp_search" name="grasp_search"
        namespace="$(var namespace)" output="screen"
        ros_args="--log-level $(var log_level)">
    <param name="services" value="$(var services)"/>
    <!-- quoted: launch_ros reads a value as YAML, and an empty one (the default) is null,
         which it refuses; '' is the empty string (a path may not hold a single quote) -->
    <param name="bag_path" value="'$(var bag_path)'"/>
    <param from="$(var params_file)"/>
  </node>
</launch>
