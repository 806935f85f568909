# Grasp profile of the test gripper (see jaw.urdf).
id: jaw
base_link: base
palm_link: base
fingers:
  - {name: left, joints: [left_joint], closing_joint: left_joint, breakaway: false}
  - {name: right, joints: [right_joint], closing_joint: right_joint, breakaway: false}
default_material: metal
materials: {left_finger: rubber, right_finger: rubber}
