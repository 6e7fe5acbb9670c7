"""What the fine stage buys: the shipped agent's benchmark episodes (section 4.5: the 10 seen pairs
with new goals, the 2 unseen pairs; start offsets 30 % / 30 deg on every axis, 60 steps) with
and without the fine stage (`sketch2pose.agents.fine_stage`, `assets/models/ppo_lstm_fine`), the coarse agent
with its lookahead. The same episodes as `sketch2pose evaluate --lookahead K [--fine ...] --only
sec45`.

    python benchmarks/fine_stage.py [--episodes 100] [--lookahead 8] [--out results/fine_stage.json]

Prints success, pose ok, steps, median rotation and plane error per row; writes the JSON and a
plot beside it (fine_stage.png: the share of episodes within each rotation error, per setting).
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
from sketch2pose.agents.fine_stage import FineStage, TwoStage
from sketch2pose.agents.lookahead import Lookahead
from sketch2pose.agents.models import DEFAULT_MODEL, FINE_MODEL, load_model
from sketch2pose.agents.rollout import summarise, summary_line
from sketch2pose.experiments.protocol import BENCH_START, NEW_GOALS, env_config, episodes

ROOT = Path(__file__).resolve().parents[1]
SETTINGS = {"seen, new goals": {"sources": ("seen",), **NEW_GOALS}, "unseen": {"sources": ("unseen",)}}


def plot(rows: dict, path: Path) -> None:
    """Cumulative share of episodes within each final rotation error, one panel per setting."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(SETTINGS), figsize=(5 * len(SETTINGS), 3.4), sharey=True)
    for ax, setting in zip(np.atleast_1d(axes), SETTINGS):
        for label, row in rows.items():
            if not label.startswith(setting):
                continue
            err = np.sort(row["rotation_errors_deg"])
            ax.step(err, np.arange(1, len(err) + 1) / len(err), where="post", label=label.split("; ")[1])
        ax.axvline(3.0, color="gray", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("final rotation error [deg]")
        ax.set_title(setting)
        ax.legend(fontsize=8)
    np.atleast_1d(axes)[0].set_ylabel("share of episodes")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--lookahead", type=int, default=8, help="the coarse agent's candidates per step (1: its policy)")
    ap.add_argument("--fine", type=Path, default=FINE_MODEL, help="the fine stage's model.zip")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "fine_stage.json")
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/fine_stage.py", args, None, at_exit=True)
    if args.lookahead < 1:
        raise SystemExit(f"--lookahead must be >= 1, got {args.lookahead}")
    if not args.fine.is_file():
        raise SystemExit(f"--fine: no model file {args.fine} (train one: sketch2pose train fine_stage)")
    model = load_model(DEFAULT_MODEL)
    coarse = Lookahead(model, args.lookahead) if args.lookahead > 1 else model
    agents = {"coarse agent": coarse, "coarse + fine stage": TwoStage(coarse, FineStage.load(args.fine))}
    rows: dict = {}
    for setting, spec in SETTINGS.items():
        cfg = env_config(DEFAULT_MODEL, **BENCH_START, **spec)
        for name, agent in agents.items():
            t0 = time.perf_counter()
            results = episodes(agent, cfg, args.episodes)
            row = summarise(results)
            row["seconds"] = time.perf_counter() - t0
            row["rotation_errors_deg"] = [r.rotation_error_deg for r in results]
            rows[f"{setting}; {name}"] = row
            print(f"{setting:16s} {name:20s} {summary_line(row)}  ({row['seconds']:.0f} s)", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fine = args.fine.resolve()
    config = {
        "episodes": args.episodes,
        "lookahead": args.lookahead,
        "fine": str(fine.relative_to(ROOT) if fine.is_relative_to(ROOT) else fine),
    }
    args.out.write_text(json.dumps({"config": config, "rows": rows}, indent=1, default=float))
    plot(rows, args.out.with_suffix(".png"))
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")


if __name__ == "__main__":
    main()
