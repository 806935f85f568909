<?xml version="1.0"?>
<!-- The live grasp analyzer with the shipped parameters (config/analyzer.yaml, installed to the
     package share). Needs a real ROS 2 Jazzy install (launch, launch_ros):

       ros2 launch grasp_quality_node analyzer.launch.xml
       ros2 launch grasp_quality_node analyzer.launch.xml namespace:=server1 params_file:=my.yaml

     Without launch, run the executable directly with the same file (see the README). -->
<launch>
  <arg name="params_file" default="$(find-pkg-share grasp_quality_node)/config/analyzer.yaml"
       description="parameters of grasp_analyzer (hand, object, object_frame, ...)"/>
  <arg name="namespace" default=""
       description="namespace of the node, its topics and its evaluate_grasp service"/>
  <arg name="log_level" default="info" description="ROS log level of the node"/>

  <node pkg="grasp_quality_node" exec="grasp_analyzer" name="grasp_analyzer"
        namespace="$(var namespace)" output="screen"
        ros_args="--log-level $(var log_level)">
    <param from="$(var params_file)"/>
  </node>
</launch>
