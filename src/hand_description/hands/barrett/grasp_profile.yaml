# Grasp profile of the Barrett hand BH8 (beside barrett.urdf).
#
# A grasp profile says what a URDF cannot: which link is the hand's base and palm, how the joints
# group into fingers, which joint closes each finger, which fingers have breakaway, and the
# material of every link. Format (every hand uses the same one):
#
#   id: <hand id>             # optional; defaults to the directory name
#   base_link: <link>         # the hand pose (position + quaternion of a request) is the pose of
#                             # this link in the object frame; every link must be below it
#   palm_link: <link>         # the palm (it takes contacts like any other link)
#   default_material: <mat>   # optional; for links not listed under `materials`
#   fingers:                  # each finger: its joints ordered base to tip
#     - name: <finger>
#       joints: [<joint>, ...]
#       closing_joint: <joint>  # moved by closing from its lower limit until the finger touches;
#                               # joints before it are set by the caller (or mimic them), mimic
#                               # joints after it follow it
#       breakaway: <bool>       # true: when a link before the coupled (mimic) joint is stopped,
#                               # that joint keeps closing alone until its link touches
#       color: [r, g, b]        # optional: the finger's colour in drawings, components in
#                               # [0, 1] (links from its first joint out light, from its last
#                               # joint out dark); default: a palette by finger
#   materials:                # link -> material of the friction table (config/)
#     <link>: <material>
#   colors:                   # optional: link -> [r, g, b] in drawings, over the fingers'
#     <link>: [r, g, b]       # colours (palm and base link default: yellow)
#
# Barrett palm frame (base_link `palm`): origin at the centre of the palm face, +z the approach
# direction out of the face; x, y as GraspIt's Barrett palm: fingers 1 and 2 spread about
# x = +25 mm / -25 mm, finger 3 is stationary at y = -50 mm; at spread 0 fingers 1 and 2 point to
# +y, opposite finger 3. The knuckle housings rise 12.8 mm above the face.
# Settable joints: `spread` (0..pi; f2_spread mimics it). Closing joints: f1/f2/f3_proximal
# (0..140 deg); distal joints mimic them (q/3 + 40 deg, limit 40..88 deg) and break away.
# Every link rubber, as in Miller & Allen 1999 (tactile pads on the real hand).
# Colours after the paper's figure 2: finger 1 red, 2 blue, 3 green (proximal light, distal
# dark), palm yellow.
id: barrett
base_link: palm
palm_link: palm
fingers:
  - name: f1
    joints: [spread, f1_proximal, f1_distal]
    closing_joint: f1_proximal
    breakaway: true
  - name: f2
    joints: [f2_spread, f2_proximal, f2_distal]
    closing_joint: f2_proximal
    breakaway: true
  - name: f3
    joints: [f3_proximal, f3_distal]
    closing_joint: f3_proximal
    breakaway: true
materials:
  palm: rubber
  f1_knuckle: rubber
  f1_proximal: rubber
  f1_distal: rubber
  f2_knuckle: rubber
  f2_proximal: rubber
  f2_distal: rubber
  f3_proximal: rubber
  f3_distal: rubber
colors:
  palm: [0.95, 0.85, 0.25]
  f1_knuckle: [0.85, 0.55, 0.55]
  f1_proximal: [1.0, 0.55, 0.55]
  f1_distal: [0.70, 0.10, 0.10]
  f2_knuckle: [0.55, 0.60, 0.85]
  f2_proximal: [0.55, 0.65, 1.0]
  f2_distal: [0.10, 0.15, 0.65]
  f3_proximal: [0.55, 0.90, 0.55]
  f3_distal: [0.05, 0.50, 0.10]
