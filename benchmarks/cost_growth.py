"""How the cost of a part grows: with its triangles, and with the parts already placed.

    python benchmarks/cost_growth.py [--triangles 1000 10000 100000 300000] [--placed 1 2 5 10 20]
                                     [--out results/cost_growth.json]

1. Triangles: plate_peg's peg tessellated about its axis into about T triangles (the same shape,
   as a vendor's fine mesh), its step solved once (the problem loaded, the part found).
2. Parts placed: the same peg found in the plate's hole with N parts already placed (the plate
   and N - 1 pegs standing around it, all with poses), the drawing showing them all.

Each at 224 px, `refine`, one thread: seconds (loading included), drawings, ADD-S / d. Prints
a table, writes the JSON and results/cost_growth.png (seconds against each, log-log).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

from sketch2pose import progress
from sketch2pose.cad.designs import fine_peg
from sketch2pose.cad.library import load_assembly
from sketch2pose.cad.shapes import to_trimesh
from sketch2pose.drawing.manual import write_manual
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.progress import Bar
from sketch2pose.solver.solve import SolverConfig, solve

ROOT = Path(__file__).resolve().parents[1]


def fine_assembly(triangles: int, tmp: Path):
    """plate_peg with its peg meshed in about `triangles` triangles."""
    a = load_assembly("plate_peg")
    peg = a.parts[-1]
    per_step = len(to_trimesh(fine_peg(64)).faces) / 64
    mesh = to_trimesh(fine_peg(max(8, round(triangles / per_step))))
    mesh.apply_translation(peg.mesh.bounds.mean(0) - mesh.bounds.mean(0))
    path = tmp / f"peg_{triangles}.stl"
    mesh.export(path)
    return replace(a, name=f"plate_peg_{triangles}", parts=(a.parts[0], replace(peg, mesh=mesh, source=path)))


def crowded_assembly(placed: int):
    """plate_peg with placed - 1 more pegs standing on the ground in a ring round the plate
    (placed before the peg that is found: the plate and them)."""
    a = load_assembly("plate_peg")
    plate, peg = a.parts
    others, poses = [], dict(a.assembled)
    lo, hi = plate.mesh.bounds
    radius = 0.75 * float(np.linalg.norm(hi[:2] - lo[:2]))
    for k in range(placed - 1):
        angle = 2 * np.pi * k / max(1, placed - 1)
        T = np.eye(4)
        T[:3, 3] = [radius * np.cos(angle), radius * np.sin(angle), lo[2] - peg.mesh.bounds[0][2]]
        others.append(replace(peg, name=f"standing{k}"))
        poses[f"standing{k}"] = T
    return replace(a, name=f"plate_peg_placed_{placed}", parts=(plate, *others, peg), assembled=poses)


def run(a, tmp: Path) -> dict:
    """Solve the assembly's last part with every other one placed."""
    paths = write_manual(a, tmp / a.name, a.camera(224))
    data = json.loads(paths["problem"].read_text())
    last = a.steps[-1]
    for entry in data["parts"]:
        if entry["name"] != last:
            entry["pose"] = np.asarray(a.assembled[entry["name"]]).tolist()
    data["steps"] = data["steps"][-1:]
    paths["problem"].write_text(json.dumps(data))
    t0 = time.perf_counter()
    problem = load_problem(paths["problem"])
    result = solve(problem, SolverConfig(), progress=False)
    seconds = time.perf_counter() - t0
    (step,) = result.steps
    part = problem.part(last)
    e = pose_errors(step.pose, load_poses(paths["truth"])[last], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh)
    return {"seconds": seconds, "drawings": step.renders, "status": step.status, "adds_d": e.adds / e.diameter,
            "triangles": len(part.mesh.faces), "placed": len(problem.known)}  # fmt: skip


def plot(rows: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, key, label in ((axes[0], "triangles", "triangles of the part found"), (axes[1], "placed", "parts already placed")):
        pts = rows[key]
        ax.loglog([r[key] for r in pts], [r["seconds"] for r in pts], "o-")
        ax.set_xlabel(label)
        ax.set_ylabel("seconds for the part")
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("cost of one part (224 px, refine, one thread)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--triangles", nargs="+", type=int, default=[1000, 3000, 10000, 30000, 100000, 300000])
    ap.add_argument("--placed", nargs="+", type=int, default=[1, 2, 5, 10, 20])
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "cost_growth.json")
    progress.add_arguments(ap)
    args = ap.parse_args(argv)
    progress.start("benchmarks/cost_growth.py", args, argv, at_exit=True)
    rows: dict = {"triangles": [], "placed": []}
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        cases = [("triangles", t) for t in args.triangles] + [("placed", n) for n in args.placed]
        for kind, value in (bar := Bar(cases, desc="cost growth", unit="case")):
            bar.note(f"{kind} {value}")
            a = fine_assembly(value, tmp) if kind == "triangles" else crowded_assembly(value)
            rows[kind].append(run(a, tmp))
    print(f"{'triangles':>10} {'seconds':>8} {'drawings':>8} {'ADD-S/d':>8} status")
    for r in rows["triangles"]:
        print(f"{r['triangles']:>10} {r['seconds']:>8.2f} {r['drawings']:>8} {r['adds_d']:>8.3f} {r['status']}")
    print(f"{'placed':>10} {'seconds':>8} {'drawings':>8} {'ADD-S/d':>8} status")
    for r in rows["placed"]:
        print(f"{r['placed']:>10} {r['seconds']:>8.2f} {r['drawings']:>8} {r['adds_d']:>8.3f} {r['status']}")
    command = "python " + " ".join([f"benchmarks/{Path(__file__).name}", *(argv if argv is not None else sys.argv[1:])])
    out = {"command": command, **rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1, default=float))
    plot(rows, args.out.with_suffix(".png"))
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")
    return out


if __name__ == "__main__":
    main()
