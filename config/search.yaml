# grasp_search: the grid search of Miller & Allen, ICRA 1999, section 4.1.1.
#
#   ros2 run grasp_quality_node grasp_search --ros-args --params-file config/search.yaml
#   ros2 launch grasp_quality_node search.launch.xml        (starts it with this file)
#   (needs one or more grasp_analyzer nodes serving evaluate_grasp)
#
# The paper: "We fixed the orientation and the x parameter of the hand's translation such that
# the palm was flat against the side of the phone ... fixed the finger spread angle at 0 degrees
# ... the y and z translation of the hand. The center of the palm was moved along a grid of
# sample points at 15mm increments", with a pre-check that all links are clear of the phone.
#
# Frames (src/hand_description): the Barrett base link is `palm`, origin at the centre of the
# palm face, +z the approach direction out of the face, fingers 1 and 2 at palm +y, finger 3 at
# palm -y. The handset's frame has its origin at the centre of gravity, x across the handset
# (its side faces at x = +/-28 mm), y along it (ear piece +y), z out of the back of the handle.
#
# Base pose: the palm on the +x side face, facing it:
#   palm +z -> object -x (into the face), palm +y -> object +z (the fingers straddle the
#   handset's depth and close around its back and front), palm +x -> object -y;
#   quaternion (x, y, z, w) = (0.5, -0.5, -0.5, 0.5).
#   x = 28 mm (side face) + 0.05 mm gap (half the analyzer's 0.1 mm contact tolerance: the palm
#   face is in contact, yet the pre-check finds it clear) = 0.02805 m. The raised housings of
#   barrett.urdf (11.5 mm above the palm face, at palm y -64..-34 mm and +34..+64 mm) straddle
#   the handset's depth (28 mm at the handle) and stay clear of it, so the palm plate itself lies
#   flat on the face. test/core/test_search.py checks this against the models.
# Grid: offsets of the palm centre in y and z along the object axes, 15 mm steps, covering the
#   whole side face (y -105..93 mm, z -32..21 mm) and beyond: 15 x 7 = 105 points; the
#   pre-check drops those whose open fingers or palm would penetrate the handset.
/**/grasp_search:
  ros__parameters:
    hand: barrett
    object: phone
    object_frame: object
    base_position: [0.02805, 0.0, 0.0]          # m, hand base link (palm) in the object frame
    base_orientation: [0.5, -0.5, -0.5, 0.5]    # (x, y, z, w), fixed
    grid.coordinates: ["y", "z"]                # quoted: rcl reads a bare y as true (YAML 1.1);
                                                # row-major: z varies fastest
    grid.minimum: [-0.105, -0.045]              # m, offsets from base_position
    grid.maximum: [0.105, 0.045]
    grid.step: [0.015, 0.015]
    grid.frame: object                          # offsets along the object frame's axes
    strategy: grid                              # grid: every grid point (the paper's);
                                                # optimize: differential evolution within the
                                                # grid's minimum and maximum (or optimize.*:
                                                # coordinates, minimum, maximum, which may also
                                                # name roll, pitch, yaw and spread)
    evaluations: 105                            # optimize: points proposed in all
    seed: 0                                     # optimize: the same seed, the same points
    objective: epsilon                          # optimize: the measure maximised (or volume)
    joint_names: [spread]
    joint_positions: [0.0]                      # rad: fingers 1 and 2 opposite finger 3
    close_fingers: true                         # the servers close the fingers (section 3.2)
    cone_edges: 0                               # 0: the servers' default (8)
    precheck: true
    contact_tolerance: 0.0001                   # m, the pre-check's (as the servers': a link
                                                # penetrating deeper is in collision)
    # left to the launch arguments (set before this file: a value here wins over them):
    # services: [evaluate_grasp]                  # e.g. [/a/evaluate_grasp, /b/evaluate_grasp]
    in_flight: 2                                # per server
    request_timeout: 30.0                       # s, then the request is re-sent
    retries: 3
    server_wait: 30.0                           # s
    # bag_path: ""                                # "": bags/search_barrett_phone_<timestamp>
    materials_file: ""                          # "": the installed config/materials.yaml
