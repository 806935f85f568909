#!/usr/bin/env python3
"""Generate hands/dlr/dlr.urdf for the DLR hand (our own model; DLR Hand I as in the
Miller & Allen 1999 paper).

Numbers (facts, not code or files) from GraspIt's models/robots/DLR/DLR.xml and its virtual
contact files (GPL; nothing copied). Per joint Rz(theta) Tz(d) Tx(a) Rx(alpha), mm and degrees;
four identical chains:
  J1 theta = d1 + 90, a = 0,      alpha = -90, limits -20..70   (base joint, flexes the finger
                                                                 toward the palm side, -x)
  J2 theta = d2,      a = 100.35, alpha = +90, limits -30..30   (base joint, abduction about
                                                                 the palm normal; fore -30..10,
                                                                 ring -10..30)
  J3 theta = d3,      a = 40,     alpha = 0,   limits 0..100    (proximal-medial: closing)
  J4 theta = 1.047619 d3 + 90, a = 0, alpha = +90, limits 0..104.76 (medial-distal, coupled)
Chain bases in the palm frame (rotations composed in the order listed):
  thumb  T(-44.5493, 26.5, 19.85) Rx(180) Rz(90)
  fore   T(-1.92188, 134.5, 39.0717) Rx(6)
  middle T(0, 134.5, 0)
  ring   T(-2.17275, 134.5, -39.0717) Rx(-6)
Palm frame: GraspIt's DLR palm frame. The palm face is near x = -28 mm and faces -x (GraspIt's
approach direction is -x through (-30, 90, 0) mm); the fingers point to +y at zero joint values
and close toward -x; the thumb points out of the palm face (-x) and closes toward the fingers.

URDF mapping: link frames on the joint axes; the DH constant +90 of J1 is in the j1 origin; the
+90 of the coupled J4 is its <mimic offset>, so the j4 value is the DH theta4 and its limits are
90..194.76 deg (GraspIt's 0..104.76 plus the offset). Links: <f>_knuckle (between j1 and j2, no
geometry), <f>_proximal, <f>_medial, <f>_distal (rounded tip: a sphere).

Run:  python3 src/hand_description/scripts/make_dlr_urdf.py   (rewrites hands/dlr/dlr.urdf)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from make_barrett_urdf import (  # noqa: E402  (a sibling script: after the path)
    DEG,
    MM,
    box_xml,
    dh_tail,
    joint_xml,
    link_xml,
    rot,
    sphere_xml,
    trans,
    urdf_document,
)

OUT = HERE.parent / "hands" / "dlr" / "dlr.urdf"

COUPLING = 1.047619
J4_OFFSET = 90.0
J1 = (-20.0, 70.0)
J2 = {"thumb": (-30.0, 30.0), "fore": (-30.0, 10.0), "middle": (-30.0, 30.0), "ring": (-10.0, 30.0)}
J3 = (0.0, 100.0)
J4 = (J4_OFFSET, J4_OFFSET + 104.7619048)
BASES = {
    "thumb": trans(-44.5493 * MM, 26.5 * MM, 19.85 * MM) @ rot("x", 180) @ rot("z", 90),
    "fore": trans(-1.92188 * MM, 134.5 * MM, 39.0717 * MM) @ rot("x", 6),
    "middle": trans(0, 134.5 * MM, 0),
    "ring": trans(-2.17275 * MM, 134.5 * MM, -39.0717 * MM) @ rot("x", -6),
}
# geometry in GraspIt's link (DH) frames, mm. Proximal: the 78 mm tube before J3 (radius ~13);
# medial: J3..J4 (40 mm); distal: along +z of its DH frame, palm side +x, tip sphere r 10.6
# centred 36 mm out (GraspIt's fingertip contact (10, 0, 39.3) with normal (0.94, 0.13, 0.31)).
PROXIMAL_BOX = ((-78.0, -13.0, -13.0), (6.0, 13.0, 13.0))
MEDIAL_BOX = ((-34.0, -12.0, -12.0), (6.0, 12.0, 12.0))
DISTAL_BOX = ((-10.6, -10.6, 2.0), (10.6, 10.6, 36.0))
TIP_SPHERE = ((0.0, 0.0, 36.0), 10.6)


def palm_collisions() -> list[str]:
    """Faceted curved palm: a centre slab and two side slabs tilted 6 deg (the palm cups toward
    its face, like the finger bases), a thumb mount, all metal. Face at x = -28 mm."""
    out = [box_xml(np.eye(4), (-28.0, 0.0, -20.0), (22.0, 150.0, 20.0))]
    half_t, half_w = 25.0, 17.5
    for side in (+1, -1):
        # rotation about y by -6 deg on the +z side (+6 on the -z side): the face normal tilts
        # toward the centre; the inner face edge meets the centre slab's face edge
        R = rot("y", -6.0 * side)
        inner_edge_local = np.array([-half_t, 0.0, -half_w * side, 1.0])
        target = np.array([-28.0, 75.0, 20.0 * side])
        c = target - (R @ inner_edge_local)[:3]
        frame = trans(*(c * MM)) @ R
        out.append(box_xml(frame, (-half_t, -75.0, -half_w), (half_t, 75.0, half_w)))
    out.append(box_xml(np.eye(4), (-50.0, 12.0, 6.0), (-28.0, 41.0, 34.0)))  # thumb mount
    return out


def build() -> str:
    parts = [
        link_xml(
            "palm",
            palm_collisions(),
            "palm frame: GraspIt's DLR palm; face near x = -28 mm facing -x "
            "(approach -x), fingers along +y",
        )
    ]
    for f, base in BASES.items():
        parts.append(
            joint_xml(
                f"{f}_j1",
                "palm",
                f"{f}_knuckle",
                base @ rot("z", 90.0),
                J1[0] * DEG,
                J1[1] * DEG,
                comment=f"{f} base joint 1 (DH J1, flexion; set by callers)",
            )
        )
        parts.append(link_xml(f"{f}_knuckle", []))
        parts.append(
            joint_xml(
                f"{f}_j2",
                f"{f}_knuckle",
                f"{f}_proximal",
                dh_tail(0.0, -90.0),
                J2[f][0] * DEG,
                J2[f][1] * DEG,
                comment=f"{f} base joint 2 (DH J2, abduction; set by callers)",
            )
        )
        g2 = dh_tail(100.35, 90.0)
        parts.append(link_xml(f"{f}_proximal", [box_xml(g2, *PROXIMAL_BOX)]))
        parts.append(
            joint_xml(
                f"{f}_j3",
                f"{f}_proximal",
                f"{f}_medial",
                g2,
                J3[0] * DEG,
                J3[1] * DEG,
                comment=f"{f} proximal-medial joint: closing joint",
            )
        )
        g3 = dh_tail(40.0, 0.0)
        parts.append(link_xml(f"{f}_medial", [box_xml(g3, *MEDIAL_BOX)]))
        parts.append(
            joint_xml(
                f"{f}_j4",
                f"{f}_medial",
                f"{f}_distal",
                g3,
                J4[0] * DEG,
                J4[1] * DEG,
                (f"{f}_j3", COUPLING, J4_OFFSET * DEG),
                comment=f"{f} medial-distal joint: q = 1.047619 q_j3 + 90 deg",
            )
        )
        g4 = dh_tail(0.0, 90.0)
        parts.append(
            link_xml(
                f"{f}_distal",
                [box_xml(g4, *DISTAL_BOX), sphere_xml(g4, *TIP_SPHERE)],
                "rounded fingertip: sphere r 10.6 mm at 36 mm along the distal axis",
            )
        )
    return urdf_document("dlr", __doc__, "make_dlr_urdf.py", parts)


def main():
    OUT.write_text(build())
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
