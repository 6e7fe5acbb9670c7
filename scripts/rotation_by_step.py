"""Where an agent's episodes go: the median rotation error after each number of steps on the seen
assemblies (benchmark starts, 30 % / 30 deg per axis), optionally with the LSTM state reset every
K steps (is the plateau the LSTM's?).

    python scripts/rotation_by_step.py [--model assets/models/ppo_lstm/model.zip] [--episodes 20]
                                       [--reset-every K] [--new-goals]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

from sketch2pose.agents.models import DEFAULT_MODEL, load_model
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.experiments.protocol import BENCH_START, NEW_GOALS, env_config

REPORT_STEPS = (0, 1, 2, 4, 8, 16, 30, 60)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", type=Path, default=DEFAULT_MODEL)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--reset-every", type=int, default=0, help="reset the LSTM state every K steps (0: never)")
    ap.add_argument("--new-goals", action="store_true", help="goals sampled around the assembled pose")
    args = ap.parse_args()
    model = load_model(args.model)
    cfg = env_config(args.model, sources=("seen",), **BENCH_START, **(NEW_GOALS if args.new_goals else {}))
    env = MatchSketchEnv(cfg)
    errors, successes = [], 0
    try:
        for i in range(args.episodes):
            obs, info = env.reset(seed=50_000 + i)  # the evaluation's episodes
            state, start, errs = None, np.ones(1, bool), [info["rotation_error_deg"]]
            while True:
                if args.reset_every and (len(errs) - 1) % args.reset_every == 0:
                    start = np.ones(1, bool)
                a, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
                obs, _, term, trunc, info = env.step(a)
                start = np.zeros(1, bool)
                errs.append(info["rotation_error_deg"])
                if term or trunc:
                    break
            successes += bool(info["success"])
            errors.append(errs + [errs[-1]] * (cfg.max_steps + 1 - len(errs)))  # a finished episode keeps its pose
    finally:
        env.close()
    E = np.asarray(errors)
    print(f"{args.episodes} episodes, success {successes / args.episodes:.2f}, reset every {args.reset_every or 'never'}")
    print("step:              " + " ".join(f"{k:6d}" for k in REPORT_STEPS))
    print("median rot [deg]:  " + " ".join(f"{np.median(E[:, k]):6.1f}" for k in REPORT_STEPS))


if __name__ == "__main__":
    main()
