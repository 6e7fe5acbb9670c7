"""Manuals as they are drawn: steps that add several parts (issue 36), against the same manuals
drawn one part a step, in the same run.

    python benchmarks/manuals.py [--assemblies table gearbox hard/bolted_channel ...] [--size PX]
                                 [--forms single identical pairs no_hidden] [--out results/manuals.json]

For each assembly (default: every bundled one; hard/NAME for assets/hard/NAME) the manual is
drawn in the standard isometric view (at --size px; default 224, a hard assembly 448 as its own
benchmark draws it), in each form:

- single: one part a step (Algorithm 1 as the thesis has it);
- identical: runs of consecutive identical parts in one step (the table's four legs, three
  bolts, three nuts);
- pairs: every two consecutive parts in one step;
- no_hidden: one part a step, drawn without hidden lines (as many manuals are), the problem
  file not saying so (the solver tells it from the placed parts' hidden lines);
- weighted: one part a step, no hidden lines, and the outline of the assembly drawn twice
  as heavy as its inner edges (the style of many manuals).

Each manual is solved whole (`solve`: the solver's own poses carried from step to step) and
scored with identical parts of a step matched by the best assignment
(`solver.instances.match_truth`). Reported per form: parts within ADD-S 0.1 d and 0.02 d,
silent misses (beyond 0.1 d yet `ok` and not `undetermined`), flagged parts, seconds per part, and the cost of a step of n parts
against n steps of one; and the metric suite of the manual-to-assembly papers (Manual-PA,
Manual2Skill, AssemLM): part accuracy (Chamfer distance <= 0.01 in units normalised by the
assembly's bounding diagonal), median geodesic rotation error [deg], translation RMSE [units].
Targets (issue 36): multi-part steps >= 95 % of parts within ADD-S 0.1 d; a step of 4 parts
<= 4x a step of one; drawings without hidden lines no worse than 2 points below the clean ones,
every miss flagged.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "osmesa")

import cv2
import numpy as np

from sketch2pose import progress
from sketch2pose.cad.hard import HARD_DIR
from sketch2pose.cad.library import list_assemblies, load_assembly, load_assembly_file
from sketch2pose.drawing.manual import draw_manual, write_manual
from sketch2pose.drawing.render import LineStyle
from sketch2pose.geometry.poses import ADDS_STRICT, ADDS_SUCCESS, pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.progress import Bar
from sketch2pose.solver.instances import identical, match_truth
from sketch2pose.solver.solve import SolverConfig, solve

ROOT = Path(__file__).resolve().parents[1]
FORMS = ("single", "identical", "pairs", "no_hidden", "weighted")
CHAMFER_OK = 0.01  # part accuracy's threshold [share of the assembly's bounding diagonal]
SAMPLES = 2000  # surface points per part for the Chamfer distance


def chamfer_normalised(points_a: np.ndarray, points_b: np.ndarray, scale: float) -> float:
    """Symmetric Chamfer distance between two point sets, over `scale`:
        CD = (mean_a min_b |a - b|^2 + mean_b min_a |a - b|^2) / scale^2,
    the squared form of the manual-assembly papers (Manual-PA, Manual2Skill) with the points in
    units of the assembly's bounding diagonal."""
    from scipy.spatial import cKDTree

    da, _ = cKDTree(points_b).query(points_a)
    db, _ = cKDTree(points_a).query(points_b)
    return float((np.mean(da**2) + np.mean(db**2)) / scale**2)


def heavy_outline(drawing) -> np.ndarray:
    """The drawing with the outline of what it shows (the edge of its parts' silhouette together)
    drawn twice its lines' width."""
    shown = np.isfinite(drawing.depth).astype(np.uint8)
    width = max(1, round(LineStyle.for_image(drawing.image.shape[0]).visible_width_px))
    outline = np.zeros_like(shown)
    contours, _ = cv2.findContours(shown, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(outline, contours, -1, 1, 2 * width)
    return np.where(outline.astype(bool), 0, drawing.image).astype(np.uint8)


def groups_of(assembly, form: str) -> list[list[str]]:
    """The parts each step adds, in the assembly's order, for a form."""
    names = assembly.steps[1:]
    if form in ("single", "no_hidden", "weighted"):
        return [[n] for n in names]
    if form == "pairs":
        return [names[i : i + 2] for i in range(0, len(names), 2)]
    out: list[list[str]] = []
    for n in names:
        if out and identical(assembly.part(out[-1][-1]), assembly.part(n)):
            out[-1].append(n)
        else:
            out.append([n])
    return out


def run_case(name: str, form: str, size: int | None, tmp: Path) -> dict:
    hard = name.startswith("hard/")
    a = load_assembly_file(HARD_DIR / name[5:] / "assembly.yaml") if hard else load_assembly(name)
    groups = groups_of(a, form)
    camera = a.camera(size or (448 if hard else 224))
    paths = write_manual(a, tmp / name.replace("/", "_") / form, camera, groups)
    if form in ("no_hidden", "weighted"):
        for k, d in enumerate(draw_manual(a, camera, hidden=False)):
            cv2.imwrite(str(paths[f"step_{k:02d}"]), d.image if form == "no_hidden" else heavy_outline(d))
    t0 = time.perf_counter()
    problem = load_problem(paths["problem"])
    result = solve(problem, SolverConfig(), progress=False)
    seconds = time.perf_counter() - t0
    truth = load_poses(paths["truth"])
    match = match_truth(problem, result.poses, truth)
    pts = np.concatenate([p.mesh.vertices @ a.assembled[p.name][:3, :3].T + a.assembled[p.name][:3, 3] for p in a.parts])
    scale = float(np.linalg.norm(pts.max(0) - pts.min(0)))
    # Flagged: not ok, or ok with a depth the drawing leaves open (`undetermined`), as the hard benchmark counts it.
    status = {s.part: s.status if not s.undetermined or s.status != "ok" else "ok, undetermined" for s in result.steps}
    parts = []
    for n in a.steps[1:]:
        part = problem.part(n)
        if n not in result.poses:
            parts.append({"part": n, "solved": False, "status": status.get(n, "failed")})
            continue
        T, T_true = result.poses[n], truth[match[n]]
        e = pose_errors(T, T_true, part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh)
        surface = part.mesh.sample(SAMPLES, seed=0) if hasattr(part.mesh, "sample") else part.mesh.vertices
        cd = chamfer_normalised(surface @ T[:3, :3].T + T[:3, 3], surface @ T_true[:3, :3].T + T_true[:3, 3], scale)
        row = {"part": n, "solved": True, "status": status[n], "adds_d": e.adds / e.diameter}
        parts.append(row | {"rotation_deg": e.rotation_deg, "translation": e.translation, "chamfer": cd})
    return {"assembly": name, "form": form, "steps": len(groups), "parts": parts, "seconds": seconds,
            "largest_step": max(len(g) for g in groups)}  # fmt: skip


def summary(rows: list[dict]) -> dict:
    parts = [p for r in rows for p in r["parts"]]
    solved = [p for p in parts if p["solved"]]
    n = max(1, len(parts))
    return {
        "parts": len(parts),
        "adds_01": sum(p.get("adds_d", 9) < ADDS_SUCCESS for p in parts) / n,
        "adds_002": sum(p.get("adds_d", 9) < ADDS_STRICT for p in parts) / n,
        "silent_misses": sum(p["status"] == "ok" and p.get("adds_d", 9) >= ADDS_SUCCESS for p in parts),
        "flagged": sum(p["status"] != "ok" for p in parts),
        "part_accuracy_cd": sum(p.get("chamfer", 9) <= CHAMFER_OK for p in parts) / n,
        "rotation_deg_median": statistics.median([p["rotation_deg"] for p in solved]) if solved else float("nan"),
        "translation_rmse": float(np.sqrt(np.mean([p["translation"] ** 2 for p in solved]))) if solved else float("nan"),
        "seconds_per_part": sum(r["seconds"] for r in rows) / n,
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--assemblies", nargs="+", default=None, help="default: every bundled assembly")
    ap.add_argument("--size", type=int, default=None, help="drawing size [px] (default 224; hard/NAME 448)")
    ap.add_argument("--forms", nargs="+", choices=FORMS, default=list(FORMS))
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "manuals.json")
    progress.add_arguments(ap)
    args = ap.parse_args(argv)
    progress.start("benchmarks/manuals.py", args, argv, at_exit=True)
    args.assemblies = args.assemblies or list_assemblies()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cases = [(a, f) for a in args.assemblies for f in args.forms]
        for name, form in (bar := Bar(cases, desc="manuals", unit="manual")):
            bar.note(f"{name} {form}")
            rows.append(run_case(name, form, args.size, Path(tmp)))
    by_form = {f: summary([r for r in rows if r["form"] == f]) for f in args.forms}
    # The cost of a step of n parts against n steps of one, per assembly (the same parts).
    ratios = {}
    for name in args.assemblies:
        single = next((r for r in rows if r["assembly"] == name and r["form"] == "single"), None)
        for r in rows:
            if r["assembly"] == name and r["form"] != "single" and single is not None:
                ratios[f"{name} {r['form']}"] = r["seconds"] / single["seconds"]
    print(f"{'form':<10} {'parts':>5} {'ADD-S<0.1d':>10} {'<0.02d':>7} {'silent':>6} {'flagged':>7} {'PA(CD)':>7} "
          f"{'rot med':>7} {'t RMSE':>7} {'s/part':>7}")  # fmt: skip
    for f, s in by_form.items():
        counts = f"{s['parts']:>5} {s['adds_01']:>10.0%} {s['adds_002']:>7.0%} {s['silent_misses']:>6} {s['flagged']:>7}"
        errors = f"{s['part_accuracy_cd']:>7.0%} {s['rotation_deg_median']:>7.2f} {s['translation_rmse']:>7.2f}"
        print(f"{f:<10} {counts} {errors} {s['seconds_per_part']:>7.2f}")
    for k, v in ratios.items():
        print(f"cost against one part a step: {k}: {v:.2f}x the time for the same parts")
    out = {"command": "python benchmarks/manuals.py " + " ".join(argv if argv is not None else sys.argv[1:]),
           "size": args.size, "forms": by_form, "cost_ratio": ratios, "rows": rows}  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1, default=float))
    print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
