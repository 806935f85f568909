# Grasp profile of the DLR hand (beside dlr.urdf); format documented in ../barrett/grasp_profile.yaml.
# Palm frame (base_link `palm`): GraspIt's DLR palm frame; the palm face is near x = -28 mm and
# faces -x (approach -x); fingers point to +y at zero joint values and close toward -x.
# Per finger: j1, j2 the two base joints (settable by callers; DH order: j1 flexion -20..70 deg,
# j2 abduction -30..30 deg, fore -30..10, ring -10..30), j3 the closing joint between proximal
# and medial links (0..100 deg), j4 coupled to j3 (q = 1.047619 q_j3 + 90 deg). No breakaway.
# Materials as in Miller & Allen 1999: palm, proximal and medial links metal, distal rubber.
# Colours: one per finger (its distal link dark), palm yellow.
id: dlr
base_link: palm
palm_link: palm
fingers:
  - name: thumb
    joints: [thumb_j1, thumb_j2, thumb_j3, thumb_j4]
    closing_joint: thumb_j3
    breakaway: false
    color: [0.85, 0.30, 0.30]
  - name: fore
    joints: [fore_j1, fore_j2, fore_j3, fore_j4]
    closing_joint: fore_j3
    breakaway: false
    color: [0.25, 0.40, 0.85]
  - name: middle
    joints: [middle_j1, middle_j2, middle_j3, middle_j4]
    closing_joint: middle_j3
    breakaway: false
    color: [0.20, 0.65, 0.25]
  - name: ring
    joints: [ring_j1, ring_j2, ring_j3, ring_j4]
    closing_joint: ring_j3
    breakaway: false
    color: [0.70, 0.35, 0.80]
materials:
  palm: metal
  thumb_knuckle: metal
  thumb_proximal: metal
  thumb_medial: metal
  thumb_distal: rubber
  fore_knuckle: metal
  fore_proximal: metal
  fore_medial: metal
  fore_distal: rubber
  middle_knuckle: metal
  middle_proximal: metal
  middle_medial: metal
  middle_distal: rubber
  ring_knuckle: metal
  ring_proximal: metal
  ring_medial: metal
  ring_distal: rubber
colors:
  palm: [0.95, 0.85, 0.25]
