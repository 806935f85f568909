<?xml version="1.0"?>
<!-- The live grasp analyzer with the shipped parameters (config/analyzer.yaml, installed to the
     package share). Needs a real ROS 2 Jazzy install (launch, launch_ros):

       ros2 launch grasp_quality_node analyzer.launch.xml
       ros2 launch grasp_quality_node analyzer.launch.xml namespace:=server1 params_file:=my.yaml
       ros2 launch grasp_quality_node analyzer.launch.xml joint_states:=/joint_states ignore_unknown_joints:=true

     Without launch, run the executable directly with the same file (see the README). -->
<launch>
  <arg name="params_file" default="$(find-pkg-share grasp_quality_node)/config/analyzer.yaml"
       description="parameters of grasp_analyzer (hand, object, object_frame, ...)"/>
  <arg name="namespace" default=""
       description="namespace of the node, its topics and its evaluate_grasp service"/>
  <arg name="log_level" default="info" description="ROS log level of the node"/>
  <arg name="ignore_unknown_joints" default="false"
       description="true: joint_states naming joints the hand lacks (a robot's arm) are left out
                    with one warning; a value in the params file wins"/>
  <arg name="hand_pose" default="hand_pose" description="topic of the hand pose (remap)"/>
  <arg name="joint_states" default="joint_states" description="topic of the joint states (remap)"/>
  <arg name="grasp_quality" default="grasp_quality" description="output topic (remap)"/>
  <arg name="grasp_markers" default="grasp_markers" description="output topic (remap)"/>
  <arg name="closed_joint_states" default="closed_joint_states"
       description="output topic (remap)"/>

  <node pkg="grasp_quality_node" exec="grasp_analyzer" name="grasp_analyzer"
        namespace="$(var namespace)" output="screen"
        ros_args="--log-level $(var log_level)">
    <param name="ignore_unknown_joints" value="$(var ignore_unknown_joints)"/>
    <param from="$(var params_file)"/>
    <remap from="hand_pose" to="$(var hand_pose)"/>
    <remap from="joint_states" to="$(var joint_states)"/>
    <remap from="grasp_quality" to="$(var grasp_quality)"/>
    <remap from="grasp_markers" to="$(var grasp_markers)"/>
    <remap from="closed_joint_states" to="$(var closed_joint_states)"/>
  </node>
</launch>
