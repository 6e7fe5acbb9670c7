"""What a reset costs with `task_repeats`: the procedural + seen mix the agents train on (pool
20000, 60 % procedural, sampled goals), 80 unseeded resets after a seeded one, each followed by
the expert's action (as an independent-state warm start does) [ms per reset].

    python benchmarks/reset_cost.py [--repeats 1 4 8] [--n 80] [--out results/reset_cost.json]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import sketch2pose  # noqa: F401
from sketch2pose import progress
from sketch2pose.envs.match_sketch import MatchSketchEnv

MIX = {"sources": ["procedural", "seen"], "procedural_pool": 20000, "procedural_weight": 0.6, "goal_mode": "sampled"}


def reset_ms(repeats: int, n: int) -> float:
    """Mean wall time of one reset + expert action [ms]."""
    env = MatchSketchEnv({**MIX, "task_repeats": repeats})
    env.reset(seed=0)
    t = time.perf_counter()
    for _ in range(n):
        env.reset()
        env.expert_action()
    ms = (time.perf_counter() - t) / n * 1000
    env.close()
    return ms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, nargs="+", default=[1, 4, 8])
    ap.add_argument("--n", type=int, default=80)
    ap.add_argument("--out", type=Path, default=Path("results/reset_cost.json"))
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/reset_cost.py", args, None, at_exit=True)
    if args.n < 1 or min(args.repeats) < 1:
        ap.error("--n and every --repeats value must be at least 1")
    res = {f"task_repeats {k}": reset_ms(k, args.n) for k in args.repeats}
    for k, v in res.items():
        print(f"{k}: {v:.1f} ms per reset")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"resets": args.n, "ms_per_reset": res}, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
