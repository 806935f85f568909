#!/usr/bin/env python3
"""`make demo`: reproduce Miller & Allen, "Examples of 3D Grasp Quality Computations" (ICRA 1999).

Runs inside the built environment (tools/in_env.sh, after tools/setup.sh):

1. starts the grasp_analyzer node (config/analyzer.yaml) as a subprocess, with its
   evaluate_grasp service (set-up ends when the service answers);
2. runs the grasp_search node over the paper's grid (config/search.yaml), its bag to
   bags/paper_grid (replaced on every run), and over the larger grid the paper's 82 valid
   positions call for (config/search_large.yaml, bag bags/paper_grid_large);
3. evaluates the paper's example grasps (config/examples.yaml) through the evaluate_grasp
   service (an rclpy client in this process);
4. reads the search records back from the bag (rosbags), draws the paper's figures 2 to 8 into
   out/figures/ and prints the table beside the paper's Table 1, with the comparisons that must
   hold (grasp_quality.experiments.paper), the grid summary and the wall time; the table also
   goes to out/demo_table.txt;
5. stops the node (SIGINT) and checks that it exited cleanly;
6. runs the grasp planner (grasp_search with strategy optimize: differential evolution, seed
   0, grasp_quality.experiments.planner) on the paper's set-up with the grid's budget of 105
   evaluations, through the same evaluate_grasp server (bags bags/paper_planner_<k>): y and z
   within the grid's bounds (spread 0), then with the spread and with the hand's rotation
   about its approach axis (yaw) freed; compares the best epsilon with the grid's and draws
   the convergence figure (best epsilon against evaluations, grid and planner on one plot).

Isolation: a ROS_DOMAIN_ID of its own and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, unless the
environment sets them. Exit status 0 when every comparison passes, 1 when one fails, 2 when the
demo could not run (a node did not start, a request failed).

Running the nodes and the service client are tools/nodes.py's (shared with the benchmarks).
"""

from __future__ import annotations

import os
import pathlib
import shutil
import signal
import sys
import time

import numpy as np
from nodes import (  # sets the ROS isolation on import (rclpy loads later, lazily)
    CONFIG,
    ROOT,
    AnalyzerProcess,
    ExampleClient,
    RunError,
    read_search_bag,
    run_search,
    search_wall_time,
)

from grasp_quality.contact.patches import ContactPatch
from grasp_quality.defaults import DEFAULT_CONE_EDGES
from grasp_quality.engine import GraspEvaluation, patch_counts, patch_point_contacts
from grasp_quality.experiments import paper
from grasp_quality.geometry.transforms import pose_matrix
from grasp_quality.model import registry
from grasp_quality.model.hand import full_joint_values, link_poses
from grasp_quality.status import PatchType, RecordStatus
from grasp_quality.wrench_space.quality import evaluate_contacts

OUT = ROOT / "out"
FIGURES = OUT / "figures"
BAGS = ROOT / "bags"


# ------------------------------------------------------------------------------------ data
def evaluation_from_response(response):
    """The core GraspEvaluation of an evaluate_grasp response: contacts, final joints and pose
    from the message; link poses from the hand model; the wrench space recomputed from the
    contacts (grasp_quality.wrench_space.quality.evaluate_contacts, the server's own
    computation)."""
    from grasp_quality_node.convert import CONTACT_TYPES, pose_arrays

    types = {v: k for k, v in CONTACT_TYPES.items()}
    gq = response.quality
    hand = registry.load_hand_by_id(gq.hand)
    pose = pose_matrix(*pose_arrays(gq.hand_pose))
    joints = dict(zip(gq.joint_state.name, (float(v) for v in gq.joint_state.position)))
    poses = {n: pose @ T for n, T in link_poses(hand, full_joint_values(hand, joints)).items()}
    patches = []
    for c in gq.contacts:
        vertices = np.array([[v.x, v.y, v.z] for v in c.vertices])
        patches.append(
            ContactPatch(
                link=c.link,
                type=types[c.type],
                vertices=vertices,
                position=np.array([c.position.x, c.position.y, c.position.z]),
                normal=np.array([c.normal.x, c.normal.y, c.normal.z]),
                mu=float(c.friction),
            )
        )
    origin = np.array([gq.torque_origin.x, gq.torque_origin.y, gq.torque_origin.z])
    quality = evaluate_contacts(
        *patch_point_contacts(patches),
        torque_origin=origin,
        max_radius=gq.max_radius,
        cone_edges=int(gq.cone_edges),
    )
    return GraspEvaluation(
        hand=gq.hand,
        object=gq.object,
        status=gq.status,
        message=response.message,
        pose=pose,
        joints=joints,
        link_poses=poses,
        patches=tuple(patches),
        quality=quality,
        torque_origin=origin,
        max_radius=gq.max_radius,
        cone_edges=int(gq.cone_edges),
        timings={"server": float(gq.compute_time)},
    )


def grid_summary(records):
    """Counts and the best record (highest epsilon, then volume) of the search records."""
    evaluated = [r for r in records if r["status"] == RecordStatus.EVALUATED]
    best = max(
        (r for r in evaluated if r["force_closure"]),
        key=lambda r: (r["epsilon"], r["volume"]),
        default=None,
    )
    return {
        "points": len(records),
        "valid": sum(r["status"] != RecordStatus.COLLISION for r in records),
        "collision": sum(r["status"] == RecordStatus.COLLISION for r in records),
        "errors": sum(r["status"] == RecordStatus.ERROR for r in records),
        "evaluated": len(evaluated),
        "force_closure": sum(r["force_closure"] for r in evaluated),
        "best": best,
    }


def preset_matches(record, example, tol=1e-9):
    """True when a grid record is the preset's pose (same position and orientation)."""
    if record is None:
        return False
    q1, q2 = record["quaternion"], np.asarray(example.quaternion, float)
    q2 = q2 / np.linalg.norm(q2)
    return bool(
        np.allclose(record["position"], example.position, atol=tol)
        and min(np.abs(q1 - q2).max(), np.abs(q1 + q2).max()) < 1e-6
    )


# ------------------------------------------------------------------------------------ table
def contact_counts(patches):
    """(point, line, plane) counts of the contact types."""
    counts = patch_counts(patches)
    return counts[PatchType.POINT], counts[PatchType.LINE], counts[PatchType.PLANE]


# ------------------------------------------------------------------------------------ planner
#: the planner's set-ups on the paper's search (config/search.yaml): label -> extra coordinates
#: (name, minimum, maximum) freed besides the grid's y and z within the grid's bounds
PLANNER_SETUPS = {
    "y, z (spread 0)": (),
    "y, z, spread": (("spread", 0.0, float(np.pi)),),
    "y, z, yaw (spread 0)": (("yaw", -float(np.pi) / 2, float(np.pi) / 2),),
}
PLANNER_SEED = 0


def planner_params_file(path, extra, evaluations, seed=PLANNER_SEED):
    """Write a grasp_search params file: config/search.yaml with strategy optimize, the grid's
    coordinates and bounds plus `extra` [(name, lo, hi)], `evaluations` and `seed`."""
    import yaml

    data = yaml.safe_load((CONFIG / "search.yaml").read_text())
    (node,) = data.values()
    p = node["ros__parameters"]
    p["strategy"], p["evaluations"], p["seed"] = "optimize", int(evaluations), int(seed)
    p["optimize.coordinates"] = list(p["grid.coordinates"]) + [e[0] for e in extra]
    p["optimize.minimum"] = [float(v) for v in p["grid.minimum"]] + [float(e[1]) for e in extra]
    p["optimize.maximum"] = [float(v) for v in p["grid.maximum"]] + [float(e[2]) for e in extra]

    class Quoted(yaml.SafeDumper):  # every string quoted: rcl reads a bare y as a bool
        pass

    Quoted.add_representer(
        str, lambda d, v: d.represent_scalar("tag:yaml.org,2002:str", v, style='"')
    )
    pathlib.Path(path).write_text(yaml.dump(data, Dumper=Quoted, sort_keys=False))
    return path


def planner_lines(runs, grid_best, evaluations):
    """The report's lines on the planner runs [(label, records from its bag, seconds)] and the
    verdicts: (lines, the y-z run matches the grid, a run with orientation freed beats it)."""
    lines = [
        f"Grasp planner (grasp_search, strategy optimize: differential evolution, seed "
        f"{PLANNER_SEED}, {evaluations} evaluations = the grid's points, bounds = the grid's; "
        "through the evaluate_grasp server):"
    ]
    matched = freed_higher = False
    for label, records, seconds in runs:
        fc = [r for r in records if r["force_closure"]]
        evaluated = sum(r["status"] == RecordStatus.EVALUATED for r in records)
        collisions = sum(r["status"] == RecordStatus.COLLISION for r in records)
        if not fc:
            lines.append(f"  {label}: no force-closure grasp in {len(records)} evaluations")
            continue
        best = max(fc, key=lambda r: (r["epsilon"], r["volume"]))
        values = ", ".join(
            f"{n} {v * 1000:+.1f} mm" if n in ("x", "y", "z") else f"{n} {np.degrees(v):+.1f} deg"
            for n, v in zip(best["coordinates"], best["values"])
        )
        verdict = ">=" if best["epsilon"] >= grid_best else "<"
        lines.append(
            f"  {label}: best epsilon {best['epsilon']:.4f} {verdict} grid best {grid_best:.4f}, "
            f"at evaluation {best['index'] + 1} (generation {best['iteration']}; {values}); "
            f"{len(records)} evaluations, {evaluated} evaluated by the server, {collisions} "
            f"in collision (pre-check); {seconds:.1f} s"
        )
        if label.startswith("y, z (") and best["epsilon"] >= grid_best:
            matched = True
        if "yaw" in label and best["epsilon"] > grid_best:
            freed_higher = True
    return lines, matched, freed_higher


def best_curve(records):
    """(n,) the best epsilon after each of the records in index order (0 before any force
    closure): a convergence curve."""
    eps = [
        r["epsilon"] if r["force_closure"] else 0.0
        for r in sorted(records, key=lambda r: r["index"])
    ]
    return np.maximum.accumulate(np.array(eps)) if eps else np.zeros(0)


def format_table(
    examples,
    evaluations,
    checks,
    ranking,
    grid,
    grid_ok,
    times,
    figures,
    bag,
    search_line="",
    large=None,
    planner=None,
):
    """The demo's report as text."""
    lines = []
    add = lines.append
    add(
        'Miller & Allen, "Examples of 3D Grasp Quality Computations" (ICRA 1999): the example '
        "grasps of section 4"
    )
    add(
        "Our hand and handset models are our own, not the paper's (link shapes, the handset "
        "mesh), so epsilon and volume"
    )
    add(
        "differ from its Table 1; the comparisons the paper draws must hold (below). Torque "
        "scale r = max radius of the"
    )
    add(
        f"handset from its centre of gravity; {DEFAULT_CONE_EDGES}-sided friction pyramids; sum "
        "of normal forces "
        "<= 1 (the paper's choices)."
    )
    add("")
    head = (
        f"{'grasp':<30} {'hand':<8} {'force closure':<13} {'epsilon':>8} {'volume':>8}   "
        f"{'contacts point/line/plane':<25}  {'paper epsilon':>13} {'paper volume':>12}"
    )
    add(head)
    add("-" * len(head))
    for name, ex in examples.items():
        ev = evaluations[name]
        q = ev.quality
        pts, lns, pls = contact_counts(ev.patches)
        paper_eps, paper_vol = ex.paper if ex.paper else (None, None)
        add(
            f"{ex.label:<30} {ex.hand:<8} {'yes' if q.force_closure else 'no':<13} "
            f"{q.epsilon:>8.4f} {q.volume:>8.4f}   {f'{pts} / {lns} / {pls}':<25}  "
            + (
                f"{paper_eps:>13.4g} {paper_vol:>12.4g}"
                if paper_eps is not None
                else f"{'-':>13} {'-':>12}"
            )
        )
    add(
        "(The paper's Table 1 lists grasps 1 to 4; the unstable grip of its figure 3 has no "
        "row there.)"
    )
    add("")
    add("Comparisons that must hold (grasp_quality.experiments.paper.paper_checks):")
    for c in checks:
        add(f"  {'PASS' if c.passed else 'FAIL'}  {c.name}: {c.detail}")
    add(
        f"  {'PASS' if grid_ok else 'FAIL'}  grasp 3 is the best point of the grid search: "
        + (
            f"grid best at {_pos(grid['best']['position'])}, preset at "
            f"{_pos(examples['grasp3'].position)}"
            if grid["best"]
            else "no force-closure point"
        )
    )
    same, by_eps, by_vol = ranking
    add(
        "Reported, not checked: volume ranks the grasps as epsilon does? "
        + ("yes" if same else "no")
        + f" (epsilon: {_order(by_eps)}; volume: {_order(by_vol)}; "
        "the paper: yes, 3 > 1 > 2 > 4)"
    )
    add("")
    best = grid["best"]
    add(
        f"Grid search (config/search.yaml): {grid['points']} grid points, {grid['valid']} valid "
        f"(the open hand clear of the handset; the paper had {paper.PAPER_GRID_VALID}), "
        f"{grid['collision']} in collision, {grid['errors']} errors; {grid['evaluated']} "
        f"evaluated, {grid['force_closure']} force closure"
    )
    if best:
        add(
            f"  best: epsilon {best['epsilon']:.4f}, volume {best['volume']:.4f} at grid point "
            f"{best['index']} (offsets "
            + ", ".join(f"{v * 1000:+.0f} mm" for v in best["values"])
            + f"), palm centre {_pos(best['position'])}"
        )
    if search_line:
        add(f"  {search_line}")
    add(f"  bag: {bag} (rosbags / any MCAP reader)")
    if large is not None:
        lg, lbag = large
        add(
            f"Larger grid (config/search_large.yaml, y -150..150 mm, z -90..90 mm): "
            f"{lg['points']} grid points, {lg['valid']} valid (the paper had "
            f"{paper.PAPER_GRID_VALID}), {lg['collision']} in collision, {lg['errors']} errors; "
            f"{lg['evaluated']} evaluated, {lg['force_closure']} force closure"
        )
        if lg["best"]:
            add(
                f"  best: epsilon {lg['best']['epsilon']:.4f} at palm centre "
                f"{_pos(lg['best']['position'])}; {lg['past_ends']} of the valid points have "
                "the palm centre past the handset's ends"
            )
        add(f"  bag: {lbag}")
    if planner is not None:
        lines_, matched, freed = planner
        add("")
        for line in lines_:
            add(line)
        add(
            f"  {'PASS' if matched else 'FAIL'}  the planner on y, z reaches the grid's best "
            "epsilon within the grid's number of points"
        )
        add(
            f"  {'PASS' if freed else 'FAIL'}  with the orientation freed (yaw) it finds a "
            "higher epsilon than the grid's best"
        )
    add("")
    add(
        f"Wall time: set-up {times['setup']:.1f} s (analyzer node start until its service "
        f"is up), work {times['work']:.1f} s = grid search {times['search']:.1f} s + "
        f"{len(examples)} example grasps through the service {times['examples']:.2f} s + "
        + (
            f"larger grid {times['large']:.1f} s + planner {times['planner']:.1f} s + "
            if "large" in times
            else ""
        )
        + f"bag, figures and table {times['report']:.1f} s; total {times['total']:.1f} s"
    )
    add(
        f"  (the paper's grid search: {paper.PAPER_SEARCH_SECONDS / 60:.0f} min for "
        f"{paper.PAPER_GRID_VALID} positions on 1999 hardware)"
    )
    add("")
    add(f"Figures ({_rel(FIGURES)}/):")
    for path, what in figures:
        add(f"  {pathlib.Path(path).name:<36} {what}")
    return "\n".join(lines)


#: The measures the demo asks for beyond the paper's two (README, Measures), and the robust
#: sampling: 8 samples, 1 mm, 0.01 rad, 10 % friction, seed 0.
DEMO_MEASURES = [
    "epsilon_l1",
    "epsilon_linf",
    "volume_linf",
    "gravity_resistance",
    "min_singular_value",
    "isotropy",
    "robust_epsilon_mean",
    "force_closure_probability",
]


#: The measures of the figure comparing the paper's grasps (out/figures/measures.png), with
#: the short unit under each panel's title: N/N is newtons per newton of normal force (total for
#: L1, each contact's for L-infinity); the wrench space's torque is divided by r.
FIGURE_MEASURES = {
    "epsilon_l1": "N/N total",
    "epsilon_linf": "N/N each contact",
    "gravity_resistance": "N/N total, gravity -z",
    "robust_epsilon_mean": "N/N total, 8 samples",
    "robust_epsilon_p05": "N/N total, 8 samples",
    "force_closure_probability": "fraction",
    "min_singular_value": "N/N",
    "isotropy": "ratio",
}


def ask_measures(req):
    """Set the demo's measure fields on an EvaluateGrasp request: gravity along -z of the
    handset's frame (the handset lying on its back)."""
    req.measures = list(dict.fromkeys([*DEMO_MEASURES, *FIGURE_MEASURES]))
    req.gravity_direction.z = -1.0
    req.samples, req.translation_sigma, req.rotation_sigma = 8, 1e-3, 0.01
    req.friction_sigma, req.seed = 0.1, 0


def format_measures(examples, responses, seconds):
    """The measures table: one row per example grasp, one column per DEMO_MEASURES name."""
    short = {
        "epsilon_l1": "eps_L1",
        "epsilon_linf": "eps_Linf",
        "volume_linf": "vol_Linf",
        "gravity_resistance": "gravity",
        "min_singular_value": "sigma_min",
        "isotropy": "isotropy",
        "robust_epsilon_mean": "robust_eps",
        "force_closure_probability": "P(FC)",
    }
    head = f"{'grasp':<28}" + "".join(f"{short[n]:>11}" for n in DEMO_MEASURES)
    lines = [
        "Measures beyond the paper (evaluate_grasp measures; gravity along -z; robust: 8 "
        "samples, 1 mm, 0.01 rad, 10 % friction, seed 0):",
        head,
        "-" * len(head),
    ]
    for name, ex in examples.items():
        r = responses[name]
        if not r.success:
            lines.append(f"{ex.label:<28} refused: {r.message}")
            continue
        got = {m.name: m.value for m in r.measures}
        lines.append(f"{ex.label:<28}" + "".join(f"{got[n]:>11.4g}" for n in DEMO_MEASURES))
    lines.append(
        "eps: N per N of total (L1) or each contact's (Linf) normal force; vol_Linf estimated "
        "beyond small grasps; gravity: N per N of total normal force (README, Measures)."
    )
    lines.append(f"These {len(responses)} requests took {seconds:.1f} s (not in the times above).")
    return "\n".join(lines)


def _pos(p):
    return "(" + ", ".join(f"{v * 1000:.2f}" for v in p) + ") mm"


def _order(names):
    return " > ".join(n.replace("grasp", "") for n in names)


def _rel(path):
    try:
        return str(pathlib.Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


# ------------------------------------------------------------------------------------ main
def main():
    from grasp_quality.experiments.drawing import convergence_figure, measures_figure
    from grasp_quality.experiments.paper_figures import paper_figures

    t0 = time.perf_counter()
    OUT.mkdir(parents=True, exist_ok=True)
    FIGURES.mkdir(parents=True, exist_ok=True)
    examples = paper.load_examples(CONFIG / "examples.yaml")
    bag = BAGS / "paper_grid"  # the demo's own bags, replaced on every run
    bag_large = BAGS / "paper_grid_large"
    for b in (bag, bag_large):
        if b.exists():
            shutil.rmtree(b)
    print(
        f"demo: ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}, discovery "
        f"{os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}; starting grasp_analyzer ...",
        flush=True,
    )
    analyzer = AnalyzerProcess(OUT / "demo_analyzer.log")
    client = None
    try:
        client = ExampleClient()
        if not client.wait(60.0, [analyzer]):
            raise RunError(
                "grasp_analyzer did not offer evaluate_grasp within 60 s:\n"
                + analyzer.output()[-3000:]
            )
        t_setup = time.perf_counter()

        print(f"demo: grid search (config/search.yaml), bag {_rel(bag)} ...", flush=True)
        code, search_seconds, search_out, _ = run_search(bag, OUT / "demo_search.log")
        if code != 0:
            raise RunError(f"grasp_search exited with {code}:\n{search_out[-3000:]}")
        t_search = time.perf_counter()

        print("demo: the example grasps through evaluate_grasp ...", flush=True)
        evaluations, answers = {}, {}
        for name, ex in examples.items():
            response, rtt = client.call(ex.hand, ex.object, ex.position, ex.quaternion, ex.joints)
            if not response.success:
                raise RunError(
                    f"{name} ({ex.label}): evaluate_grasp answered success false: "
                    f"{response.message}"
                )
            ev = evaluation_from_response(response)
            if abs(ev.quality.epsilon - response.epsilon) > 1e-9 or abs(
                ev.quality.volume - response.volume
            ) > 1e-9 * max(1.0, response.volume):
                raise RunError(
                    f"{name}: the wrench space rebuilt from the response's contacts "
                    f"(epsilon {ev.quality.epsilon}) differs from the server's "
                    f"({response.epsilon})"
                )
            evaluations[name], answers[name] = ev, (response, rtt)
        t_examples = time.perf_counter()
        print("demo: the measures beyond the paper through evaluate_grasp ...", flush=True)
        measures = {
            name: client.call(
                ex.hand, ex.object, ex.position, ex.quaternion, ex.joints, 300.0, ask_measures
            )[0]
            for name, ex in examples.items()
        }
        measures_seconds = time.perf_counter() - t_examples

        print(
            f"demo: grid search on the larger grid (config/search_large.yaml), bag "
            f"{_rel(bag_large)} ...",
            flush=True,
        )
        code, _, large_out, _ = run_search(
            bag_large, OUT / "demo_search_large.log", params_file=CONFIG / "search_large.yaml"
        )
        if code != 0:
            raise RunError(
                f"grasp_search (search_large.yaml) exited with {code}:\n{large_out[-3000:]}"
            )
        t_large = time.perf_counter()

        planner_runs = []
        for k, (label, extra) in enumerate(PLANNER_SETUPS.items()):
            n = len(read_search_bag(bag))
            pbag = BAGS / f"paper_planner_{k}"
            if pbag.exists():
                shutil.rmtree(pbag)
            params_file = planner_params_file(OUT / f"demo_planner_{k}.yaml", extra, n)
            print(
                f"demo: grasp planner, {label}, {n} evaluations, bag {_rel(pbag)} ...", flush=True
            )
            code, seconds, p_out, _ = run_search(
                pbag, OUT / f"demo_planner_{k}.log", params_file=params_file
            )
            if code != 0:
                raise RunError(
                    f"grasp_search (planner, {label}) exited with {code}:\n{p_out[-3000:]}"
                )
            planner_runs.append((label, pbag, seconds))
        t_planner = time.perf_counter()
    finally:
        if client is not None:
            client.close()
        code = analyzer.stop()
    if code not in (0, -signal.SIGINT):
        print(
            f"demo: warning: grasp_analyzer exited with {code} (log {_rel(analyzer.log_path)})",
            file=sys.stderr,
        )

    records = read_search_bag(bag)
    grid = grid_summary(records)
    grid_ok = preset_matches(grid["best"], examples["grasp3"])
    qualities = {n: ev.quality for n, ev in evaluations.items()}
    checks = paper.paper_checks(qualities)
    ranking = paper.volume_ranking(qualities)
    grid_data = {
        "positions": np.array([r["position"] for r in records]),
        "epsilon": np.array([r["epsilon"] for r in records]),
        "status": np.array([r["status"] for r in records]),
        "best": None
        if grid["best"] is None
        else [r["index"] for r in records].index(grid["best"]["index"]),
    }
    large_records = read_search_bag(bag_large)
    large = grid_summary(large_records)
    ends = registry.load_object_by_id("phone").mesh.bounds[:, 1]
    large["past_ends"] = sum(
        r["status"] != RecordStatus.COLLISION and not ends[0] <= r["position"][1] <= ends[1]
        for r in large_records
    )
    large_data = {
        "positions": np.array([r["position"] for r in large_records]),
        "epsilon": np.array([r["epsilon"] for r in large_records]),
        "status": np.array([r["status"] for r in large_records]),
        "best": None
        if large["best"] is None
        else [r["index"] for r in large_records].index(large["best"]["index"]),
    }

    budget = grid["points"]
    runs = [(label, read_search_bag(pbag), seconds) for label, pbag, seconds in planner_runs]
    grid_best = grid["best"]["epsilon"] if grid["best"] else 0.0
    planner = planner_lines(runs, grid_best, budget)

    print("demo: figures ...", flush=True)
    written = paper_figures(FIGURES, evaluations, examples, grid=grid_data, large_grid=large_data)
    written.append(
        (
            convergence_figure(
                FIGURES / "convergence.png",
                [("grid search (config/search.yaml), index order", best_curve(records))]
                + [
                    (f"planner, {label}, seed {PLANNER_SEED}", best_curve(recs))
                    for label, recs, _ in runs
                ],
                title="Best epsilon against evaluations: the paper's grid and the grasp planner",
                caption=f"Palm against the handset's +x side face; the planner (differential "
                "evolution, through grasp_search and the evaluate_grasp server) within the grid's "
                f"bounds and its {budget} points. Collisions count as evaluations (the pre-check "
                "rejects them before any server).",
            ),
            "convergence: best epsilon against evaluations, grid search and planner",
        )
    )
    measures_png = measures_figure(
        FIGURES / "measures.png",
        {
            ex.label: {m.name: m.value for m in measures[name].measures}
            for name, ex in examples.items()
            if measures[name].success
        },
        list(FIGURE_MEASURES),
        units=FIGURE_MEASURES,
        title="Measures beyond the paper for its grasps (evaluate_grasp measures)",
        caption="One panel per measure (README, Measures beyond the paper), one bar per grasp. "
        "Gravity along -z of the object's frame; robust measures over 8 perturbed evaluations "
        "(1 mm, 0.01 rad, 10 % friction, seed 0). A grasp that is not force closure has epsilon "
        "0 and may still resist gravity (the figure-3 grip).",
    )
    t_end = time.perf_counter()
    own = search_wall_time(search_out)
    search_line = (
        (
            f"search node: wall time {own[0]:.2f} s (pre-check {own[1]:.2f} s"
            + (f", evaluation phase {own[2]:.2f} s" if own[2] else "")
            + f") for {grid['evaluated']} evaluated points; process {search_seconds:.2f} s "
            "including its start-up"
        )
        if own
        else ""
    )
    times = {
        "setup": t_setup - t0,
        "search": t_search - t_setup,
        "examples": t_examples - t_search,
        # the measures beyond the paper are timed apart (printed with their own table)
        "large": t_large - t_examples - measures_seconds,
        "planner": t_planner - t_large,
        "report": t_end - t_planner,
        "work": t_end - t_setup - measures_seconds,
        "total": t_end - t0 - measures_seconds,
    }
    table = format_table(
        examples,
        evaluations,
        checks,
        ranking,
        grid,
        grid_ok,
        times,
        written,
        _rel(bag),
        search_line,
        large=(large, _rel(bag_large)),
        planner=planner,
    )
    print()
    print(table)
    (OUT / "demo_table.txt").write_text(table + "\n")
    extra = format_measures(examples, measures, measures_seconds)
    print()
    print(extra)
    (OUT / "demo_measures.txt").write_text(extra + "\n")
    print(f"(the measures of every grasp, as a figure: {_rel(measures_png)})")
    print(f"\n(table also in {_rel(OUT / 'demo_table.txt')}; node logs in {_rel(OUT)}/demo_*.log)")
    return 0 if all(c.passed for c in checks) and grid_ok and all(planner[1:]) else 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RunError as exc:
        print(f"demo: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("demo: interrupted (the nodes were stopped)", file=sys.stderr)
        sys.exit(130)
