"""Probe: a feed-forward copy of the agent's network cloned on independent states.

Each training state is a fresh reset (start offsets uniform in [0, 35] deg and [0, 35] % per
axis), labelled by the expert; the network is the agent's shared-weight CNN plus one dense tanh
layer, no LSTM, no DAgger, no RL. It separates what the drawings allow from what the agent's
training recipe reaches: the step error near the goal (as `sketch2pose evaluate --only
step_error`) and closed-loop episodes (30 steps, benchmark starts 30 % / 30 deg) on the seen
pairs with assembled and with new goals and on the unseen pairs.

    python scripts/bc_probe.py --sources seen --n 20000 --epochs 8 --image-size 128
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from sketch2pose.agents.policies import SiameseCnn
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.errors import Sketch2PoseError

BENCH = {"start_translation_frac": [0.3, 0.3], "start_rotation_deg": [30.0, 30.0]}
SETTINGS = {
    "seen assembled": {"sources": ["seen"], "goal_mode": "assembled"},
    "seen new goals": {"sources": ["seen"], "goal_mode": "sampled"},
    "unseen": {"sources": ["unseen"], "goal_mode": "assembled"},
}


class Probe(nn.Module):
    def __init__(self, space, fuse_after: int = 3) -> None:
        super().__init__()
        self.cnn = SiameseCnn(space, 32, 256, fuse_after)
        self.head = nn.Sequential(nn.Linear(256, 256), nn.Tanh(), nn.Linear(256, 6))

    def forward(self, goal: torch.Tensor, current: torch.Tensor) -> torch.Tensor:
        return self.head(self.cnn({"goal": goal.float() / 255, "current": current.float() / 255}))

    @torch.no_grad()
    def act(self, obs: dict) -> np.ndarray:
        return np.clip(self(torch.as_tensor(obs["goal"][None]), torch.as_tensor(obs["current"][None]))[0].numpy(), -1, 1)


def collect(cfg: EnvConfig, n: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    env = MatchSketchEnv(cfg)
    goals, currents, actions = [], [], []
    for i in tqdm(range(n), desc="collect", mininterval=2.0):
        # a seeded reset draws a new task; with task_repeats k the k - 1 resets after it keep it
        obs, _ = env.reset(seed=i if i % cfg.task_repeats == 0 else None)
        goals.append(obs["goal"])
        currents.append(obs["current"])
        actions.append(env.expert_action())
    env.close()
    actions_t = torch.as_tensor(np.stack(actions), dtype=torch.float32)
    return torch.as_tensor(np.stack(goals)), torch.as_tensor(np.stack(currents)), actions_t


def cached_collect(cfg: EnvConfig, n: int, cache: Path | None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """collect(), kept in (or read from) an npz file so variants of the network share the states;
    the file records the settings it was collected with and is refused for others."""
    key = json.dumps({"env": cfg.to_dict(), "n": n}, sort_keys=True)
    if cache is not None and cache.exists():
        try:
            with np.load(cache) as z:
                stored, arrays = str(z["key"]), (z["goals"], z["currents"], z["actions"])
        except (OSError, ValueError, KeyError, EOFError) as e:
            msg = f"{cache} is not a state cache of this script ({e!r}); delete it or name another --cache"
            raise Sketch2PoseError(msg) from None
        if stored != key:
            raise Sketch2PoseError(f"{cache} holds states collected with other settings; delete it or name another --cache")
        return tuple(torch.as_tensor(a) for a in arrays)
    data = collect(cfg, n)
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        np.savez(cache, key=key, goals=data[0].numpy(), currents=data[1].numpy(), actions=data[2].numpy())
    return data


def fit(probe: Probe, data, epochs: int, seed: int) -> list[float]:
    goals, currents, actions = data
    opt = torch.optim.Adam(probe.parameters(), lr=5e-4)
    gen = torch.Generator().manual_seed(seed)
    history = []
    for epoch in range(epochs):
        order, total = torch.randperm(len(actions), generator=gen), 0.0
        for b in tqdm(range(0, len(actions), 128), desc=f"epoch {epoch + 1}/{epochs}", leave=False, mininterval=2.0):
            idx = order[b : b + 128]
            loss = nn.functional.mse_loss(probe(goals[idx], currents[idx]), actions[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        history.append(total / len(actions))
        print(f"epoch {epoch + 1}: action mse {history[-1]:.4f}", flush=True)
    return history


def step_error(probe: Probe, base: dict, off: float, n: int) -> float:
    """Median |a - e| / |e| of the first action at offsets of off deg and off % per axis."""
    offsets = {"start_translation_frac": [off / 100] * 2, "start_rotation_deg": [off] * 2}
    env = MatchSketchEnv(EnvConfig.from_dict({**base, "sources": ["seen"], "goal_mode": "assembled", **offsets}))
    rel = []
    for i in range(n):
        obs, _ = env.reset(seed=7000 + i)
        e = np.asarray(env.expert_action(), float)
        a = np.asarray(env.drop_depth(probe.act(obs)), float)
        rel.append(np.linalg.norm(a - e) / max(np.linalg.norm(e), 1e-9))
    env.close()
    return float(np.median(rel))


def closed_loop(probe: Probe, base: dict, setting: dict, n: int, steps: int = 30) -> dict:
    env = MatchSketchEnv(EnvConfig.from_dict({**base, **BENCH, **setting}))
    rot, plane, success, used = [], [], [], []
    for i in range(n):
        obs, _ = env.reset(seed=9000 + i)
        info: dict = {}
        n_steps = 0
        while n_steps < steps:
            obs, _, term, trunc, info = env.step(probe.act(obs))
            n_steps += 1
            if term or trunc:
                break
        err = env.pose_error()
        rot.append(err["rotation_error_deg"])
        plane.append(err["translation_error_plane_frac"])
        success.append(bool(info.get("success", False)))
        used.append(n_steps)
    env.close()
    rot_a, plane_a = np.asarray(rot), np.asarray(plane)
    return {
        "success": float(np.mean(success)),
        "pose_ok": float(np.mean((rot_a < 5.0) & (plane_a < 0.05))),
        "mean_steps": float(np.mean(used)),
        "median_rotation_error_deg": float(np.median(rot_a)),
        "median_translation_error_plane_frac": float(np.median(plane_a)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sources", default="seen", help="comma-separated task sources of the training states")
    ap.add_argument("--n", type=int, default=20000, help="training states")
    ap.add_argument("--epochs", type=int, default=8)
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--env", default="{}", help="further EnvConfig settings as JSON")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fuse-after", type=int, default=3, help="shared convolutions before the two drawings' maps meet (1-3)")
    ap.add_argument("--cache", type=Path, default=None, help="npz file of the training states, written once, read after")
    ap.add_argument("--out", type=Path, default=None, help="JSON file (default results/bc_probe_<sources>_<size>.json)")
    args = ap.parse_args()
    if args.n < 1 or args.epochs < 1 or args.episodes < 1:
        ap.error("--n, --epochs and --episodes must be at least 1")
    try:
        env_extra = json.loads(args.env)
    except json.JSONDecodeError as e:
        ap.error(f"--env must be a JSON object of EnvConfig settings, e.g. '{{\"procedural_pool\": 2000}}': {e}")
    if not isinstance(env_extra, dict):
        ap.error("--env must be a JSON object of EnvConfig settings")
    # The probe regresses the continuous expert action from the two drawings only.
    if env_extra.get("action_type", "continuous") != "continuous" or env_extra.get("diff", False):
        ap.error("the probe needs action_type 'continuous' and no diff image; drop those settings from --env")
    torch.manual_seed(args.seed)
    base = {"image_size": args.image_size, **env_extra}
    starts = {"start_translation_frac": [0.0, 0.35], "start_rotation_deg": [0.0, 35.0]}
    try:
        train_cfg = EnvConfig.from_dict({**base, "sources": args.sources.split(","), **starts})
        env = MatchSketchEnv(train_cfg)  # checks the sources before the long collection
        env.reset(seed=0)
        probe = Probe(env.observation_space, args.fuse_after)
    except Sketch2PoseError as e:
        ap.error(str(e))
    env.close()
    t0 = time.time()
    try:
        data = cached_collect(train_cfg, args.n, args.cache)
    except Sketch2PoseError as e:
        ap.error(str(e))
    t1 = time.time()
    history = fit(probe, data, args.epochs, args.seed)
    probe.eval()
    t2 = time.time()
    res = {
        "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
        "action_mse_by_epoch": history,
        "seconds": {"collect": t1 - t0, "fit": t2 - t1},
        "step_error": {f"{o} deg / {o} % per axis": step_error(probe, base, o, args.episodes) for o in (3, 6, 12, 24)},
        "closed_loop_30_steps": {k: closed_loop(probe, base, s, args.episodes) for k, s in SETTINGS.items()},
    }
    print(json.dumps({k: res[k] for k in ("step_error", "closed_loop_30_steps")}, indent=1))
    out = args.out or Path("results") / f"bc_probe_{args.sources.replace(',', '+')}_{args.image_size}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
