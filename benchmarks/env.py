"""Environment speed and memory: steps per second (render + reward) in one process at 128 px,
SubprocVecEnv over both cores, and resident memory along a long run (start, every 10 %, end; the
growth over the second half, once the scene and part caches have filled, is the leak figure).

    python benchmarks/env.py [--steps 100000] [--size 128]

Writes results/env.json.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

import sketch2pose  # noqa: F401
from sketch2pose import progress
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.progress import Bar


def rss_mb() -> float:
    """Current resident set size [MB] (from /proc; ru_maxrss is only the peak)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def one_process(cfg: EnvConfig, steps: int, seed: int = 0) -> dict:
    env = MatchSketchEnv(cfg)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(50):  # warm up: scenes and GL contexts
        env.step(env.action_space.sample())
    rss0, resets = rss_mb(), 0
    trace = [(0, rss0)]
    t0 = time.perf_counter()
    for i in Bar(range(1, steps + 1), desc="one process", mininterval=5):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        if term or trunc:
            env.reset()
            resets += 1
        if i % max(steps // 10, 1) == 0:
            trace.append((i, rss_mb()))
    dt = time.perf_counter() - t0
    rss1 = rss_mb()
    scenes = len(env.unwrapped._scenes)
    env.close()
    # The caches (scene_cache open scenes, the procedural pool's parts) fill while new tasks are
    # drawn, then stay; growth after they have filled would be a leak.
    half = [r for i, r in trace if i >= steps // 2]
    return {
        "steps": steps,
        "steps_per_s": steps / dt,
        "resets": resets,
        "rss_start_mb": rss0,
        "rss_end_mb": rss1,
        "rss_growth_second_half_mb": half[-1] - half[0],
        "rss_trace_mb": trace,
        "scenes_open_at_end": scenes,
        "scene_cache": cfg.scene_cache,
    }


def subproc(cfg: EnvConfig, steps: int, n_envs: int = 2) -> dict:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env(
        "sketch2pose/MatchSketch-v0", n_envs=n_envs, seed=0, vec_env_cls=SubprocVecEnv, env_kwargs={"config": cfg}
    )
    venv.reset()
    actions = np.zeros((n_envs, 6), np.float32)
    rng = np.random.default_rng(0)
    for _ in range(20):
        venv.step(rng.uniform(-1, 1, actions.shape).astype(np.float32))
    t0 = time.perf_counter()
    for _ in range(steps // n_envs):
        venv.step(rng.uniform(-1, 1, actions.shape).astype(np.float32))
    dt = time.perf_counter() - t0
    venv.close()
    return {"n_envs": n_envs, "steps": steps, "steps_per_s": steps / dt}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=100_000, help="steps of the one-process run (memory check)")
    ap.add_argument("--subproc-steps", type=int, default=4000)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--out", default="results/env.json", help="JSON file, relative to the repository root")
    ap.add_argument(
        "--pool", type=int, default=20, help="procedural pairs (with the 10 seen: few enough that the caches fill early)"
    )
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/env.py", args, None, at_exit=True)
    cfg = EnvConfig(
        sources=("seen", "procedural"),
        procedural_pool=args.pool,
        procedural_weight=0.5,
        image_size=args.size,
        max_steps=50,
    )
    res = {"image_size": args.size, "cpu_count": os.cpu_count(), "one_process": one_process(cfg, args.steps)}
    res["subproc"] = subproc(cfg, args.subproc_steps)
    res["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(res, indent=1))
    out = Path(__file__).resolve().parents[1] / args.out
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(res, indent=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
