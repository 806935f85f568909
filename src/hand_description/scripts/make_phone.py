#!/usr/bin/env python3
"""Generate the telephone handset mesh: objects/phone/phone.stl (metres, origin at the COG).

Our own model after the *published shape* of GraspIt's primitive handset
(graspit-simulator/graspit, models/objects/primitives/phone.iv; numbers only, nothing copied):
three boxes, sizes in mm as (x, y, z) = (width, height, depth) of Open Inventor's `Cube`:

    body         56 x 106 x 28   translation (0, -6, 7)
    ear piece    56 x  50 x 46   RotationXYZ x -0.15 rad, then translation (0, 65, 5)
    mouth piece  56 x  50 x 35   RotationXYZ x +0.30 rad, then translation (0, -73, 19)

Transform order.  Open Inventor post-multiplies each transform node onto the current matrix, so a
`RotationXYZ` followed by a `Transform { translation t }` maps a cube vertex v to R (v + t): the
translation is expressed in the rotated frame and the box centre lands at R t, not at t.  This is
the reading that gives the published size (GraspIt's polyhedral handset models/objects/phone.iv
measures 57 x 203 x 52 mm): the ear and mouth pieces hang below the handle (towards -z) at the two
ends of it, as on a real handset.  The other reading (centre at t) would put the mouth piece above
the handle and make the handset about 62 mm deep.

All three boxes share the x extent [-28, 28] mm and rotate about x, so the union is a prism along
x over the 2-D union of three rectangles in the (y, z) plane.  We compute that polygon union here
(exact segment splitting, no library), drop collinear vertices, triangulate the two end caps
(ear clipping, then Lawson flips to a constrained Delaunay triangulation: no needless slivers)
and split each side face into two triangles.  Every planar face of the solid is therefore one
flat face region (one quad = 2 triangles on the sides; the caps are each one plane).

The object frame: axes as in the published model (x across the handset, y along it with the ear
piece at +y and the mouth piece at -y, z out of the handle's back, the pieces at -z), origin
moved to the centre of gravity of the solid at uniform density (the paper draws the handset's axes
through its centre of gravity; GraspIt's handset declares `cog 0 0 0`).  Torques are taken about
that origin.

Usage:  python3 make_phone.py [--out PATH] [--check]
        --check compares the committed file with a fresh build and exits 1 when they differ.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

MM = 1e-3  # metres per millimetre
HALF_WIDTH_MM = 28.0  # half of the shared x extent (56 mm)

#: (centre_y, centre_z, size_y, size_z, rotation about x in rad), mm; centre before the rotation
BOXES_MM = (
    ("body", -6.0, 7.0, 106.0, 28.0, 0.0),
    ("ear_piece", 65.0, 5.0, 50.0, 46.0, -0.15),
    ("mouth_piece", -73.0, 19.0, 50.0, 35.0, 0.3),
)

EPS = 1e-9  # mm; geometric tolerance of the 2-D union

DEFAULT_OUT = Path(__file__).resolve().parent.parent / "objects" / "phone" / "phone.stl"


# ----------------------------------------------------------------------------- 2-D polygon union
def _rect(cy, cz, sy, sz, angle):
    """(4, 2) CCW corners in (y, z) of a rectangle translated by (cy, cz) then rotated about x:
    p' = R(angle) (p + c)  (Open Inventor order, see the module docstring)."""
    hy, hz = sy / 2.0, sz / 2.0
    local = np.array([[-hy, -hz], [hy, -hz], [hy, hz], [-hy, hz]]) + [cy, cz]
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])  # rotation about +x acts on (y, z) like this
    return local @ rot.T


def _cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def _segment_params(p, q, a, b):
    """Parameters t in (0, 1) along p->q where segment a->b crosses it (proper crossings)."""
    r, s = q - p, b - a
    den = _cross(r, s)
    if abs(den) < EPS:  # parallel (collinear overlaps do not occur for these three boxes)
        return []
    t = _cross(a - p, s) / den
    u = _cross(a - p, r) / den
    if EPS < t < 1 - EPS and -EPS <= u <= 1 + EPS:
        return [t]
    return []


def _inside_convex(pt, poly):
    """True when pt is strictly inside the CCW convex polygon (beyond EPS of every edge)."""
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        e = b - a
        if _cross(e, pt - a) / np.linalg.norm(e) <= 1e-7:
            return False
    return True


def union_polygon(rects):
    """Boundary of the union of CCW convex polygons, as one CCW vertex loop (m, 2).

    Every edge is split where other polygons' edges cross it; the pieces whose midpoints lie
    outside every other polygon are the union's boundary; they are chained end to end.
    """
    pieces = []
    for i, poly in enumerate(rects):
        for k in range(len(poly)):
            p, q = poly[k], poly[(k + 1) % len(poly)]
            ts = [0.0, 1.0]
            for j, other in enumerate(rects):
                if j == i:
                    continue
                for m in range(len(other)):
                    ts += _segment_params(p, q, other[m], other[(m + 1) % len(other)])
            ts = sorted(ts)
            for t0, t1 in zip(ts[:-1], ts[1:]):
                if t1 - t0 < 1e-12:
                    continue
                a, b = p + t0 * (q - p), p + t1 * (q - p)
                mid = (a + b) / 2
                if not any(_inside_convex(mid, other) for j, other in enumerate(rects) if j != i):
                    pieces.append((a, b))
    # chain the pieces: each start point matches exactly one end point
    loop = [pieces[0][0], pieces[0][1]]
    used = {0}
    while len(used) < len(pieces):
        tail = loop[-1]
        nxt = [
            n
            for n, (a, _) in enumerate(pieces)
            if n not in used and np.linalg.norm(a - tail) < 1e-6
        ]
        if len(nxt) != 1:
            raise RuntimeError(f"union boundary does not chain at {tail} ({len(nxt)} candidates)")
        used.add(nxt[0])
        loop.append(pieces[nxt[0]][1])
    if np.linalg.norm(loop[-1] - loop[0]) > 1e-6:
        raise RuntimeError("union boundary is not one closed loop (holes or islands?)")
    return _drop_collinear(np.array(loop[:-1]))


def _drop_collinear(loop, tol=1e-9):
    keep = []
    n = len(loop)
    for i in range(n):
        a, b, c = loop[i - 1], loop[i], loop[(i + 1) % n]
        if abs(_cross(b - a, c - b)) > tol * np.linalg.norm(b - a) * np.linalg.norm(c - b):
            keep.append(b)
    return np.array(keep)


def polygon_area_centroid(loop):
    """Signed area (positive for CCW) and centroid of a simple polygon (m, 2)."""
    x, y = loop[:, 0], loop[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    area = c.sum() / 2.0
    return area, np.array([((x + xn) * c).sum(), ((y + yn) * c).sum()]) / (6.0 * area)


# ----------------------------------------------------------------------------- cap triangulation
def _min_angle(a, b, c):
    angs = []
    for p, q, r in ((a, b, c), (b, c, a), (c, a, b)):
        u, v = q - p, r - p
        angs.append(math.atan2(abs(_cross(u, v)), float(np.dot(u, v))))
    return min(angs)


def _point_in_triangle(p, a, b, c):
    """True when p is inside or on the boundary of the CCW triangle abc (a vertex on the
    diagonal of an ear would leave a zero-area remainder and a T-junction)."""
    return (
        _cross(b - a, p - a) >= -EPS
        and _cross(c - b, p - b) >= -EPS
        and _cross(a - c, p - c) >= -EPS
    )


def triangulate(loop):
    """Triangles (index triples, CCW) of a simple CCW polygon: best-angle ear clipping, then
    Lawson flips of interior diagonals until the triangulation is constrained Delaunay."""
    idx = list(range(len(loop)))
    tris = []
    while len(idx) > 3:
        best, best_q = None, -1.0
        for k in range(len(idx)):
            i, j, m = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = loop[i], loop[j], loop[m]
            if _cross(b - a, c - b) <= EPS:  # reflex or flat corner: not an ear
                continue
            if any(_point_in_triangle(loop[o], a, b, c) for o in idx if o not in (i, j, m)):
                continue
            q = _min_angle(a, b, c)
            if q > best_q:
                best, best_q = k, q
        if best is None:
            raise RuntimeError("ear clipping found no ear (polygon not simple?)")
        k = best
        tris.append((idx[k - 1], idx[k], idx[(k + 1) % len(idx)]))
        del idx[k]
    tris.append(tuple(idx))
    return _lawson_flips(loop, tris)


def _lawson_flips(pts, tris):
    boundary = {frozenset((i, (i + 1) % len(pts))) for i in range(len(pts))}
    tris = [list(t) for t in tris]
    for _ in range(1000):
        flipped = False
        edges = {}
        for n, t in enumerate(tris):
            for e in range(3):
                key = frozenset((t[e], t[(e + 1) % 3]))
                edges.setdefault(key, []).append(n)
        for key, owners in edges.items():
            if key in boundary or len(owners) != 2:
                continue
            n1, n2 = owners
            i, j = tuple(key)
            a = next(v for v in tris[n1] if v not in key)
            b = next(v for v in tris[n2] if v not in key)
            # the quad a-i-b-j must be strictly convex for the flip to be valid
            old = min(_min_angle(pts[a], pts[i], pts[j]), _min_angle(pts[b], pts[i], pts[j]))
            new = min(_min_angle(pts[i], pts[a], pts[b]), _min_angle(pts[j], pts[a], pts[b]))
            if new <= old + 1e-12:
                continue
            cross_ab_i = _cross(pts[b] - pts[a], pts[i] - pts[a])
            cross_ab_j = _cross(pts[b] - pts[a], pts[j] - pts[a])
            cross_ij_a = _cross(pts[j] - pts[i], pts[a] - pts[i])
            cross_ij_b = _cross(pts[j] - pts[i], pts[b] - pts[i])
            if not (cross_ab_i * cross_ab_j < 0 and cross_ij_a * cross_ij_b < 0):
                continue
            t1, t2 = (a, i, b), (a, b, j)
            fix = [
                t
                if _cross(pts[t[1]] - pts[t[0]], pts[t[2]] - pts[t[0]]) > 0
                else (t[0], t[2], t[1])
                for t in (t1, t2)
            ]
            tris[n1], tris[n2] = list(fix[0]), list(fix[1])
            flipped = True
            break
        if not flipped:
            break
    return [tuple(t) for t in tris]


# ----------------------------------------------------------------------------- the solid
def phone_profile_mm():
    """The handset's (y, z) profile in mm, CCW, in the published (un-centred) frame."""
    rects = [_rect(cy, cz, sy, sz, ang) for _, cy, cz, sy, sz, ang in BOXES_MM]
    return union_polygon(rects)


def build_phone_mesh():
    """The handset as a trimesh.Trimesh in metres, origin at its centre of gravity.

    Returns (mesh, info) with info holding the profile (mm, centred), the COG shift (m, in the
    published frame) and the prism's analytic volume (m^3).
    """
    import trimesh

    loop = phone_profile_mm()
    area, centroid = polygon_area_centroid(loop)
    if area <= 0:
        raise RuntimeError("profile is not counter-clockwise")
    loop = loop - centroid  # the COG of the uniform prism is (0, centroid) (x extent symmetric)
    n = len(loop)
    w = HALF_WIDTH_MM
    verts = (
        np.vstack(
            [np.column_stack([np.full(n, -w), loop]), np.column_stack([np.full(n, +w), loop])]
        )
        * MM
    )
    faces = []
    for a, b, c in triangulate(loop):
        faces.append((n + a, n + b, n + c))  # +x cap, CCW seen from +x
        faces.append((a, c, b))  # -x cap, reversed
    for i in range(n):
        j = (i + 1) % n
        faces.append((i, j, n + j))  # side quad i-j, outward
        faces.append((i, n + j, n + i))
    mesh = trimesh.Trimesh(vertices=verts, faces=np.array(faces), process=False)
    info = {
        "profile_mm": loop,
        "cog_shift_m": np.array([0.0, centroid[0], centroid[1]]) * MM,
        "volume_m3": area * 2 * w * MM**3,
    }
    return mesh, info


def _check(mesh):
    assert mesh.is_watertight, "mesh not watertight"
    assert mesh.is_winding_consistent, "winding not consistent"
    assert mesh.volume > 0, "mesh inside out"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument(
        "--check",
        action="store_true",
        help="compare the existing file with a fresh build instead of writing",
    )
    args = ap.parse_args(argv)

    import trimesh

    mesh, info = build_phone_mesh()
    _check(mesh)
    if args.check:
        old = trimesh.load(args.out, force="mesh")
        same = (
            len(old.faces) == len(mesh.faces)
            and abs(old.volume - mesh.volume) < 1e-9
            and np.allclose(
                np.sort(old.vertices, axis=0), np.sort(mesh.vertices, axis=0), atol=1e-7
            )
        )
        print(f"{args.out}: {'up to date' if same else 'DIFFERS from a fresh build'}")
        return 0 if same else 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    mesh.export(args.out, file_type="stl")  # binary STL
    ext = mesh.bounds[1] - mesh.bounds[0]
    print(f"wrote {args.out}: {len(mesh.vertices)} vertices, {len(mesh.faces)} triangles")
    print(
        f"  extents {ext[0] * 1e3:.1f} x {ext[1] * 1e3:.1f} x {ext[2] * 1e3:.1f} mm, "
        f"volume {mesh.volume * 1e6:.1f} cm^3 (analytic {info['volume_m3'] * 1e6:.1f})"
    )
    print(
        f"  COG of the published frame moved to the origin: shift "
        f"{np.round(info['cog_shift_m'] * 1e3, 3).tolist()} mm; "
        f"max radius {np.linalg.norm(mesh.vertices, axis=1).max() * 1e3:.1f} mm"
    )
    print("  profile (y, z) mm, centred:", np.round(info["profile_mm"], 2).tolist())
    return 0


if __name__ == "__main__":
    sys.exit(main())
