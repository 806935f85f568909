<?xml version="1.0"?>
<!-- A vendor-style parallel gripper, written the way arm vendors ship theirs (used by
     test/core/test_vendor_models.py):
     * collision meshes through package:// URIs (resolved via the model root here:
       test/data/models/vendor_gripper_description), in three formats: STL, COLLADA (DAE), OBJ;
     * the second finger follows the first through <mimic>;
     * closed at q = 0, open at the upper limit (its profile says closes_toward: lower).
     Meshes: ../../vendor_gripper_description/make_meshes.py -->
<robot name="vendor_gripper">
  <link name="hand">
    <collision>
      <geometry><mesh filename="package://vendor_gripper_description/meshes/hand.stl"/></geometry>
    </collision>
  </link>
  <link name="left_finger">
    <collision>
      <geometry><mesh filename="package://vendor_gripper_description/meshes/finger_left.dae"/></geometry>
    </collision>
  </link>
  <link name="right_finger">
    <collision>
      <geometry><mesh filename="package://vendor_gripper_description/meshes/finger_right.obj"/></geometry>
    </collision>
  </link>
  <joint name="finger_joint1" type="prismatic">
    <parent link="hand"/><child link="left_finger"/>
    <origin xyz="0 0 0.002"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
  </joint>
  <joint name="finger_joint2" type="prismatic">
    <parent link="hand"/><child link="right_finger"/>
    <origin xyz="0 0 0.002"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="100" velocity="0.2"/>
    <mimic joint="finger_joint1" multiplier="1" offset="0"/>
  </joint>
</robot>
