# The example grasps of Miller & Allen, "Examples of 3D Grasp Quality Computations" (ICRA 1999),
# section 4: presets for `make demo` (tools/demo.py), bench/bench_demo.py and
# test/core/test_paper_examples.py (loaded by grasp_quality.paper.load_examples).
#
# Each preset: the hand and object ids, the pose of the hand's base link in the object frame
# (position in metres, orientation as a quaternion x, y, z, w) and the joints the caller sets
# (the paper sets every joint "up to but not including the last active joint in each finger";
# the fingers are then closed until they touch, section 3.2). `quote` is the paper's description,
# `note` how the pose follows from it in our models. The poses come from those descriptions, not
# from tuning epsilon: our hand and handset models are not the paper's, so the numbers differ.
#
# Frames (src/hand_description):
#   handset `phone`: origin at the centre of gravity; x across (56 mm, the side faces at
#     x = +/-28 mm), y along it (ear piece +y, mouth piece -y), z out of the back of the handle
#     (the back at z = 20.652 mm, the front of the handle at z = -7.348 mm; the ear and mouth
#     pieces protrude towards -z). "Up" is +z, as in the paper's figure 3 discussion.
#   Barrett base link `palm`: origin at the centre of the palm face, +z out of the face (the
#     approach direction), fingers 1 and 2 at palm x = +/-25 mm on the +y side, finger 3 on the
#     -y side; joint `spread` (0: fingers 1, 2 opposite finger 3).
#   DLR base link `palm`: the palm face near palm x = -28 mm facing -x, cupped: its two side
#     slabs tilt 6 deg towards the face, so their outer edges (palm x = -31.658 mm) stand proud;
#     fingers along palm +y, fore at palm z = +39 mm, ring at -39 mm; joints <finger>_j1
#     (flexion at the base, -20..70 deg) and <finger>_j2 (abduction) set by the caller.
# A palm that the paper has in contact is placed 5e-5 m off the face: inside the 1e-4 m contact
# tolerance, so it is in contact, yet clear for the collision pre-check.
examples:
  grasp1:
    label: Barrett grasp 1
    figure: 2
    hand: barrett
    object: phone
    # palm face at x = 28 mm + 0.05 mm, centred on the side face at the centre of gravity (y = z = 0);
    # palm +z -> object -x, palm +y -> object +z, palm +x -> object -y (as config/search.yaml)
    position: [0.02805, 0.0, 0.0]
    orientation: [0.5, -0.5, -0.5, 0.5]
    joints: {spread: 0.0}
    quote: >-
      "Our first grasp with this hand (grasp 1), positions the hand with its palm flat against a
      side surface of the phone and the fingers wrapping completely around (see figure 2)."
    note: >-
      Palm flat against the +x side face, centred on the centre of gravity; fingers 1, 2 close
      over the back of the handle, finger 3 under its front, their tips on the -x side face.
  figure3:
    label: Unstable grip (figure 3)
    figure: 3
    hand: barrett
    object: phone
    # palm face 40 mm above the back (z = 20.652 + 40 mm), facing down (palm +z -> object -z),
    # palm +y -> object +x (fingers 1, 2 on the +x side, finger 3 on the -x side), over the
    # centre of gravity
    position: [0.0, 0.0, 0.060652]
    orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]
    joints: {spread: 0.0}
    quote: >-
      "Figure 3 shows a grasp that our system classified as unstable. While the grasp would be
      sufficient to lift the phone, it is not a form closure grasp. The convex hull of the
      contact wrenches does not include the wrench space origin because it does not include any
      wrenches with a force component in the -z direction. Visually, one can verify that the
      grasp cannot resist upward pushing forces."
    note: >-
      The hand above the handset, palm clear of the back; the closing fingers pass the side
      faces and their distal links hook under the front. Every contact faces up, so the grip
      carries the handset's weight but nothing holds it down. Between 33 and 48 mm above the
      back (3 mm steps) our hand gives this grip; 40 mm is the middle of that range.
  grasp2:
    label: Barrett grasp 2
    figure: 4
    hand: barrett
    object: phone
    # as the figure-3 grip, from farther above: palm face 80 mm above the back
    position: [0.0, 0.0, 0.100652]
    orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]
    joints: {spread: 0.0}
    quote: >-
      "Next we present a grasp from slightly farther above the phone. There are now three line
      contacts between the edges of each of the outer links and the side faces of the phone.
      ... Note the symmetry in the hulls due to the symmetrical placement of the contacts about
      the center of gravity."
    note: >-
      The figure-3 grip's pose raised until the distal links no longer reach under the handset:
      from 73 to 100 mm above the back an edge of each distal link touches a side face (three
      line contacts, no palm). At 80 mm the three lines lie level with the centre of gravity
      (z = 0), symmetric about it.
  grasp3:
    label: Barrett grasp 3 (grid best)
    figure: 6
    hand: barrett
    object: phone
    # the best grid point of config/search.yaml (tools/demo.py checks that they agree): the
    # grasp-1 orientation and x, palm centre moved to y = +30 mm, z = 0
    position: [0.02805, 0.03, 0.0]
    orientation: [0.5, -0.5, -0.5, 0.5]
    joints: {spread: 0.0}
    quote: >-
      "The position of our third example grasp was actually chosen from a search for optimal
      quality over a small subspace of our configuration parameters. ... We fixed the
      orientation and the x parameter of the hand's translation such that the palm was flat
      against the side of the phone as in the first grasp. We also fixed the finger spread
      angle at 0 degrees, leaving us two degrees of freedom for us to vary: the y and z
      translation of the hand."
    note: >-
      The grid point of highest epsilon in the search of config/search.yaml (15 mm steps in y
      and z over the +x side face).
  grasp4:
    label: DLR grasp 4
    figure: 7
    hand: dlr
    object: phone
    # palm face against the +x side face: palm x -> object +x (the face normal -x points into
    # the handset), palm y -> object +z (fingers point up, over the back), palm z -> object -y
    # (fore finger at y = -39 mm, ring at +39 mm): a rotation of +90 deg about object x.
    # x = 28 mm + 31.658 mm (the palm's proud slab edges) + 0.05 mm; the palm centred on the
    # centre of gravity in y; z = -105 mm puts the palm's top edge (palm y = 150 mm) 24 mm above
    # the back of the handle, as low as the flexed fingers clear the back (5 mm steps).
    position: [0.0597085, 0.0, -0.105]
    orientation: [0.7071067811865476, 0.0, 0.0, 0.7071067811865476]
    # fingers flexed at their base to the limit (70 deg) so that they reach over the back and
    # down the far side; abduction 0; the thumb left at its zero (it does not reach the handset)
    joints: {fore_j1: 1.2217304763960306, middle_j1: 1.2217304763960306,
             ring_j1: 1.2217304763960306, fore_j2: 0.0, middle_j2: 0.0, ring_j2: 0.0,
             thumb_j1: 0.0, thumb_j2: 0.0}
    quote: >-
      "Because the palm of the DLR hand is curved, it can only touch the phone along two line
      contacts in this configuration. ... Each rounded finger tip contacts the other side of
      the phone at individual points. ... Because the contact points are distributed along the
      y axis and lie close to the xy plane, it is very difficult to resist torques about the y
      axis. Furthermore, since there are no contacts on the top or bottom surfaces of the
      phone, it is difficult to resist forces applied in vertical directions."
    note: >-
      The cupped palm touches the +x side face along its two proud slab edges (metal on plastic,
      mu 0.2); the rounded rubber fingertips (mu 1.0) touch the -x side face just above the xy
      plane, spread along y; nothing touches the back or the front.
