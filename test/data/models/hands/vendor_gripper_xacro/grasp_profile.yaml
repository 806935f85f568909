# The vendor gripper kept as its vendor would ship it in xacro (its package:
# ../../vendor_gripper_description/urdf/), expanded at load with these arguments. The same
# gripper as ../vendor_gripper (its URDF written out), so the two give the same grasps.
id: vendor_gripper_xacro
urdf: ../../vendor_gripper_description/urdf/vendor_gripper.urdf.xacro
xacro_args: {stroke: 0.04, prefix: ""}
base_link: hand
palm_link: hand
fingers:
  - name: gripper
    joints: [finger_joint1]
    closing_joint: finger_joint1
    closes_toward: lower
default_material: rubber
