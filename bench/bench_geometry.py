"""Cost and result of the engine against the triangle count of the object (contact regions,
contact/regions.py): spheres at 4 tessellations (320 to 20,480 triangles), a cylinder, a
mug-like annulus, a capsule (its side smoothly joined to its caps), a dense random object
(81,920 triangles), with the Barrett hand and the test parallel jaw. Prints, per object and
hand: load time (mesh features, built once at load), contact vertices per region, wrenches,
verdict, median time per phase; then the ratio of the 20k-sphere evaluation time to the
320-sphere one (target <= 2x) and the growth of the costs with the triangle count (log-log
slope; 1 = linear); and each sphere grasp's epsilon against the grasp on the true sphere it
approximates (the same final joints; contacts at the links' nearest points of the sphere):
the model's bias, not its spread across tessellations. All figures measured in this process.

    bash tools/in_env.sh python bench/bench_geometry.py [--repeat N]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src" / "grasp_quality_node"))

from grasp_quality.engine import Engine
from grasp_quality.experiments.reference import sphere_epsilon
from grasp_quality.model import registry

PHASES = ("configuration", "precheck", "closing", "contacts", "quality")


def _random_blob(subdivisions: int = 6, radius: float = 0.03, seed: int = 0) -> trimesh.Trimesh:
    """A dense, irregular closed object: an icosphere with smooth random bumps (+-20 %)."""
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    rng = np.random.default_rng(seed)
    v = m.vertices
    r = np.ones(len(v))
    for _ in range(6):
        k = rng.normal(size=3)
        r += 0.2 / 6 * np.sin(3.0 * v @ k + rng.uniform(0, 2 * math.pi))
    return trimesh.Trimesh(v * (radius * r)[:, None], m.faces)


def objects() -> dict[str, trimesh.Trimesh]:
    out = {
        f"sphere_{4**s * 20}": trimesh.creation.icosphere(subdivisions=s, radius=0.035)
        for s in (2, 3, 4, 5)
    }
    out["cylinder_20000"] = trimesh.creation.cylinder(radius=0.02, height=0.05, sections=5000)
    out["mug_8192"] = trimesh.creation.annulus(r_min=0.015, r_max=0.02, height=0.05, sections=1024)
    capsule = trimesh.creation.capsule(height=3.0, radius=1.0, count=[64, 64])  # 8,192 tris
    capsule.apply_scale(0.02)
    capsule.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))
    out["capsule_8192"] = capsule
    out["blob_81920"] = _random_blob()
    return out


def grasps(oid: str, mesh: trimesh.Trimesh) -> dict[str, tuple]:
    bottom = float(mesh.bounds[0][2])
    # the jaw's base plate 2 mm below the object (or its fingers' mid-height at its centre)
    g = {"jaw": ("jaw", oid, (0.0, 0.0, min(-0.03, bottom - 0.002)), (0, 0, 0, 1), {})}
    # Barrett, fingers spread 60 deg, palm 20 mm below the object
    g["barrett"] = (
        "barrett",
        oid,
        (0.0, 0.0, bottom - 0.02 - 0.0128),
        (0, 0, 0, 1),
        {"spread": 1.047},
    )
    return g


def _true_sphere_epsilon(ev, obj) -> float | None:
    """Epsilon of `ev`'s grasp on the sphere its mesh approximates (centre and radius from the
    mesh's bounds; `experiments.reference.sphere_epsilon`)."""
    lo, hi = obj.mesh.bounds
    return sphere_epsilon(ev, 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)))


def _slope(x, y) -> float:
    lx, ly = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    return float(np.polyfit(lx, ly, 1)[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="evaluations per grasp (median)")
    args = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="bench_geometry_"))
    meshes = objects()
    for oid, mesh in meshes.items():
        d = root / "objects" / oid
        d.mkdir(parents=True)
        mesh.export(d / f"{oid}.stl")
        (d / f"{oid}.yaml").write_text(f"mesh: {oid}.stl\nmaterial: plastic\nmass: 0.1\n")
    os.environ["GRASP_QUALITY_MODEL_PATH"] = os.pathsep.join(
        [str(ROOT / "test" / "data" / "models"), str(root)]
    )
    registry.clear_caches()
    engine = Engine()
    print(
        f"bench_geometry: median of {args.repeat} evaluations per grasp (after one warm-up);"
        " times in ms"
    )
    print(
        f"{'object':16s} {'tris':>6s} {'load':>7s} {'hand':8s} {'regions':>7s} "
        f"{'v/reg':>6s} {'wrench':>6s} {'total':>7s} "
        + " ".join(f"{p[:6]:>6s}" for p in PHASES)
        + "  verdict"
    )
    rows, truth = {}, {}
    for oid in meshes:
        t = time.perf_counter()
        obj = registry.load_object_by_id(oid)
        load = time.perf_counter() - t
        for hand, g in grasps(oid, obj.mesh).items():
            h, o, p, q, j = g
            engine.evaluate(h, o, p, q, j)  # warm-up: collision scene of the pair
            runs = []
            for _ in range(args.repeat):
                t = time.perf_counter()
                ev = engine.evaluate(h, o, p, q, j)
                runs.append((time.perf_counter() - t, ev.timings))
            total = statistics.median(r[0] for r in runs)
            phase = {ph: statistics.median(r[1].get(ph, 0.0) for r in runs) for ph in PHASES}
            nv = [len(pt.vertices) for pt in ev.patches]
            wrenches = sum(nv) * ev.cone_edges
            rows[(oid, hand)] = (len(obj.mesh.faces), load, total, phase)
            if oid.startswith("sphere_") and ev.quality is not None:
                truth[(oid, hand)] = (ev.quality.epsilon, _true_sphere_epsilon(ev, obj))
            if ev.quality is None:
                verdict = ev.message
            else:
                verdict = "force closure" if ev.quality.force_closure else "not force closure"
                verdict += f" (epsilon {ev.quality.epsilon:.4g})"
            print(
                f"{oid:16s} {len(obj.mesh.faces):6d} {1e3 * load:7.0f} {hand:8s} {len(nv):7d} "
                f"{max(nv, default=0):6d} {wrenches:6d} {1e3 * total:7.1f} "
                + " ".join(f"{1e3 * phase[ph]:6.1f}" for ph in PHASES)
                + f"  {verdict}"
            )
    print()
    spheres = [k for k in meshes if k.startswith("sphere_")]
    for hand in ("barrett", "jaw"):
        lo, hi = rows[(spheres[0], hand)], rows[(spheres[-1], hand)]
        # interleaved: the two evaluations one after the other, many times; the median of the
        # pairs' ratios (this machine's speed drifts by 1.5x within a minute: the table's
        # medians, taken a minute apart, can make the ratio anything from 1.5x to 2.8x)
        pair = [
            grasps(s, registry.load_object_by_id(s).mesh)[hand] for s in (spheres[0], spheres[-1])
        ]
        ratios = []
        for _ in range(max(9, 3 * args.repeat)):
            took = []
            for g in pair:
                t = time.perf_counter()
                engine.evaluate(*g)
                took.append(time.perf_counter() - t)
            ratios.append(took[1] / took[0])
        q1, med, q3 = np.percentile(ratios, [25, 50, 75])
        print(
            f"{hand}: evaluation time, {hi[0]}-triangle sphere / {lo[0]}-triangle sphere: "
            f"{med:.2f}x (median of {len(ratios)} interleaved pairs, quartiles {q1:.2f} to "
            f"{q3:.2f}; the table's medians give {hi[2] / lo[2]:.2f}x) (target <= 2x)"
        )
        tris = [rows[(s, hand)][0] for s in spheres]
        print(
            f"{hand}: growth with triangles over the spheres (log-log slope, 1 = linear): "
            f"evaluation {_slope(tris, [rows[(s, hand)][2] for s in spheres]):.2f}, contacts "
            f"{_slope(tris, [rows[(s, hand)][3]['contacts'] for s in spheres]):.2f}, closing "
            f"{_slope(tris, [rows[(s, hand)][3]['closing'] for s in spheres]):.2f}"
        )
    print(
        "epsilon on the tessellated sphere / on the true sphere (the same final joints, each "
        "contact at the link's nearest point of the true sphere, radial normal):"
    )
    for (oid, hand), (mesh_eps, true_eps) in truth.items():
        if true_eps is None:
            print(f"  {hand:8s} {oid:14s} {mesh_eps:.5f} / -: a contact link is inside the sphere")
        elif true_eps > 0:
            print(
                f"  {hand:8s} {oid:14s} {mesh_eps:.5f} / {true_eps:.5f} = {mesh_eps / true_eps:.3f}"
            )
        else:
            print(f"  {hand:8s} {oid:14s} {mesh_eps:.5g} / 0: not force closure on the true sphere")
    loads = [(rows[(k, "jaw")][0], rows[(k, "jaw")][1]) for k in meshes]
    print(
        "load (mesh features, once per object) vs triangles, log-log slope: "
        f"{_slope([a for a, _ in loads], [b for _, b in loads]):.2f}; "
        + ", ".join(f"{a} tris {1e3 * b:.0f} ms" for a, b in sorted(loads))
    )


if __name__ == "__main__":
    main()
