"""Throughput of batch solving and evaluation: one process against Ray workers, in one run.

    python benchmarks/scale.py [--problems 24] [--workers 2] [--episodes 64] [--out results/scale.json]

The problems: the manuals of the bundled assemblies (drawn here, every step) and the FreeCAD
sample's five, repeated to `--problems`. They are solved by `sketch2pose.solver.batch.solve_many`
in this process (one worker: no Ray), then on an embedded Ray cluster of `--workers` CPUs; the
results must be identical (every process at one thread: BLAS, OpenMP and Mesa's llvmpipe, as
each Ray worker runs). The same for evaluation episodes (`sketch2pose.experiments.protocol
.episodes`, Fig. 8's first setting). Prints wall times, throughput ratios (with and without
Ray's start-up and shut-down, which are reported apart), the load average and the machine's ceiling (a fixed
CPU-bound task alone and in --workers processes at once: on shared cores two processes do not
run twice as fast as one); writes the JSON (--out).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import shutil
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("OMP_NUM_THREADS", "1")  # one thread per process, as in each Ray worker
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("LP_NUM_THREADS", "1")  # Mesa's render threads too: the serial run is one core's

from sketch2pose import progress
from sketch2pose.cad.library import list_assemblies, load_assembly
from sketch2pose.distributed import Pool
from sketch2pose.drawing.manual import write_manual
from sketch2pose.solver.batch import WARM_MODULES, solve_many
from sketch2pose.solver.config import SolverConfig

ROOT = Path(__file__).resolve().parents[1]
FREECAD = ROOT / "tests" / "data" / "freecad_sample" / "problems"


def make_problems(folder: Path, n: int) -> str:
    """`n` problems under `folder` (one subfolder each); returns the glob that finds them."""
    sources: list[tuple[str, Path | None]] = [(name, None) for name in list_assemblies()]
    sources += [(p.stem, p) for p in sorted(FREECAD.glob("goal_0?.json"))]
    for i in range(n):
        name, path = sources[i % len(sources)]
        d = folder / f"{i:03d}_{name}"
        d.mkdir(parents=True)
        if path is None:
            write_manual(load_assembly(name), d)
            continue
        data = json.loads(path.read_text())
        for part in data["parts"]:
            part["mesh"] = str((path.parent / part["mesh"]).resolve())
        for step in data["steps"]:
            step["sketch"] = str((path.parent / step["sketch"]).resolve())
        (d / "problem.json").write_text(json.dumps(data))
        shutil.copy(path.with_name(path.stem + ".truth.json"), d / "problem.truth.json")
    return str(folder / "*" / "problem.json")


def _poses(out: Path) -> dict:
    found = sorted(glob.glob(str(out / "**" / "result.json"), recursive=True))
    return {Path(p).parent.parent.name: json.loads(Path(p).read_text())["parts"] for p in found}


def _spin(n: int) -> float:
    """A fixed CPU-bound task (pure Python and small NumPy products); its wall time [s]."""
    import numpy as np

    t0 = time.perf_counter()
    s = 0
    for i in range(n):
        s += i * i % 7
    a = np.random.default_rng(0).random((200, 200))
    for _ in range(n // 100_000):
        a = np.sin(a) @ np.eye(200)
    return time.perf_counter() - t0


def cpu_ceiling(workers: int, n: int = 12_000_000) -> dict:
    """What `workers` processes at once get from this machine: the same task run alone, then in
    `workers` processes at once; ceiling = workers x alone / together, the most any pool of that
    many workers could gain here now (2.0 on two free cores; less where the cores are shared)."""
    import multiprocessing as mp

    alone = _spin(n)
    with mp.get_context("spawn").Pool(workers) as pool:
        pool.map(_spin, [100_000] * workers)  # started and warm: the processes' own start-up is not timed
        together = max(pool.map(_spin, [n] * workers, chunksize=1))
    return {"alone_s": alone, "together_s": together, "ceiling": workers * alone / together}


def bench_solve(n: int, workers: int, tmp: Path) -> dict:
    pattern = make_problems(tmp / "problems", n)
    cfg = SolverConfig()
    runs = {}
    for label, pool in (("serial", Pool()), (f"ray x{workers}", Pool(workers, warm=WARM_MODULES))):
        t0 = time.perf_counter()
        rows, info = solve_many(pattern, tmp / label.replace(" ", "_"), cfg, pool)
        wall = time.perf_counter() - t0
        runs[label] = {"wall_s": wall, "startup_s": info["startup_s"], "shutdown_s": info["shutdown_s"],
                       "ok": sum(r["status"] == "ok" for r in rows),
                       "steps": sum(r["steps"] for r in rows), "problem_s": sum(r["seconds"] for r in rows)}  # fmt: skip
    serial, ray = runs["serial"], runs[f"ray x{workers}"]
    same = _poses(tmp / "serial") == _poses(tmp / f"ray_x{workers}")
    return {"problems": n, "runs": runs, "same_results": same, "speedup": serial["wall_s"] / ray["wall_s"],
            "speedup_without_startup": serial["wall_s"] / (ray["wall_s"] - ray["startup_s"]),
            "speedup_without_overhead": serial["wall_s"] / (ray["wall_s"] - ray["startup_s"] - ray["shutdown_s"])}  # fmt: skip


def bench_evaluate(episodes_n: int, workers: int) -> dict:
    from sketch2pose.agents.models import DEFAULT_MODEL, load_model
    from sketch2pose.experiments.protocol import BENCH_START, env_config, episodes
    from sketch2pose.experiments.protocol import WARM_MODULES as EVAL_WARM

    model = load_model(DEFAULT_MODEL)
    cfg = env_config(DEFAULT_MODEL, sources=("seen",), **BENCH_START)
    t0 = time.perf_counter()
    one = episodes(model, cfg, episodes_n)
    serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    pool = Pool(workers, warm=EVAL_WARM)
    with pool:
        many = episodes(model, cfg, episodes_n, pool=pool)
    ray = time.perf_counter() - t0
    startup, shutdown = pool.startup_s, pool.shutdown_s
    return {"episodes": episodes_n, "serial_s": serial, "ray_s": ray, "startup_s": startup, "shutdown_s": shutdown,
            "same_results": [asdict(a) for a in one] == [asdict(b) for b in many],
            "speedup": serial / ray, "speedup_without_startup": serial / (ray - startup),
            "speedup_without_overhead": serial / (ray - startup - shutdown)}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=24)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--episodes", type=int, default=64)
    ap.add_argument("--out", default=str(ROOT / "results" / "scale.json"))
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/scale.py", args, None, at_exit=True)
    load0 = os.getloadavg()
    ceiling = cpu_ceiling(args.workers)
    with tempfile.TemporaryDirectory() as tmp:
        solve_res = bench_solve(args.problems, args.workers, Path(tmp))
    eval_res = bench_evaluate(args.episodes, args.workers) if args.episodes else None
    res = {"cpus": os.cpu_count(), "workers": args.workers, "load_before": load0, "load_after": os.getloadavg(),
           "cpu_ceiling": ceiling, "solve": solve_res, "evaluate": eval_res}  # fmt: skip
    s = solve_res
    print(f"{os.cpu_count()} CPUs, load average before {load0[0]:.2f}, after {res['load_after'][0]:.2f}")
    print(f"the machine's ceiling for {args.workers} workers now: {ceiling['ceiling']:.2f}x (a fixed task alone "
          f"{ceiling['alone_s']:.2f} s, {args.workers} at once {ceiling['together_s']:.2f} s)")  # fmt: skip
    print(
        "| job | serial [s] | Ray [s] | Ray start-up [s] | shut-down [s] | throughput x | x without start-up and shut-down"
        " | same results |"
    )
    print("|---|---|---|---|---|---|---|---|")
    r = s["runs"]
    ray_key = f"ray x{args.workers}"
    print(f"| solve {s['problems']} problems ({r['serial']['steps']} steps) | {r['serial']['wall_s']:.1f} | "
          f"{r[ray_key]['wall_s']:.1f} | {r[ray_key]['startup_s']:.1f} | {r[ray_key]['shutdown_s']:.1f} | {s['speedup']:.2f} | "
          f"{s['speedup_without_overhead']:.2f} | {s['same_results']} |")  # fmt: skip
    if eval_res:
        e = eval_res
        print(f"| evaluate {e['episodes']} episodes | {e['serial_s']:.1f} | {e['ray_s']:.1f} | {e['startup_s']:.1f} | "
              f"{e['shutdown_s']:.1f} | {e['speedup']:.2f} | {e['speedup_without_overhead']:.2f} | "
              f"{e['same_results']} |")  # fmt: skip
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1, default=float))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
