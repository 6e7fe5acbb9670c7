"""What the lookahead buys, and what the policy adds to it: the shipped agent's benchmark
episodes (section 4.5: the 10 seen pairs with new goals, the 2 unseen pairs; start offsets 30 % /
30 deg on every axis, 60 steps) under each way of choosing the action:

    policy        the policy's mean action (the plain agent)
    sampled       one sample of the policy's Gaussian per step
    lookahead-K   K candidates (the mean and K - 1 samples of the policy's Gaussian), each drawn,
                  the closest to the goal sketch taken (`sketch2pose.agents.lookahead`)
    random-K      K random moves (0.3 N(0, 1) units) and no policy, the closest taken

and, with --strict, lookahead-8 under a stricter stop test (0.15 px instead of 0.25 px at 64 px,
which certifies about 3 deg: `benchmarks/stop_test.py`).

    python benchmarks/lookahead.py [--episodes 100] [--variants policy lookahead-8 random-8] [--strict]
        [--max-steps 60]

Writes results/lookahead.json and a bar plot per setting beside it (lookahead_seen.png,
lookahead_unseen.png); `--plot results/lookahead.json` redraws the plots from a saved run.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

import sketch2pose  # noqa: F401
from sketch2pose import progress
from sketch2pose.agents.lookahead import Lookahead, actor_for, random_search_actor
from sketch2pose.agents.models import DEFAULT_MODEL, load_model
from sketch2pose.agents.rollout import model_actor, run_episode, summarise, summary_line
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.experiments.protocol import BENCH_START, NEW_GOALS, env_config
from sketch2pose.experiments.report import bar_plot
from sketch2pose.progress import Bar

ROOT = Path(__file__).resolve().parents[1]
SETTINGS = {"seen, new goals": {"sources": ("seen",), **NEW_GOALS}, "unseen": {"sources": ("unseen",)}}


def valid(variant: str) -> bool:
    name, _, k = variant.partition("-")
    return variant in ("policy", "sampled") or (name in ("lookahead", "random") and k.isdigit() and int(k) >= 1)


def actor(variant: str, model, env, seed: int):
    rng = np.random.default_rng([seed, 1])
    if variant == "policy":
        return model_actor(model)
    if variant == "sampled":
        return model_actor(model, deterministic=False)
    name, _, k = variant.partition("-")
    if name == "lookahead" and k.isdigit():  # as `sketch2pose evaluate --lookahead K` runs it
        return actor_for(Lookahead(model, int(k)), env, seed)
    if name == "random" and k.isdigit():
        return random_search_actor(env, int(k), rng)
    raise SystemExit(f"unknown variant {variant!r}: policy, sampled, lookahead-K or random-K")


def plot(rows: dict, out: Path) -> list[Path]:
    """Success, pose ok and mean steps of every variant, one bar plot per setting."""
    paths = []
    for setting, tag in (("seen, new goals", "seen"), ("unseen", "unseen")):
        data = {k.split(" | ")[0] + ("" if "0.25" in k else " (stop 0.15)"): v for k, v in rows.items() if k.endswith(setting)}
        path = out.with_name(f"{out.stem}_{tag}.png")
        bar_plot(data, f"Choosing the action: {setting}", path)
        paths.append(path)
    return paths


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--variants", nargs="+", default=["policy", "sampled", "lookahead-4", "lookahead-8", "random-8"])
    ap.add_argument("--strict", action="store_true", help="also lookahead-8 with the 0.15 px stop test")
    ap.add_argument("--max-steps", type=int, default=60, help="steps per episode (the evaluation's 60)")
    ap.add_argument("--model", type=Path, default=DEFAULT_MODEL)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "lookahead.json")
    ap.add_argument("--plot", type=Path, help="only redraw the plots of this saved results file")
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/lookahead.py", args, None, at_exit=True)
    if args.plot:
        for path in plot(json.loads(args.plot.read_text())["rows"], args.plot):
            print(f"wrote {path}")
        return
    bad = [v for v in args.variants if not valid(v)]
    if bad:  # before the model loads and the first variant runs for minutes
        raise SystemExit(f"unknown variant(s) {bad}: policy, sampled, lookahead-K or random-K (K >= 1)")
    model = load_model(args.model)
    runs = [(v, 0.25) for v in args.variants] + ([("lookahead-8", 0.15)] if args.strict else [])
    rows = {}
    for variant, stop_px in runs:
        for setting, spec in SETTINGS.items():
            cfg = env_config(args.model, **BENCH_START, **spec, success_px=stop_px, max_steps=args.max_steps)
            env = MatchSketchEnv(cfg)
            t0, results = time.perf_counter(), []
            for i in Bar(range(args.episodes), desc=f"{variant} {stop_px} {setting}", leave=False):
                seed = 50_000 + i  # the evaluation's episodes (sketch2pose evaluate --only sec45)
                results.append(run_episode(env, actor(variant, model, env, seed), seed))
            env.close()
            key = f"{variant} | stop {stop_px} px | {setting}"
            rows[key] = summarise(results) | {"seconds": time.perf_counter() - t0}
            print(f"{key:48s} {summary_line(rows[key])}", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"model": str(args.model), "episodes": args.episodes, "max_steps": args.max_steps}
    args.out.write_text(json.dumps({**meta, "rows": rows}, indent=1))
    print(f"wrote {args.out}", *(f"and {p}" for p in plot(rows, args.out)))


if __name__ == "__main__":
    main()
