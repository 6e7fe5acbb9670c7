"""IK speed and success on random reachable targets: the tcp pose of a random in-limit
configuration, solved from the home keyframe (the "cold" case: far from the answer), and from
the answer disturbed by 0.05 rad per joint (the "warm" case: a planner's next sample).

Run: python benchmarks/ik.py [--n 2000]   (writes results/ik.json)
Targets: median cold solve <= 1 ms, success >= 99 %.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

import robot_sim  # noqa: F401  (sets MUJOCO_GL)
from robot_sim.kinematics import ArmKinematics
from sketch2pose import progress
from sketch2pose.progress import Bar

RESULTS = Path(__file__).resolve().parents[1] / "results"


def bench(kin: ArmKinematics, n: int, warm: bool, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    times, iters, starts, err_p, err_r = [], [], [], [], []
    ok = 0
    for i in Bar(range(n), desc=f"IK {'warm' if warm else 'cold'}", leave=False):
        q = kin.random_q(rng)
        T = kin.fk(q)
        q_seed = kin.clip(q + rng.uniform(-0.05, 0.05, 6)) if warm else None
        t0 = time.perf_counter()
        r = kin.ik(T, q_seed, seed=i)
        times.append(time.perf_counter() - t0)
        ok += r.success
        iters.append(r.iterations)
        starts.append(r.starts)
        if r.success:
            err_p.append(r.error_pos)
            err_r.append(r.error_rot)
    t = np.array(times) * 1e3
    return {
        "case": "warm" if warm else "cold",
        "targets": n,
        "success_rate": ok / n,
        "median_ms": float(np.median(t)),
        "mean_ms": float(t.mean()),
        "p90_ms": float(np.percentile(t, 90)),
        "p99_ms": float(np.percentile(t, 99)),
        "median_iterations": float(np.median(iters)),
        "mean_starts": float(np.mean(starts)),
        "max_error_pos_m": float(max(err_p)) if err_p else None,
        "max_error_rot_rad": float(max(err_r)) if err_r else None,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=2000, help="random targets per case")
    ap.add_argument("--seed", type=int, default=0)
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/ik.py", args, None, at_exit=True)
    with contextlib.suppress(AttributeError, OSError):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    kin = ArmKinematics()
    kin.ik(kin.fk(kin.q_home))  # warm-up
    rows = [bench(kin, args.n, warm, args.seed) for warm in (False, True)]
    head = ("case", "targets", "success", "median ms", "p90 ms", "p99 ms", "iters", "starts")
    print(f"{head[0]:5s} " + " ".join(f"{h:>{w}s}" for h, w in zip(head[1:], (7, 8, 9, 7, 7, 5, 6))))
    for r in rows:
        print(
            f"{r['case']:5s} {r['targets']:7d} {100 * r['success_rate']:7.2f}% {r['median_ms']:9.3f} {r['p90_ms']:7.3f} "
            f"{r['p99_ms']:7.3f} {r['median_iterations']:5.0f} {r['mean_starts']:6.2f}"
        )
    cold = rows[0]
    verdict = cold["median_ms"] <= 1.0 and cold["success_rate"] >= 0.99
    print(
        f"cold: median {cold['median_ms']:.3f} ms (target <= 1 ms), success {100 * cold['success_rate']:.2f} % "
        f"(target >= 99 %): {'met' if verdict else 'NOT met'}"
    )
    RESULTS.mkdir(exist_ok=True)
    out = {
        "cases": rows,
        "targets_met": verdict,
        "tolerances": {"pos_m": kin.config.tol_pos, "rot_rad": kin.config.tol_rot},
        "restarts": kin.config.restarts,
        "cpu": platform.processor() or platform.machine(),
    }
    (RESULTS / "ik.json").write_text(json.dumps(out, indent=1))
    print(f"wrote {RESULTS / 'ik.json'}")


if __name__ == "__main__":
    main()
