<?xml version="1.0"?>
<!-- The vendor gripper (../../hands/vendor_gripper/vendor_gripper.urdf) as vendors write
     theirs in xacro: a macro with nested macros and properties, meshes through package://,
     a ros2_control block (used by test/core/test_vendor_models.py and the ROS tests). -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="gripper" params="prefix stroke">
    <xacro:property name="pkg" value="package://vendor_gripper_description/meshes"/>
    <link name="${prefix}hand">
      <collision><geometry><mesh filename="${pkg}/hand.stl"/></geometry></collision>
    </link>
    <xacro:macro name="finger" params="side mesh sign">
      <link name="${prefix}${side}_finger">
        <collision><geometry><mesh filename="${pkg}/${mesh}"/></geometry></collision>
      </link>
    </xacro:macro>
    <xacro:finger side="left" mesh="finger_left.dae" sign="1"/>
    <xacro:finger side="right" mesh="finger_right.obj" sign="-1"/>
    <joint name="${prefix}finger_joint1" type="prismatic">
      <parent link="${prefix}hand"/><child link="${prefix}left_finger"/>
      <origin xyz="0 0 0.002"/><axis xyz="0 1 0"/>
      <limit lower="0.0" upper="${stroke}" effort="100" velocity="0.2"/>
    </joint>
    <joint name="${prefix}finger_joint2" type="prismatic">
      <parent link="${prefix}hand"/><child link="${prefix}right_finger"/>
      <origin xyz="0 0 0.002"/><axis xyz="0 -1 0"/>
      <limit lower="0.0" upper="${stroke}" effort="100" velocity="0.2"/>
      <mimic joint="${prefix}finger_joint1" multiplier="1" offset="0"/>
    </joint>
    <ros2_control name="${prefix}gripper" type="system"><hardware/></ros2_control>
  </xacro:macro>
</robot>
