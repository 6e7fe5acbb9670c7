"""The solver on the FreeCAD-drawn sample and the manuals of the bundled pairs (seen and unseen) and
multi-part assemblies, by method (the agent alone, agent + refinement, refinement alone), one thread.

    python benchmarks/solve.py [--methods refine agent+refine agent] [--assemblies seen unseen multi]
                               [--refiner edges|nelder-mead] [--turn DEG] [--baseline REV]
                               [--out results/solve.json]

The group "heavy" (--assemblies ... heavy) is plate_peg with the peg tessellated into at least
300k triangles (the same shape, as a vendor's fine mesh).

--turn DEG turns each bundled assembly as a whole by a seeded random rotation of DEG about a
random axis through its centre before its manual is drawn: the parts then sit at orientations
the 24 axis-aligned coarse starts do not contain (the bundled manuals' parts all do).

--baseline REV runs this benchmark as it was at git revision REV (its own solver and script, in a
temporary worktree, same arguments where it had them) in the same invocation, after this one,
and prints the ratios: the machines are shared, so a speed-up is a ratio measured in one run.

Prints per method and problem group: success (ADD-S < 0.1 d), median drawings per part (the
solver's drawings and depth renders plus one per agent step), median seconds per step and per
part including loading the problem, median errors, and the peak memory of the process; writes
the JSON (--out).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one thread, set before numpy loads
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

from sketch2pose import progress
from sketch2pose.cad.designs import fine_peg
from sketch2pose.cad.library import list_assemblies, load_assembly, turned
from sketch2pose.cad.shapes import to_trimesh
from sketch2pose.drawing.manual import write_manual
from sketch2pose.geometry.poses import ADDS_STRICT, pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.progress import Bar
from sketch2pose.solver.scoring import Scorer
from sketch2pose.solver.solve import SolverConfig, solve

ROOT = Path(__file__).resolve().parents[1]
FREECAD = ROOT / "tests" / "data" / "freecad_sample" / "problems"


HEAVY_TRIANGLES = 300_000


def heavy_assembly(tmp: Path):
    """plate_peg with the peg tessellated in so many steps about its axis that its mesh has at
    least HEAVY_TRIANGLES triangles: the same part as a vendor's fine mesh would give it."""
    a = load_assembly("plate_peg")
    peg = a.parts[-1]
    per_step = len(to_trimesh(fine_peg(64)).faces) / 64
    mesh = to_trimesh(fine_peg(int(np.ceil(HEAVY_TRIANGLES / per_step))))
    mesh.apply_translation(peg.mesh.bounds.mean(0) - mesh.bounds.mean(0))  # the bundled file's frame
    path = tmp / "heavy_parts" / "peg_heavy.stl"
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh.export(path)
    parts = (*a.parts[:-1], replace(peg, mesh=mesh, source=path))
    return replace(a, name="plate_peg_heavy", parts=parts)


def problems(splits: list[str], tmp: Path, turn: float = 0.0) -> list[tuple[str, Path, Path]]:
    out = []
    if FREECAD.is_dir() and turn == 0:
        out += [(f"freecad/{p.stem}", p, p.with_suffix(".truth.json")) for p in sorted(FREECAD.glob("goal_??.json"))]
    for split in splits:
        if split == "heavy":
            paths = write_manual(turned(heavy_assembly(tmp), turn, seed=0), tmp / "plate_peg_heavy")
            out.append(("heavy/plate_peg_heavy", paths["problem"], paths["truth"]))
            continue
        for i, name in enumerate(list_assemblies(split)):
            paths = write_manual(turned(load_assembly(name), turn, seed=i), tmp / name)
            out.append((f"{split}/{name}", paths["problem"], paths["truth"]))
    return out


def peak_rss_mib() -> float:
    """The process's peak resident memory so far [MiB] (Linux reports ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


CURVE_DRAWINGS = (10, 20, 30, 40, 50, 60, 80, 100, 125, 150, 200, 250, 300, 400, 500)


class Trace:
    """Every drawing distance the solver computes, per step, with the drawings made so far (the
    solver's and the agent's): after N drawings the solver's best-drawn pose is its estimate."""

    def __init__(self) -> None:
        self.steps: dict[int, list[tuple[int, float, np.ndarray]]] = {}

    def __call__(self, scorer: Scorer, distance: float, T: np.ndarray) -> None:
        self.steps.setdefault(id(scorer), []).append((scorer.renders + scorer.agent_drawings, distance, T.copy()))

    def curve(self, k: int, error) -> dict[str, list[float]]:
        """(rotation error [deg], distance [px]) of the best-drawn pose after each of CURVE_DRAWINGS."""
        entries = list(self.steps.values())[k] if k < len(self.steps) else []
        rot, dist = [], []
        for n in CURVE_DRAWINGS:
            seen = [e for e in entries if e[0] <= n]
            best = min(seen, key=lambda e: e[1]) if seen else None
            rot.append(error(best[2]).rotation_deg if best else float("nan"))
            dist.append(best[1] if best else float("nan"))
        return {"rotation_deg": rot, "distance_px": dist}


def run_method(method: str, todo: list, args) -> list[dict]:
    rows = []
    for name, path, truth_path in Bar(todo, desc=method):
        t0 = time.perf_counter()
        problem = load_problem(path)
        truth = load_poses(truth_path)
        cfg = SolverConfig(method=method, agent_lookahead=args.lookahead, refiner=args.refiner)
        cfg = replace(cfg, finish_renders=args.finish_renders, mates=args.mates)
        Scorer.observer = trace = Trace()
        try:
            result = solve(problem, cfg, progress=False)
        finally:
            Scorer.observer = None
        wall = time.perf_counter() - t0
        for k, s in enumerate(result.steps):
            row = {"method": method, "problem": name, "part": s.part, "status": s.status, "seconds": s.seconds}
            row.update({"problem_seconds_per_part": wall / max(len(result.steps), 1)})
            drawings = s.renders + s.agent_steps * args.lookahead
            row.update({"renders": s.renders, "agent_steps": s.agent_steps, "drawings": drawings})
            row["depth_rule"] = s.depth_rule
            if s.pose is not None:
                part = problem.part(s.part)
                e = pose_errors(s.pose, truth[s.part], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh,
                                units_per_px=problem.camera.units_per_px)  # fmt: skip
                row.update(e.as_dict())
                row["adds_ok"] = e.within()
                row["adds_ok_002"] = e.within(ADDS_STRICT)

                # Every 15-point curve needs errors at 15 poses: a few thousand vertices do.
                points = part.mesh.vertices[:: max(1, len(part.mesh.vertices) // 5000)]

                def error(T, points=points, part=part, true=truth[s.part]):
                    return pose_errors(T, true, points, symmetry=part.symmetry)

                row["curve"] = trace.curve(k, error)
            rows.append(row)
    return rows


def summarise(rows: list[dict], methods: list[str], groups: list[str]) -> dict:
    def med(rs, key):
        return float(np.median([r.get(key, np.nan) for r in rs]))

    summary = {}
    for method in methods:
        for group in groups:
            rs = [r for r in rows if r["method"] == method and r["problem"].startswith(group + "/")]
            if not rs:
                continue
            summary[f"{method} | {group}"] = {
                "parts": len(rs),
                "success_adds": float(np.mean([r.get("adds_ok", False) for r in rs])),
                "success_adds_002": float(np.mean([r.get("adds_ok_002", False) for r in rs])),
                "median_drawings": med(rs, "drawings"),
                "median_seconds_per_part": med(rs, "seconds"),
                "median_problem_seconds_per_part": med(rs, "problem_seconds_per_part"),
                "median_along_view": med(rs, "translation_along_view"),
                "median_in_plane": med(rs, "translation_in_plane"),
                "median_rotation_deg": med(rs, "rotation_deg"),
            }
    return summary


def _nanmedian(values) -> float:
    v = np.asarray(values, float)
    return float(np.median(v[np.isfinite(v)])) if np.isfinite(v).any() else float("nan")


def curves(rows: list[dict], methods: list[str], groups: list[str]) -> dict:
    """Median over parts of the best-drawn pose's rotation error and distance after N drawings."""
    out = {}
    for method in methods:
        for group in groups:
            rs = [r["curve"] for r in rows if r["method"] == method and r["problem"].startswith(group + "/") and "curve" in r]
            if rs:
                keys = ("rotation_deg", "distance_px")
                out[f"{method} | {group}"] = {key: [_nanmedian(col) for col in zip(*(c[key] for c in rs))] for key in keys}
    return out


def plot_curves(curve: dict, path: Path) -> None:
    """Median rotation error and drawing distance against drawings: colour by method, line style
    by problem group."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"refine": "tab:blue", "agent+refine": "tab:orange", "agent": "tab:green"}
    styles = ["-", "--", ":", "-.", (0, (5, 1, 1, 1))]
    groups = sorted({k.split(" | ")[1] for k in curve})
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for key, c in curve.items():
        method, group = key.split(" | ")
        for ax, metric in zip(axes, ("rotation_deg", "distance_px")):
            ax.plot(CURVE_DRAWINGS, c[metric], color=colours.get(method, "grey"), ls=styles[groups.index(group) % 5],
                    marker="o", ms=2.5, label=key)  # fmt: skip
    axes[0].set_ylabel("median rotation error of the best-drawn pose [deg]")
    axes[0].set_ylim(0, 3)
    axes[0].axhline(1.0, color="grey", lw=0.8)
    axes[1].set_ylabel("median drawing distance [px]")
    axes[1].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("drawings made (solver + agent)")
        ax.set_xscale("log")
        ax.set_xticks([10, 20, 50, 100, 200, 500], labels=["10", "20", "50", "100", "200", "500"])
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def print_summary(summary: dict, title: str) -> None:
    print(f"\n{title}")
    print(f"{'method | problems':26s} parts  ADD-S<.1d  <.02d  drawings  s/step  s/part  plane[px] along-view  rot[deg]")
    for k, v in summary.items():
        print(
            f"{k:26s} {v['parts']:5d}  {v['success_adds']:9.2f}  {v['success_adds_002']:5.2f}  {v['median_drawings']:8.0f}"
            f"  {v['median_seconds_per_part']:6.2f}  {v['median_problem_seconds_per_part']:6.2f}  {v['median_in_plane']:9.3f}"
            f"  {v['median_along_view']:10.3f}  {v['median_rotation_deg']:8.3f}"
        )


def run_baseline(rev: str, args, tmp: Path) -> dict:
    """This benchmark at git revision `rev`, in a worktree, in a subprocess; its JSON."""
    tree, out = tmp / "baseline", tmp / "baseline.json"
    made = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), rev], capture_output=True, text=True)
    if made.returncode != 0:
        why = made.stderr.strip()
        raise SystemExit(f"--baseline {rev}: git cannot check it out ({why}); expected a commit of this repository")
    try:
        old_args = ["--methods", *args.methods, "--assemblies", *args.assemblies, "--turn", str(args.turn), "--out", str(out)]
        old_args += ["--lookahead", str(args.lookahead)]
        # `-c` puts the worktree (the cwd) first on sys.path, ahead of the editable install of this tree.
        code = (
            "import runpy, sys, sketch2pose; assert sketch2pose.__file__.startswith(sys.argv[1]), sketch2pose.__file__; "
            "sys.argv = ['benchmarks/solve.py', *sys.argv[2:]]; runpy.run_path('benchmarks/solve.py', run_name='__main__')"
        )
        subprocess.run([sys.executable, "-c", code, str(tree), *old_args], cwd=tree, check=True)
        return json.loads(out.read_text())
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False, capture_output=True)


def ratios(new: dict, old: dict) -> dict:
    """Per method and group: old / new median seconds (per step and per part with loading) and drawings."""
    out = {}
    for key, v in new.items():
        o = old.get(key)
        if o is None:
            continue
        o_draw = o.get("median_drawings", o.get("median_renders", np.nan))
        o_part = o.get("median_problem_seconds_per_part", np.nan)
        out[key] = {
            "speedup_step": o["median_seconds_per_part"] / max(v["median_seconds_per_part"], 1e-9),
            "speedup_part": o_part / max(v["median_problem_seconds_per_part"], 1e-9),
            "drawings_old": o_draw,
            "drawings_new": v["median_drawings"],
            "success_old": o["success_adds"],
            "success_new": v["success_adds"],
            "rotation_deg_old": o["median_rotation_deg"],
            "rotation_deg_new": v["median_rotation_deg"],
            "along_view_old": o["median_along_view"],
            "along_view_new": v["median_along_view"],
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--methods", nargs="+", default=["refine", "agent+refine", "agent"])
    ap.add_argument("--assemblies", nargs="+", default=["seen", "unseen", "multi"])
    ap.add_argument("--refiner", default=SolverConfig.refiner, help="edges (default) or nelder-mead")
    ap.add_argument("--finish-renders", type=int, default=SolverConfig.finish_renders, help="drawings of the last polish")
    ap.add_argument("--mates", type=int, default=SolverConfig.mates, help="mate starts per step (0: none)")
    ap.add_argument("--lookahead", type=int, default=SolverConfig.agent_lookahead, help="candidates per agent step")
    ap.add_argument("--turn", type=float, default=0.0, help="turn each bundled assembly by this [deg] (see above)")
    ap.add_argument("--baseline", metavar="REV", help="also run this benchmark at git revision REV and print ratios")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "solve.json")
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/solve.py", args, None, at_exit=True)
    import torch

    torch.set_num_threads(1)
    groups = ["freecad", *args.assemblies]
    load_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        todo = problems(args.assemblies, Path(tmp), args.turn)
        rows = [r for m in args.methods for r in run_method(m, todo, args)]
        peak = peak_rss_mib()
        summary = summarise(rows, args.methods, groups)
        print_summary(summary, f"this tree (refiner {args.refiner}); peak memory {peak:.0f} MiB")
        report = {"summary": summary, "peak_rss_mib": peak, "curve_drawings": CURVE_DRAWINGS}
        report["curves"] = curves(rows, args.methods, groups)
        plot = args.out.with_name(args.out.stem + "_curves.png")
        plot.parent.mkdir(parents=True, exist_ok=True)
        plot_curves(report["curves"], plot)
        print(f"wrote {plot}")
        if args.baseline:
            old = run_baseline(args.baseline, args, Path(tmp))
            report["baseline"] = {"revision": args.baseline, "summary": old["summary"]}
            report["ratios"] = ratios(summary, old["summary"])
            print(f"\nagainst {args.baseline} (old / new)")
            for k, r in report["ratios"].items():
                # the 0.1.0 benchmark did not time a part with its loading
                part = "n/a" if np.isnan(r["speedup_part"]) else f"{r['speedup_part']:.1f}x"
                print(
                    f"{k:26s} speed-up per step {r['speedup_step']:5.1f}x, per part with loading {part:>5s};"
                    f" drawings {r['drawings_old']:.0f} -> {r['drawings_new']:.0f}; success {r['success_old']:.2f} ->"
                    f" {r['success_new']:.2f}; rot {r['rotation_deg_old']:.2f} -> {r['rotation_deg_new']:.2f} deg"
                )
    config = {"methods": args.methods, "assemblies": args.assemblies, "refiner": args.refiner, "turn_deg": args.turn}
    config["finish_renders"] = args.finish_renders
    config["mates"] = args.mates
    config.update({"agent_lookahead": args.lookahead, "threads": 1, "load_average_at_start": load_start})
    config["load_average_at_end"] = os.getloadavg()[0]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"config": config, **report, "rows": rows}, indent=1, default=float))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
