"""Every default and limit of the suite, in one place (SI units, radians).

The core, the nodes, the command-line tools, the launch defaults and the tests import these
names; nothing else writes the numbers down.
"""

from __future__ import annotations

#: Sides of a friction pyramid when a caller gives none (the paper's figures use 8).
DEFAULT_CONE_EDGES = 8
#: A pyramid needs at least three sides to have an interior.
MIN_CONE_EDGES = 3
#: Largest pyramid an engine request may ask for. The 6-D hull's cost grows steeply with the
#: number of edges (palm-flat Barrett grasp: 8 edges 0.18 s, 16 edges 0.29 s, 24 edges 1.1 s,
#: 64 edges 52 s), and a request must not be able to wedge a server; at 16 sides the pyramid's
#: inscribed radius is within 2 % of the cone's (cos(pi/16)).
MAX_CONE_EDGES = 16

#: Contact distance tolerance, metres: a link this close to the object touches it; one
#: penetrating it deeper is in collision (the pre-check).
DEFAULT_CONTACT_TOLERANCE = 1e-4

#: Contact regions (contact/regions.py): object edges whose dihedral angle is at most this (rad,
#: 20 deg) are smooth, and one link's contacts on one smooth part of the object form one region
#: (a 32-sided cylinder has 11.25 deg edges, a 320-triangle icosphere about 14 deg; the paper's
#: handset has none below 72 deg). 0 turns regions off (every facet its own patch).
DEFAULT_SMOOTH_ANGLE = 0.3490658503988659
#: Most vertices of a curved region's outline (each is one point contact of Nguyen's
#: decomposition); largest smooth angle accepted (rad, 60 deg).
MAX_REGION_VERTICES = 8
MIN_REGION_VERTICES = 3
MAX_SMOOTH_ANGLE = 1.0471975511965976

#: |norm - 1| above this rejects a quaternion.
QUATERNION_NORM_TOL = 1e-6
#: Slack on joint limits (radians or metres); values within it are clipped to the limit.
JOINT_LIMIT_SLACK = 1e-9

#: The hand and object of a request that names none (srv/EvaluateGrasp.srv).
DEFAULT_HAND = "barrett"
DEFAULT_OBJECT = "phone"

#: Grids larger than this are refused (a typo in a step should not start a year-long search).
MAX_GRID_POINTS = 1_000_000
