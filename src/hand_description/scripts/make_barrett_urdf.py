#!/usr/bin/env python3
"""Generate hands/barrett/barrett.urdf from the Barrett BH8 DH table (our own model).

Numbers (facts, not code or files) from GraspIt's models/robots/Barrett/Barrett.xml (GPL; nothing
copied): per joint Rz(theta) Tz(d) Tx(a) Rx(alpha) (standard DH), mm and degrees:
  finger 1: base T(25, 0, -1) Ry(180); J1 theta = d0 + 90, a = 50, alpha = -90;
            J2 theta = d1 + 5, a = 70; J3 theta = d1/3 + 40, a = 55.
  finger 2: base T(-25, 0, -1);         J1 as finger 1 with alpha = +90 (same d0: synchronous).
  finger 3: base T(0, -50, -1) Ry(-90) Rz(-90) (rotations composed in the order listed);
            J2 theta = d3 + 5, a = 70; J3 theta = d3/3 + 40, a = 55.
Link geometry: boxes (and one cylinder for the palm body) of the extents of GraspIt's meshes, in
each link's GraspIt (DH) frame, mm; see BOXES below.

URDF mapping: a URDF link frame sits on its joint axis (the child frame of the joint after the
joint's rotation Rz(q)); the DH constant theta offsets go into the joint origins, except the
distal (coupled) joints whose +40 deg is the <mimic offset> (so the distal joint value equals the
DH theta3: q_distal = q_proximal / 3 + 40 deg). The DH Tx(a) Rx(alpha) of a joint go into the
origin of the next joint; the fingertip is Tx(55 mm) in the distal link frame.

Palm frame: GraspIt's palm frame, unchanged. Its origin is the centre of the palm face (the top
of the palm plate, z = 0; GraspIt's palm virtual contact sits there with normal +z), +z is the
approach direction out of the palm face, fingers 1 and 2 at x = +25 / -25 mm (spread axes),
finger 3 at y = -50 mm; at spread 0 fingers 1 and 2 point to +y, finger 3 to -y. The knuckle
housings rise to z = +12.8 mm above the face (that, not the face, is the top of GraspIt's palm mesh
bounding box).

Run:  python3 src/hand_description/scripts/make_barrett_urdf.py   (rewrites the URDF)
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parents[1] / "hands" / "barrett" / "barrett.urdf"
MM = 1e-3
DEG = math.pi / 180.0


# ---------------------------------------------------------------------------- transforms
def rot(axis: str, deg: float) -> np.ndarray:
    t = deg * DEG
    c, s = math.cos(t), math.sin(t)
    M = np.eye(4)
    if axis == "x":
        M[1:3, 1:3] = [[c, -s], [s, c]]
    elif axis == "y":
        M[0, 0], M[0, 2], M[2, 0], M[2, 2] = c, s, -s, c
    else:
        M[:2, :2] = [[c, -s], [s, c]]
    return M


def trans(x: float, y: float, z: float) -> np.ndarray:
    M = np.eye(4)
    M[:3, 3] = (x, y, z)
    return M


def dh_tail(a_mm: float, alpha_deg: float) -> np.ndarray:
    """The part of a DH joint after Rz(theta) Tz(d=0): Tx(a) Rx(alpha)."""
    return trans(a_mm * MM, 0, 0) @ rot("x", alpha_deg)


def rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF rpy (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    sy = -R[2, 0]
    if abs(sy) < 1 - 1e-12:
        pitch = math.asin(max(-1.0, min(1.0, sy)))
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in yaw
        pitch = math.copysign(math.pi / 2, sy)
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return roll, pitch, yaw


def fmt(v) -> str:
    return " ".join(f"{0.0 if abs(x) < 5e-13 else x:.15g}" for x in v)


def origin_xml(T: np.ndarray) -> str:
    return f'<origin xyz="{fmt(T[:3, 3])}" rpy="{fmt(rpy(T[:3, :3]))}"/>'


def shape_xml(T: np.ndarray, geometry: str, indent: str = "    ") -> str:
    """One shape of a link, as a <visual> (what RViz and robot_state_publisher draw) and the
    same <collision> (what the grasp analysis uses)."""
    body = f"{origin_xml(T)}<geometry>{geometry}</geometry>"
    return f"{indent}<visual>{body}</visual>\n{indent}<collision>{body}</collision>"


def box_xml(frame: np.ndarray, lo_mm, hi_mm, indent: str = "    ") -> str:
    """A box spanning lo..hi (mm) along the axes of `frame` (4x4, in the URDF link frame)."""
    lo, hi = np.asarray(lo_mm, float) * MM, np.asarray(hi_mm, float) * MM
    T = frame @ trans(*((lo + hi) / 2))
    return shape_xml(T, f'<box size="{fmt(hi - lo)}"/>', indent)


def cylinder_xml(frame: np.ndarray, centre_mm, radius_mm, length_mm, indent="    ") -> str:
    T = frame @ trans(*(np.asarray(centre_mm, float) * MM))
    return shape_xml(
        T, f'<cylinder radius="{radius_mm * MM:.12g}" length="{length_mm * MM:.12g}"/>', indent
    )


def sphere_xml(frame: np.ndarray, centre_mm, radius_mm, indent="    ") -> str:
    T = frame @ trans(*(np.asarray(centre_mm, float) * MM))
    return shape_xml(T, f'<sphere radius="{radius_mm * MM:.12g}"/>', indent)


def link_xml(name: str, collisions: list[str], comment: str = "") -> str:
    c = f"  <!-- {comment} -->\n" if comment else ""
    body = "\n".join(collisions)
    return (
        f'{c}  <link name="{name}">\n{body}\n  </link>'
        if collisions
        else f'{c}  <link name="{name}"/>'
    )


def joint_xml(
    name, parent, child, T, lower, upper, mimic=None, effort=5.0, velocity=1.0, comment=""
) -> str:
    c = f"  <!-- {comment} -->\n" if comment else ""
    m = ""
    if mimic is not None:
        m = (
            f'\n    <mimic joint="{mimic[0]}" multiplier="{mimic[1]:.16g}" '
            f'offset="{mimic[2]:.16g}"/>'
        )
    return (
        f'{c}  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    {origin_xml(T)}\n    <axis xyz="0 0 1"/>\n'
        f'    <limit lower="{lower:.16g}" upper="{upper:.16g}" effort="{effort}" '
        f'velocity="{velocity}"/>{m}\n  </joint>'
    )


# ---------------------------------------------------------------------------- the Barrett data
SPREAD = (0.0, 180.0)  # deg, J1 (d0) of fingers 1 and 2
PROXIMAL = (0.0, 140.0)  # deg, Barrett's own range (GraspIt: 0..144)
DISTAL_OFFSET = 40.0  # deg, DH theta3 = d/3 + 40
COUPLING = 1.0 / 3.0
DISTAL = (DISTAL_OFFSET, DISTAL_OFFSET + 48.0)  # deg: 40 + 144/3 (Barrett: distal 0..48)

# boxes in each GraspIt link frame (DH frame after Tx(a) Rx(alpha)), mm: (lo, hi)
KNUCKLE_BOXES = [
    ((-61.9, -33.5, -12.4), (14.4, -8.8, 12.4)),  # lower housing
    ((-16.0, -8.8, -12.4), (14.4, 12.5, 12.4)),
]  # raised part at the joint
PROXIMAL_BOX = ((-84.0, -11.8, -9.5), (7.7, 15.0, 9.4))
DISTAL_BOX = ((-65.5, -9.1, -11.5), (2.0, 10.7, 11.5))
# palm (palm frame), mm
PALM_BOXES = [
    ((-44.3, -26.5, -9.8), (44.3, 26.5, 0.0)),  # palm plate, face at z = 0
    ((-12.4, -64.4, -34.5), (12.4, 11.9, -9.8)),  # central column
    ((-12.4, -64.4, -9.8), (12.4, -34.0, 11.5)),
]  # finger 3 knuckle housing
PALM_BODY = ((0.0, 0.0, -58.7), 44.5, 48.4)  # cylinder: centre, r, length

BASES = {  # finger: (base transform in the palm frame, knuckle alpha or None for finger 3)
    "f1": (trans(25 * MM, 0, -1 * MM) @ rot("y", 180), -90.0),
    "f2": (trans(-25 * MM, 0, -1 * MM), 90.0),
    "f3": (trans(0, -50 * MM, -1 * MM) @ rot("y", -90) @ rot("z", -90), None),
}


def build() -> str:
    parts = []
    parts.append(
        link_xml(
            "palm",
            [box_xml(np.eye(4), lo, hi) for lo, hi in PALM_BOXES]
            + [cylinder_xml(np.eye(4), PALM_BODY[0], PALM_BODY[1], PALM_BODY[2])],
            "palm frame: origin at the centre of the palm face, +z = approach direction out of the "
            "face; x, y as GraspIt's Barrett palm (fingers 1, 2 at x = +/-25 mm, finger 3 at "
            "y = -50 mm)",
        )
    )
    for f, (base, alpha1) in BASES.items():
        if alpha1 is not None:
            # spread joint: Rz(d0 + 90) at the finger base; knuckle frame on the spread axis
            mimic = None if f == "f1" else ("spread", 1.0, 0.0)
            name = "spread" if f == "f1" else "f2_spread"
            parts.append(
                joint_xml(
                    name,
                    "palm",
                    f"{f}_knuckle",
                    base @ rot("z", 90.0),
                    SPREAD[0] * DEG,
                    SPREAD[1] * DEG,
                    mimic,
                    comment=(
                        "finger 1 spread, 0..180 deg, set by callers"
                        if f == "f1"
                        else "finger 2 spread: mimics `spread` (synchronous, mirrored by the base)"
                    ),
                )
            )
            gk = dh_tail(50.0, alpha1)  # GraspIt link1 frame in the knuckle frame
            parts.append(
                link_xml(f"{f}_knuckle", [box_xml(gk, lo, hi) for lo, hi in KNUCKLE_BOXES])
            )
            prox_parent, prox_origin = f"{f}_knuckle", gk @ rot("z", 5.0)
        else:
            prox_parent, prox_origin = "palm", base @ rot("z", 5.0)
        parts.append(
            joint_xml(
                f"{f}_proximal",
                prox_parent,
                f"{f}_proximal",
                prox_origin,
                PROXIMAL[0] * DEG,
                PROXIMAL[1] * DEG,
                comment=f"{f} proximal: DH theta2 = q + 5 deg (the 5 deg is in the origin); "
                "closing joint",
            )
        )
        gp = dh_tail(70.0, 0.0)
        parts.append(link_xml(f"{f}_proximal", [box_xml(gp, *PROXIMAL_BOX)]))
        parts.append(
            joint_xml(
                f"{f}_distal",
                f"{f}_proximal",
                f"{f}_distal",
                gp,
                DISTAL[0] * DEG,
                DISTAL[1] * DEG,
                (f"{f}_proximal", COUPLING, DISTAL_OFFSET * DEG),
                comment=f"{f} distal: q = q_proximal / 3 + 40 deg (= DH theta3); breakaway lets it "
                f"close alone up to 88 deg",
            )
        )
        gd = dh_tail(55.0, 0.0)
        parts.append(
            link_xml(
                f"{f}_distal", [box_xml(gd, *DISTAL_BOX)], "fingertip: (0.055, 0, 0) in this frame"
            )
        )
    return urdf_document("barrett", __doc__, "make_barrett_urdf.py", parts)


def urdf_document(robot: str, doc: str, script: str, parts: list[str]) -> str:
    """The URDF text: a header comment (the generator's docstring up to "Run:") and the parts."""
    header = doc.split("Run:")[0].strip().replace("--", "-")  # "--" is not allowed in XML comments
    return (
        '<?xml version="1.0"?>\n'
        f"<!-- GENERATED by src/hand_description/scripts/{script}: edit that, "
        "not this file.\n"
        f"{header}\n-->\n"
        f'<robot name="{robot}">\n' + "\n".join(parts) + "\n</robot>\n"
    )


def main():
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(build())
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
