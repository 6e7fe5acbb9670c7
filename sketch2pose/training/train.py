"""`sketch2pose train CONFIG`: one readable training entry for every agent.

`train` builds the SB3 algorithm from the config (`sketch2pose.training.config`), optionally
starts its network from another model (`init_from`) and warm-starts it (behaviour cloning, then
DAgger: `warm_start`), then runs reinforcement learning with the callbacks of
`sketch2pose.training.callbacks`. The run folder (`sketch2pose.training.runs`) holds the config,
TensorBoard scalars (SB3's rollout/ and train/, plus charts/ and eval/), checkpoints, `log.jsonl`
(one line per evaluation) and the final `model.zip`. A run stopped at any moment, even by
SIGKILL, continues from its last checkpoint with --resume (`sketch2pose.training.checkpoints`).
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

import yaml

from sketch2pose.agents.model_zip import read_model_zip
from sketch2pose.agents.models import algo_class
from sketch2pose.cad.library import ASSETS_DIR
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.training.callbacks import evaluate_model, make_callbacks
from sketch2pose.training.checkpoints import latest_checkpoint, resume_from
from sketch2pose.training.config import TrainConfig, resolve_device
from sketch2pose.training.runs import save_atomic, select_best, trim_log, write_atomic, write_summary
from sketch2pose.training.warm_start import BCConfig, warm_start

ENV_ID = "sketch2pose/MatchSketch-v0"


def make_vec_env(cfg: TrainConfig, seed: int):
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    cls = SubprocVecEnv if cfg.vec_env == "subproc" and cfg.n_envs > 1 else DummyVecEnv
    return sb3_make_vec_env(ENV_ID, n_envs=cfg.n_envs, seed=seed, vec_env_cls=cls, env_kwargs={"config": cfg.env_config})


def init_weights(model, init_from: str) -> None:
    """Start the network from a saved model's weights (loaded with weights_only=True by SB3)."""
    p = Path(init_from)
    if not p.is_absolute() and not p.is_file():
        p = ASSETS_DIR.parent / init_from
    if not p.is_file():
        hint = ""
        parts = Path(init_from).parts
        if len(parts) > 2 and parts[0] == "runs":
            hint = f" (a run's model exists once that run is trained: sketch2pose train {parts[1]} --run runs/{parts[1]})"
        raise Sketch2PoseError(f"init_from: model not found: {init_from}{hint}")
    read_model_zip(p)  # a damaged or crafted zip is refused here, with its reason
    try:
        model.set_parameters(str(p), exact_match=True, device=model.device)
    except (RuntimeError, ValueError, KeyError) as exc:
        raise Sketch2PoseError(
            f"init_from: the weights of {p} do not fit this config's network (policy settings must match): {exc}"
        ) from None
    print(f"network initialised from {p}")


def train(
    cfg: TrainConfig,
    run: str | Path | None = None,
    resume: bool = False,
    timesteps: int | None = None,
    address: str | None = None,
) -> Path:
    """Train (or resume) a run; returns the path of the final model.

    Every file a resume reads is written whole or not at all (to a hidden temporary name in the
    same folder, then renamed), so a run killed at any moment continues with `resume`
    (docs/training.md, "Stopping and resuming"). `address`: an existing Ray cluster for the warm
    start's expert data (default: a local one when the config's `warm_start.workers` > 1)."""
    import torch
    from stable_baselines3.common.utils import set_random_seed

    run = Path(run or Path("runs") / cfg.name)
    run.mkdir(parents=True, exist_ok=True)
    write_atomic(run / "config.yaml", yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    log_file = run / "log.jsonl"
    set_random_seed(cfg.seed)
    torch.set_num_threads(max(1, torch.get_num_threads()))
    device = resolve_device(cfg.device)
    print(f"training on {device} (MUJOCO_GL={os.environ.get('MUJOCO_GL')})")
    env = make_vec_env(cfg, cfg.seed)
    cls, policy = algo_class(cfg.algo)
    total = timesteps if timesteps is not None else cfg.total_timesteps
    ckpt = latest_checkpoint(run / "checkpoints") if resume else None
    t0 = time.time()
    try:
        model = cls(
            policy, env, seed=cfg.seed, device=device, tensorboard_log=str(run / "tb"), policy_kwargs=cfg.policy_kwargs(),
            **cfg.hyperparams,
        )  # fmt: skip
    except (AssertionError, ValueError, TypeError) as exc:  # SB3 checks its arguments with assertions
        env.close()
        detail = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise Sketch2PoseError(f"config {cfg.name}: {cfg.algo} refused its hyperparams {cfg.hyperparams}: {detail}") from None
    warm, resumed = run / "warm_start.zip", {}
    if ckpt is not None:
        print(f"resuming from {ckpt}")
        resumed = resume_from(model, ckpt, total_timesteps=total)
    if resume and log_file.is_file():
        trim_log(log_file, warm.is_file(), model.num_timesteps if ckpt is not None else None)
    if ckpt is not None:
        remaining = max(0, total - model.num_timesteps)
    else:
        remaining = total
        if cfg.init_from:
            init_weights(model, cfg.init_from)
        if cfg.warm_start is not None:
            rounds = run / "warm_start_rounds"
            if resume and warm.is_file():
                print(f"warm start found: {warm}")
                model.set_parameters(str(warm), device=device)
                shutil.rmtree(rounds, ignore_errors=True)  # left by a run stopped as it saved warm_start.zip
            else:
                if not resume and rounds.exists():
                    shutil.rmtree(rounds)
                bc_env = MatchSketchEnv(cfg.env_config)
                history = warm_start(model, bc_env, BCConfig.from_dict(cfg.warm_start), cfg.seed, folder=rounds, address=address)
                bc_env.close()
                stats = evaluate_model(model, cfg.eval_config, cfg.eval_episodes, seed=10_000)
                write_atomic(
                    run / "warm_start.json",
                    json.dumps({"history": history, "eval": stats, "seconds": time.time() - t0}, indent=1),
                )
                with log_file.open("a") as f:
                    f.write(json.dumps({"timesteps": 0, "phase": "warm_start", "time": time.time(), **stats}) + "\n")
                save_atomic(model, warm)  # the resume point from now on
                shutil.rmtree(rounds, ignore_errors=True)
                print(f"warm start: eval {stats}")
    if remaining > 0:
        callbacks = make_callbacks(cfg, run, log_file, resumed)
        model.learn(remaining, callback=callbacks, reset_num_timesteps=ckpt is None, tb_log_name="tb")
    save_atomic(model, run / "model.zip")
    env.close()
    final = evaluate_model(model, cfg.eval_config, cfg.eval_episodes, seed=10_000)
    with log_file.open("a") as f:
        f.write(json.dumps({"timesteps": int(model.num_timesteps), "phase": "final", "time": time.time(), **final}) + "\n")
    select_best(run, final)
    write_summary(cfg, run, time.time() - t0, model.num_timesteps, device)
    return run / "model.zip"
