"""The solver on the same problems three ways: the agent alone, the agent + refinement, and the
training-free baseline (the optimiser alone from the coarse multi-start). Problems: the FreeCAD-drawn
sample and the manuals of the bundled pairs (seen and unseen) and multi-part assemblies.

    python benchmarks/solve.py [--methods agent agent+refine refine] [--assemblies seen unseen multi]
                               [--refine-renders 120] [--turn DEG] [--out results/solve.json]

--turn DEG turns each bundled assembly as a whole by a seeded random rotation of DEG about a
random axis through its centre before its manual is drawn: the parts then sit at orientations
the 24 axis-aligned coarse starts do not contain (the bundled manuals' parts all do).

Prints per method: success (ADD-S < 0.1 d), drawings rendered, wall time per part; writes
results/solve.json.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np
from tqdm import tqdm

from sketch2pose.cad.library import list_assemblies, load_assembly, turned
from sketch2pose.drawing.manual import write_manual
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.solve import SolverConfig, solve

ROOT = Path(__file__).resolve().parents[1]
FREECAD = ROOT / "tests" / "data" / "freecad_sample" / "problems"


def problems(splits: list[str], tmp: Path, turn: float = 0.0) -> list[tuple[str, Path, Path]]:
    out = []
    if FREECAD.is_dir() and turn == 0:
        out += [(f"freecad/{p.stem}", p, p.with_suffix(".truth.json")) for p in sorted(FREECAD.glob("goal_??.json"))]
    for split in splits:
        for i, name in enumerate(list_assemblies(split)):
            paths = write_manual(turned(load_assembly(name), turn, seed=i), tmp / name)
            out.append((f"{split}/{name}", paths["problem"], paths["truth"]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--methods", nargs="+", default=["agent", "agent+refine", "refine"])
    ap.add_argument("--assemblies", nargs="+", default=["seen", "unseen", "multi"])
    ap.add_argument("--refine-renders", type=int, default=SolverConfig.refine_renders)
    ap.add_argument("--lookahead", type=int, default=SolverConfig.agent_lookahead, help="candidates per agent step")
    ap.add_argument("--turn", type=float, default=0.0, help="turn each bundled assembly by this [deg] (see above)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "solve.json")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        todo = problems(args.assemblies, Path(tmp), args.turn)
        for method in args.methods:
            for name, path, truth_path in tqdm(todo, desc=method):
                problem = load_problem(path)
                truth = load_poses(truth_path)
                cfg = SolverConfig(method=method, refine_renders=args.refine_renders, agent_lookahead=args.lookahead)
                result = solve(problem, cfg, progress=False)
                for s in result.steps:
                    row = {"method": method, "problem": name, "part": s.part, "status": s.status, "seconds": s.seconds}
                    row.update({"renders": s.renders, "agent_steps": s.agent_steps, "depth_rule": s.depth_rule})
                    if s.pose is not None:
                        part = problem.part(s.part)
                        e = pose_errors(s.pose, truth[s.part], part.mesh.vertices, symmetry=part.symmetry,
                                        units_per_px=problem.camera.units_per_px)  # fmt: skip
                        row.update(e.as_dict())
                        row["adds_ok"] = bool(e.adds < 0.1 * e.diameter)
                    rows.append(row)
    summary = {}
    for method in args.methods:
        for group in ("freecad", *args.assemblies):
            rs = [r for r in rows if r["method"] == method and r["problem"].startswith(group + "/")]
            if not rs:
                continue
            summary[f"{method} | {group}"] = {
                "parts": len(rs),
                "success_adds": float(np.mean([r.get("adds_ok", False) for r in rs])),
                "median_renders": float(np.median([r["renders"] for r in rs])),
                "median_seconds_per_part": float(np.median([r["seconds"] for r in rs])),
                "median_along_view": float(np.median([r.get("translation_along_view", np.nan) for r in rs])),
                "median_in_plane": float(np.median([r.get("translation_in_plane", np.nan) for r in rs])),
                "median_rotation_deg": float(np.median([r.get("rotation_deg", np.nan) for r in rs])),
            }
    print(f"{'method | problems':34s} parts  ADD-S ok  renders  s/part  plane  along-view  rot[deg]")
    for k, v in summary.items():
        print(
            f"{k:34s} {v['parts']:5d}  {v['success_adds']:8.2f}  {v['median_renders']:7.0f}  {v['median_seconds_per_part']:6.1f}"
            f"  {v['median_in_plane']:5.2f}  {v['median_along_view']:6.2f}  {v['median_rotation_deg']:6.2f}"
        )
    out = args.out
    out.parent.mkdir(parents=True, exist_ok=True)
    config = {"refine_renders": args.refine_renders, "methods": args.methods, "assemblies": args.assemblies}
    config["turn_deg"], config["agent_lookahead"] = args.turn, args.lookahead
    out.write_text(json.dumps({"config": config, "summary": summary, "rows": rows}, indent=1, default=float))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
