"""The solver on tests/data/freecad_pairs: part pairs (and a triple) the repo never tuned on, modelled
and drawn by FreeCAD (Part, TechDraw's exact hidden-line projection; scripts/make_freecad_pairs.py),
each goal at 224 and 448 px, with and without hidden lines, with STL and with STEP parts. One thread.

    python benchmarks/freecad_pairs.py [--methods refine ...] [--perturb] [--split tuned|held_out|all]
                                       [--only PAIR ...] [--formats stl step] [--quick] [--seed 0]
                                       [--fresh] [--out results/freecad_pairs.json]

Every problem of the manifest (or those the options pick) is solved with
`solve(load_problem(path), SolverConfig(method=..., seed=...), progress=False)`; each step gives a
row, scored against the truth (`pose_errors`, ADD-S to the part's surface, relative to its diameter d;
the rotation up to the part's designed symmetry). A step is `flagged` when its status is not "ok" or
it says why the drawing leaves the pose open (`undetermined`); a `silent_miss` is a step off by
ADD-S >= 0.1 d that is not flagged; a `false_flag` is a step within 0.02 d that is flagged.

--perturb adds, for the 224 px problems with hidden lines, the drawings perturbed by
`sketch2pose.drawing.perturb.PERTURBATIONS` (width x3, the 1 px skeleton, salt 1 %, 2-px gaps,
JPEG q=20) and by a scanned paper (`scanned`: blur, grey paper noise, a 0.5 deg turn, Otsu's
threshold), each written to a temporary folder with a copy of the problem pointing at it.

Prints a markdown table per split (tuned and held_out apart), perturbation and method: problems'
steps, % within ADD-S 0.1 d and 0.02 d, silent misses, flagged right answers (% of the steps within
0.02 d that are flagged), median and max seconds per part, median drawings per part; writes the
rows, the summary and each run's command line, git commit, date and load average (--out). Rows
already in --out for the same problem, perturbation and method are kept and not solved again unless
--fresh. --quick: two held-out seated problems at 224 px with hidden lines and STL parts (one round
pair, one prismatic), written to results/freecad_pairs_quick.json unless --out is given.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import zlib
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one thread, set before numpy loads
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "osmesa")

import cv2
import numpy as np

from sketch2pose import progress
from sketch2pose.drawing.perturb import PERTURBATIONS
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.geometry.symmetry import Symmetry
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.progress import Bar
from sketch2pose.solver.solve import SolverConfig, solve

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "freecad_pairs"


def scanned(lines: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A scanned paper: ink grey 40 on paper 235, blurred (sigma 0.7 px at 224 px), grey noise (sigma 10),
    turned 0.5 deg about the centre, thresholded by Otsu's method."""
    h, w = lines.shape
    img = cv2.GaussianBlur(np.where(lines, 40.0, 235.0), (0, 0), 0.7 * h / 224)
    img = img + rng.normal(0.0, 10.0, img.shape)
    M = cv2.getRotationMatrix2D((w / 2, h / 2), 0.5, 1.0)
    img = cv2.warpAffine(img, M, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=235.0)
    img = np.clip(img, 0, 255).astype(np.uint8)
    _, out = cv2.threshold(img, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    return out == 0


PERTURB = {
    **{k: PERTURBATIONS[k] for k in ("width x3", "width x0.5 (1 px skeleton)", "salt 1%", "2-px gaps", "JPEG q=20")},
    "scanned paper": scanned,
}


def load_manifest(data: Path = DATA) -> dict:
    return json.loads((data / "manifest.json").read_text())


def select(manifest: dict, split: str = "all", only: list[str] | None = None, formats=("stl", "step"), quick=False) -> list[dict]:
    """The manifest's problems the options pick, in manifest order."""
    entries = manifest["problems"]
    if quick:
        pairs = manifest["pairs"]
        held = [n for n in manifest["split"]["held_out"] if len(pairs[n]["moved"]) == 1]
        pick = [next(n for n in held if pairs[n]["class"] == c) for c in ("round", "prismatic")]
        return [
            e
            for e in entries
            if e["pair"] in pick and e["kind"] == "seated" and e["size"] == 224 and e["hidden"] and e["parts_format"] == "stl"
        ]
    unknown = sorted(set(only or ()) - set(manifest["pairs"]))
    if unknown:
        raise SystemExit(f"--only: unknown pair(s) {', '.join(unknown)}; valid: {', '.join(manifest['pairs'])}")
    return [
        e
        for e in entries
        if (split == "all" or e["split"] == split) and (not only or e["pair"] in only) and e["parts_format"] in formats
    ]


def perturbed_problem(entry: dict, data: Path, perturbation: str, seed: int, tmp: Path) -> Path:
    """A copy of the problem (absolute paths) whose sketches are perturbed and written under tmp."""
    path = data / entry["problem"]
    problem = json.loads(path.read_text())
    rng = np.random.default_rng([seed, zlib.crc32(entry["id"].encode()), zlib.crc32(perturbation.encode())])
    slug = entry["id"].replace("/", "__") + "__" + "".join(c if c.isalnum() else "_" for c in perturbation)
    for k, step in enumerate(problem["steps"]):
        lines = cv2.imread(str((path.parent / step["sketch"]).resolve()), cv2.IMREAD_GRAYSCALE) < 128
        out = tmp / f"{slug}_step{k}.png"
        cv2.imwrite(str(out), np.where(PERTURB[perturbation](lines, rng), 0, 255).astype(np.uint8))
        step["sketch"] = str(out)
    for part in problem["parts"]:
        part["mesh"] = str((path.parent / part["mesh"]).resolve())
    copy = tmp / f"{slug}.json"
    copy.write_text(json.dumps(problem))
    return copy


def _jsonable(x):
    if x is None or isinstance(x, (str, int, float, bool)):
        return x
    if hasattr(x, "to_json"):
        return x.to_json()
    return json.loads(json.dumps(x, default=str))


def solve_entry(
    entry: dict, data: Path = DATA, method: str = "refine", perturbation: str = "clean", seed: int = 0, tmp: Path | None = None
) -> list[dict]:
    """Solve one problem of the manifest (perturbed unless "clean"); one scored row per step."""
    base = {k: entry[k] for k in ("pair", "split", "stage", "goal", "kind", "size", "hidden", "parts_format", "class")}
    base.update({"problem": entry["id"], "perturbation": perturbation, "method": method})
    with tempfile.TemporaryDirectory() as own:
        path = data / entry["problem"]
        if perturbation != "clean":
            path = perturbed_problem(entry, data, perturbation, seed, Path(tmp or own))
        t0 = time.perf_counter()
        try:
            problem = load_problem(path)
            result = solve(problem, SolverConfig(method=method, seed=seed), progress=False)
            steps, error = result.steps, None
        except Sketch2PoseError as exc:
            steps, error = [], str(exc)[:300]
        wall = time.perf_counter() - t0
    truth = load_poses(data / entry["truth"])
    designed = json.loads((data / entry["truth"]).read_text())["symmetry"]
    rows = []
    for k, name in enumerate(entry["moved"]):
        row = {**base, "step": k, "part": name, "status": "refused" if error else "not reached", "error": error}
        row.update({"success_01": False, "success_002": False, "adds_d": float("nan"), "undetermined": ""})
        if k < len(steps):
            s = steps[k]
            row.update({"status": s.status, "error": s.error, "undetermined": str(s.undetermined or "")})
            row.update({"distance_px": float(s.distance_px), "renders": int(s.renders), "seconds": float(s.seconds)})
            row.update({"depth_rule": s.depth_rule, "problem_seconds": wall / len(entry["moved"])})
            row.update({"rung": getattr(s, "rung", None), "evidence": _jsonable(getattr(s, "evidence", None))})
            if s.pose is not None:
                part, cam = problem.part(name), problem.camera
                e = pose_errors(
                    s.pose,
                    truth[name],
                    part.mesh.vertices,
                    symmetry=Symmetry.from_dict(designed[name]),
                    surface=part.mesh,
                    view_dir=np.asarray(cam.view_dir),
                    screen_right=np.asarray(cam.screen_right),
                    screen_up=np.asarray(cam.screen_up),
                    units_per_px=cam.units_per_px,
                )
                row.update({"adds_mm": e.adds, "diameter": e.diameter, "adds_d": e.adds / e.diameter})
                row.update({"rotation_deg": e.rotation_deg, "translation_mm": e.translation})
                row.update(
                    {"translation_in_plane_mm": e.translation_in_plane, "translation_along_view_mm": e.translation_along_view}
                )
                row.update({"success_01": bool(e.adds < 0.1 * e.diameter), "success_002": bool(e.adds < 0.02 * e.diameter)})
                row["pose"] = np.asarray(s.pose).round(9).tolist()
        row["flagged"] = bool(row["status"] != "ok" or row["undetermined"])
        row["silent_miss"] = bool(not row["success_01"] and not row["flagged"])
        row["false_flag"] = bool(row["success_002"] and row["flagged"])
        rows.append(row)
    return rows


def summarise(rows: list[dict]) -> dict:
    """Per split x perturbation x method (tuned and held_out apart): counts, success, flags, time, drawings."""

    def med(rs, key, f=np.median):
        v = np.array([r[key] for r in rs if r.get(key) is not None], float)
        v = v[np.isfinite(v)]
        return float(f(v)) if len(v) else float("nan")

    out = {}
    perts = ["clean", *PERTURB]
    keys = sorted(
        {(r["split"], r["perturbation"], r["method"]) for r in rows},
        key=lambda k: (k[0] != "tuned", perts.index(k[1]) if k[1] in perts else 99, k[2]),
    )
    for split, pert, method in keys:
        rs = [r for r in rows if (r["split"], r["perturbation"], r["method"]) == (split, pert, method)]
        right = [r for r in rs if r["success_002"]]
        out[f"{split} | {pert} | {method}"] = {
            "split": split,
            "perturbation": pert,
            "method": method,
            "n": len(rs),
            "pct_01": 100.0 * float(np.mean([r["success_01"] for r in rs])),
            "pct_002": 100.0 * float(np.mean([r["success_002"] for r in rs])),
            "silent_misses": int(sum(r["silent_miss"] for r in rs)),
            "flagged": int(sum(r["flagged"] for r in rs)),
            "false_flags": int(sum(r["false_flag"] for r in rs)),
            "flagged_right_pct": 100.0 * sum(r["false_flag"] for r in right) / len(right) if right else float("nan"),
            "median_seconds": med(rs, "seconds"),
            "max_seconds": med(rs, "seconds", np.max),
            "median_renders": med(rs, "renders"),
            "doubtful": int(sum(r["status"] == "doubtful" for r in rs)),
            "undetermined": int(sum(bool(r["undetermined"]) for r in rs)),
            # The ladder: which rung's pose each step took, and the steps a higher rung made right.
            "rungs": {k: int(sum(r.get("rung") == k for r in rs)) for k in dict.fromkeys(r.get("rung", "") for r in rs)},
            "rescued": int(sum(r.get("rung") not in ("", method) and r["success_01"] for r in rs)),
            "pct_01_by_kind": {
                k: 100.0 * float(np.mean([r["success_01"] for r in rs if r["kind"] == k]))
                for k in dict.fromkeys(r["kind"] for r in rs)
            },
            "pct_01_by_class": {
                c: 100.0 * float(np.mean([r["success_01"] for r in rs if r["class"] == c]))
                for c in dict.fromkeys(r["class"] for r in rs)
            },
        }
    return out


def table(summary: dict) -> str:
    """The summary as a markdown table."""
    cols = ["split", "perturbation", "method", "n", "% < 0.1 d", "% < 0.02 d", "silent misses", "flagged right %"]
    cols += ["doubtful", "undetermined", "rungs taken", "rescued", "s/part med", "s/part max", "drawings/part med"]
    head = "| " + " | ".join(cols) + " |"
    lines = [head, "|" + "---|" * len(cols)]
    for v in summary.values():
        lines.append(
            f"| {v['split']} | {v['perturbation']} | {v['method']} | {v['n']} | {v['pct_01']:.1f} | {v['pct_002']:.1f} | "
            f"{v['silent_misses']} | {v['flagged_right_pct']:.1f} | {v.get('doubtful', '')} | {v.get('undetermined', '')} | "
            f"{' '.join(f'{k} {n}' for k, n in v.get('rungs', {}).items())} | {v.get('rescued', '')} | "
            f"{v['median_seconds']:.1f} | {v['max_seconds']:.1f} | "
            f"{v['median_renders']:.0f} |"
        )
    return "\n".join(lines)


def _git_commit() -> str:
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT, capture_output=True, text=True)
        return sha + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _write(path: Path, report: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(report, indent=1, default=float))
    tmp.replace(path)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--methods", nargs="+", default=["refine"], help="SolverConfig.method values (refine, agent+refine, agent)")
    ap.add_argument("--perturb", action="store_true", help="also the perturbed 224 px drawings with hidden lines")
    ap.add_argument("--split", choices=("tuned", "held_out", "all"), default="all")
    ap.add_argument("--only", nargs="+", help="these pairs only")
    ap.add_argument("--formats", nargs="+", choices=("stl", "step"), default=["stl", "step"], help="the problems' part files")
    ap.add_argument("--quick", action="store_true", help="two held-out seated problems (a smoke run)")
    ap.add_argument("--seed", type=int, default=0, help="the solver's and the perturbations' seed")
    ap.add_argument("--fresh", action="store_true", help="solve again what --out already holds")
    ap.add_argument("--data", type=Path, default=DATA, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=None, help="default results/freecad_pairs.json (--quick: ..._quick.json)")
    progress.add_arguments(ap)
    args = ap.parse_args(argv)
    progress.start("benchmarks/freecad_pairs.py", args, argv, at_exit=True)
    out = args.out or ROOT / "results" / ("freecad_pairs_quick.json" if args.quick else "freecad_pairs.json")
    import torch

    torch.set_num_threads(1)
    manifest = load_manifest(args.data)
    entries = select(manifest, args.split, args.only, tuple(args.formats), args.quick)
    jobs = [
        (e, p, m)
        for m in args.methods
        for e in entries
        for p in ["clean", *(PERTURB if args.perturb and e["size"] == 224 and e["hidden"] else [])]
    ]
    old = {} if args.fresh or not out.is_file() else json.loads(out.read_text())
    rows, runs = old.get("rows", []), old.get("runs", [])
    done = {(r["problem"], r["perturbation"], r["method"]) for r in rows}
    todo = [j for j in jobs if (j[0]["id"], j[1], j[2]) not in done]
    run = {"command": " ".join([sys.executable, *sys.argv]) if argv is None else "freecad_pairs.main(" + repr(argv) + ")"}
    run.update({"git_commit": _git_commit(), "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")})
    run.update({"machine": platform.node(), "cpus": os.cpu_count(), "threads": 1, "loadavg_before": list(os.getloadavg())})
    run.update({"jobs": len(jobs), "resumed": len(jobs) - len(todo), "seed": args.seed})
    print(f"{len(jobs)} jobs ({len(entries)} problems x methods x perturbations), {len(jobs) - len(todo)} already in {out}")
    out.parent.mkdir(parents=True, exist_ok=True)
    report = {"data": str(args.data), "rows": rows}
    with tempfile.TemporaryDirectory() as tmp:
        for entry, pert, method in (bar := Bar(todo, desc="freecad_pairs", unit="problem")):
            new = solve_entry(entry, args.data, method, pert, args.seed, Path(tmp))
            rows += new
            bar.note(f"{entry['id']} {pert}: " + " ".join(f"{r['adds_d']:.3f}d {r['status']}" for r in new))
            report.update({"runs": [*runs, run], "summary": summarise(rows)})
            _write(out, report)
    run["loadavg_after"] = list(os.getloadavg())
    report.update({"runs": [*runs, run], "summary": summarise(rows)})
    _write(out, report)
    print(table(report["summary"]))
    print(f"wrote {out}")
    return report


if __name__ == "__main__":
    main()
