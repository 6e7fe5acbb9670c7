"""The evaluation protocol: episode settings shared by every experiment and the episode runner.

Every experiment starts the part `BENCH_START` away from its goal (30 % of the size and 30 deg on
every axis at most) and runs 60 steps; "new goals" are sampled within `NEW_GOALS` of the
assembled pose. Episodes are reproducible under their seed.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from sketch2pose.agents.fine_stage import refine_episode, split_agent
from sketch2pose.agents.lookahead import Lookahead, actor_for
from sketch2pose.agents.models import read_config
from sketch2pose.agents.rollout import EpisodeResult, model_actor, run_episode
from sketch2pose.cad.library import ASSETS_DIR
from sketch2pose.distributed import DistributedError, Pool, TaskFailure
from sketch2pose.drawing.perturb import redraw, reference_sketch
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv

REPO_DIR = ASSETS_DIR.parent
FREECAD_SAMPLE = REPO_DIR / "tests" / "data" / "freecad_sample" / "problems"
# What a Ray worker imports before its first episodes: reading a shipped model needs torch,
# SB3 and our policy classes (about 1.5 s a process, otherwise paid inside the first task).
WARM_MODULES = ("sketch2pose.experiments.protocol", "sketch2pose.agents.policies", "sb3_contrib")
BENCH_START = {"start_translation_frac": (0.3, 0.3), "start_rotation_deg": (30.0, 30.0)}
NEW_GOALS = {"goal_mode": "sampled", "goal_translation_frac": 0.2, "goal_rotation_deg": 30.0}
STEP_ERROR_OFFSETS = (3.0, 6.0, 12.0, 24.0)


def display_path(path: str | Path) -> str:
    """A path as results record it: relative to the repository or the working directory where it
    lies inside either, else its last two components (no machine's absolute path in a result)."""
    p = Path(path).resolve()
    for base in (REPO_DIR, Path.cwd().resolve()):
        if p.is_relative_to(base):
            return p.relative_to(base).as_posix()
    return Path(*p.parts[-2:]).as_posix()


def env_config(model_path: Path, **overrides) -> EnvConfig:
    """The evaluation environment of the agent saved at `model_path`: its training environment
    with the experiment's settings over it."""
    cfg = read_config(model_path)
    spec = cfg.get("env", {})
    action_type = "discrete" if cfg["algo"] == "dqn" else spec.get("action_type", "continuous")
    # The experiment, not the training config, says where the goals are: assembled unless the
    # setting samples them (a model trained on sampled goals would otherwise be tested on them);
    # every episode draws its own task (task_repeats is a training-data setting).
    base = {"action_type": action_type, "max_steps": 60, "goal_mode": "assembled", "task_repeats": 1}
    return EnvConfig.from_dict({**spec, **base, **overrides})


def episodes(
    model,
    cfg: EnvConfig,
    n: int,
    seed: int = 50_000,
    goal_transform: Callable | None = None,
    pool: Pool | None = None,
) -> list[EpisodeResult]:
    """n episodes, reproducible under `seed`, of a model's deterministic policy or of a
    `Lookahead` over it; goal_transform(lines, rng) -> lines perturbs the reference drawing (see
    `reference_goal`); with a `TwoStage` model the episodes whose stop test fired go on with its
    fine stage (`sketch2pose.agents.fine_stage`), its goal read from the same reference drawing.

    With a `pool` on Ray the episodes run as tasks of consecutive episodes each: episode i is
    seeded by `seed + i` wherever it runs, so the list is the one a single process gives."""
    if pool is None or not pool.uses_ray:
        return run_episodes(model, cfg, list(range(n)), seed, goal_transform)
    # One task per worker: each builds its environment and reads the model once (seconds).
    chunks = np.array_split(np.arange(n), min(n, max(pool.workers, 2))) if n else []
    shared = pool.share(model)
    args = [(shared, cfg, [int(i) for i in c], seed, goal_transform) for c in chunks if len(c)]
    done: dict[int, list[EpisodeResult]] = {}
    for j, res in pool.run(run_episodes, args):
        if isinstance(res, TaskFailure):
            raise DistributedError(f"episodes {args[j][2][0]}-{args[j][2][-1]} failed on the cluster: {res.reason}")
        done[j] = res
    return [r for j in range(len(args)) for r in done[j]]


def run_episodes(model, cfg: EnvConfig, indices: list[int], seed: int, goal_transform: Callable | None) -> list[EpisodeResult]:
    """Episodes `seed + i` for i in `indices`, in one environment (see `episodes`)."""
    model, fine = split_agent(model)
    env = MatchSketchEnv(cfg)
    fine_env = MatchSketchEnv(fine.config(cfg)) if fine is not None else None
    out = []
    try:
        for i in indices:
            act = actor_for(model, env, seed + i)
            options, sketch = None, None
            if goal_transform is not None:
                env.reset(seed=seed + i)
                rng = np.random.default_rng(seed + i)
                cam = env.camera
                options = {"task": env.task, "T_goal": env.T_goal, "T_start": env.T_current, "view_center": cam.center_world}
                sketch = reference_sketch(env.task, env.T_goal, cam, goal_transform, rng)
                options["goal_sketch"] = redraw(sketch, cam)
            result = run_episode(env, act, seed + i, options)
            if fine_env is not None and result.success:
                draw = (lambda view, s=sketch: redraw(s, view)) if sketch is not None else None
                result = refine_episode(env, result, fine_env, actor_for(fine.agent, fine_env, seed + i), seed + i, draw)
            out.append(result)
    finally:
        env.close()
        if fine_env is not None:
            fine_env.close()
    return out


def step_errors(model, cfg: EnvConfig, n: int, seed: int = 7000) -> dict[str, float]:
    """Medians over n episodes of the first action's error relative to the expert's: all of it,
    its rotation part and its drawing-plane translation part, each |a - e| / |e| (the expert's
    depth component is zero without a depth action, and the agent's is dropped the same way). The
    policy's own action, also under a `Lookahead`: this measures the network."""
    env = MatchSketchEnv(cfg)
    model = split_agent(model)[0]
    act = model_actor(model.model if isinstance(model, Lookahead) else model)
    rel: dict[str, list[float]] = {"all": [], "rotation": [], "translation": []}
    try:
        for i in range(n):
            obs, _ = env.reset(seed=seed + i)
            e = np.asarray(env.expert_action(), float)
            a, _ = act(obs, None, np.ones((1,), bool))
            a = np.asarray(env.drop_depth(np.asarray(a, np.float32)), float)
            for key, sl in (("all", slice(0, 6)), ("rotation", slice(3, 6)), ("translation", slice(0, 3))):
                rel[key].append(float(np.linalg.norm(a[sl] - e[sl]) / max(np.linalg.norm(e[sl]), 1e-9)))
    finally:
        env.close()
    return {f"median_relative_error_{k}": float(np.median(v)) for k, v in rel.items()} | {"episodes": n}
