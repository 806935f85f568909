<?xml version="1.0"?>
<!-- A user-style parallel-jaw gripper: two prismatic jaws, no special case anywhere.
     Used by test/core/test_closing.py and test/core/test_engine.py. -->
<robot name="jaw">
  <link name="base">
    <collision><origin xyz="0 0 -0.01"/><geometry><box size="0.04 0.14 0.02"/></geometry>
    </collision>
  </link>
  <link name="left_finger">
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.02 0.01 0.06"/></geometry>
    </collision>
  </link>
  <link name="right_finger">
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.02 0.01 0.06"/></geometry>
    </collision>
  </link>
  <joint name="left_joint" type="prismatic">
    <parent link="base"/><child link="left_finger"/>
    <origin xyz="0 0.065 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.06" effort="20" velocity="0.1"/>
  </joint>
  <joint name="right_joint" type="prismatic">
    <parent link="base"/><child link="right_finger"/>
    <origin xyz="0 -0.065 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.06" effort="20" velocity="0.1"/>
  </joint>
</robot>
