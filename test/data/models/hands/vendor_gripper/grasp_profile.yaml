# Grasp profile of the vendor-style gripper (see vendor_gripper.urdf): one closing joint; the
# right finger follows it through <mimic>, so it is no finger of its own here, and closing
# stops as soon as either finger touches. Closed at q = 0: closing runs toward the lower limit.
id: vendor_gripper
base_link: hand
palm_link: hand
fingers:
  - name: gripper
    joints: [finger_joint1]
    closing_joint: finger_joint1
    closes_toward: lower
default_material: rubber
