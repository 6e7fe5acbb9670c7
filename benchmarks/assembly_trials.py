"""Physical assembly success rates (issue 35): N disturbed trials per assembly and setting.

    python benchmarks/assembly_trials.py [--assemblies table plate_peg ...] [--trials 20]
                                         [--jobs 2] [--out results/assembly_trials.json]

Settings per assembly (robot_sim.trials): the targets and grasps disturbed at the size of the
solver's errors (0.3 mm RMS, 0.5 deg) and three times that (0.9 mm, 1.5 deg), and a wrong solve
(every target 3 mm off in the table plane, no noise), which must fail. Each (assembly, setting)
writes its trials to results/assembly_trials/<assembly>_<setting>.json (resumed when there);
the summary (--out) holds per assembly and setting the success rate, the parts' reasons, the
median peak insertion force and time to seat, the real-time factor and the welds left on.
Runs `--jobs` processes (both cores by default; say when the machine was loaded).
`--summary-only` runs nothing and rewrites the summary from the trial files as they stand (a run
stopped part way reports the trials it finished: `trials` in each row).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from sketch2pose import progress

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MUJOCO_GL", "osmesa")

ASSEMBLIES = ("table", "plate_peg", "flange_shaft", "housing_bushing", "gearbox", str(ROOT / "assets" / "hard" / "peg_board"))
SETTINGS = {"noise_0.3_0.5": (0.3, 0.5, 0.0), "noise_0.9_1.5": (0.9, 1.5, 0.0), "offset_3": (0.0, 0.0, 3.0)}


def _shown(path: Path) -> str:
    """The path as the summary names it: relative to the repository where it lies inside it."""
    path = path.resolve()
    return str(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)


def one(job: tuple[str, str, int, str]) -> dict:
    from robot_sim.trials import TrialSettings, run_trials
    from sketch2pose.cad.library import load_assembly

    name, setting, trials, folder = job
    mm, deg, offset = SETTINGS[setting]
    a = load_assembly(name)
    path = Path(folder) / f"{a.name}_{setting}.json"
    t0 = time.perf_counter()
    r = run_trials(a, TrialSettings(trials, mm, deg, offset, seed=0), path)
    r = {k: v for k, v in r.items() if k != "trials_detail"}
    r["setting"], r["file"], r["wall_s"] = setting, _shown(path), time.perf_counter() - t0
    print(
        f"{a.name:<16} {setting:<14} {r['assembled']}/{r['attempted']} ({r['success_rate']:.1%})  {r['wall_s']:.0f} s", flush=True
    )
    return r


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--assemblies", nargs="+", default=list(ASSEMBLIES))
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS))
    ap.add_argument("--trials", type=int, default=20, help="trials per assembly and setting")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "assembly_trials.json")
    ap.add_argument("--summary-only", action="store_true", help="run no trial: summarise the trial files as they stand")
    progress.add_arguments(ap)
    args = ap.parse_args(argv)
    if args.trials < 1 or args.jobs < 1:
        ap.error(f"--trials and --jobs must be >= 1, got {args.trials} and {args.jobs}")
    from sketch2pose.cad.library import load_assembly
    from sketch2pose.errors import Sketch2PoseError

    for name in args.assemblies:  # checked here: in a worker it would end in a traceback
        try:
            load_assembly(name)
        except Sketch2PoseError as exc:
            ap.error(str(exc))
    progress.start("benchmarks/assembly_trials.py", args, argv, at_exit=True)
    folder = args.out.parent / "assembly_trials"
    folder.mkdir(parents=True, exist_ok=True)
    jobs = [(a, s, args.trials, str(folder)) for a in args.assemblies for s in args.settings]
    t0 = time.perf_counter()
    if not args.summary_only:
        with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            list(pool.map(one, jobs))
    # The summary covers every run in the folder, so runs of several invocations add up.
    rows = []
    for f in sorted(folder.glob("*.json")):
        r = json.loads(f.read_text())
        setting = next((k for k, v in SETTINGS.items() if r["settings"]["noise_mm"] == v[0] and r["settings"]["noise_deg"] == v[1]
                        and r["settings"]["offset_mm"] == v[2]), "custom")  # fmt: skip
        r = {k: v for k, v in r.items() if k != "trials_detail"}
        rows.append({**r, "setting": setting, "file": _shown(f)})
    out = {
        "command": "python benchmarks/assembly_trials.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "cpu_count": os.cpu_count(),
        "wall_s": time.perf_counter() - t0,
        "rows": rows,
    }
    args.out.write_text(json.dumps(out, indent=1))
    print(f"{'assembly':<16} {'setting':<14} {'success':>8} {'seat [s]':>8} {'RTF':>5}  reasons")
    for r in rows:
        reasons = {n: d["reasons"] for n, d in r["parts"].items() if d["reasons"]}
        seat = r["time_to_seat_s_median"]
        seat = float("nan") if seat is None else seat
        rate, rtf = r["success_rate"], r["real_time_factor"]
        print(f"{r['assembly']:<16} {r['setting']:<14} {rate:>8.1%} {seat:>8.2f} {rtf:>5.2f}  {reasons or ''}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
