<?xml version="1.0"?>
<!-- The top-level file: arguments, and the macro included through $(find). -->
<robot name="vendor_gripper" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="stroke" default="0.02"/>
  <xacro:include filename="$(find vendor_gripper_description)/urdf/gripper_macro.xacro"/>
  <xacro:gripper prefix="$(arg prefix)" stroke="$(arg stroke)"/>
</robot>
