"""The training callbacks: progress bar, charts/, evaluations (eval/ and log.jsonl) and checkpoints."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from sketch2pose.agents.rollout import model_actor, run_episode, summarise
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.training.config import TrainConfig


def evaluate_model(model, env_cfg: EnvConfig, episodes: int, seed: int) -> dict[str, float]:
    """Deterministic episodes on their own environment (seeds seed .. seed + episodes - 1)."""
    env = MatchSketchEnv(env_cfg)
    try:
        results = [run_episode(env, model_actor(model), seed + i) for i in range(episodes)]
    finally:
        env.close()
    return summarise(results)


def make_callbacks(cfg: TrainConfig, run: Path, log_file: Path, resumed: dict | None = None):
    """The training callbacks; `resumed`: what `resume_from` read from the checkpoint."""
    import io
    import random
    import zipfile

    import numpy as np
    import torch
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    resumed = resumed or {}

    class Charts(BaseCallback):
        """charts/: episode length, success and final errors of the training episodes."""

        def _on_step(self) -> bool:
            for info, done in zip(self.locals["infos"], self.locals["dones"]):
                if done:
                    self.logger.record_mean("charts/episode_length", info["steps"])
                    self.logger.record_mean("charts/success", float(info.get("success", False)))
                    self.logger.record_mean("charts/rotation_error_deg", info["rotation_error_deg"])
            return True

    class Evaluate(BaseCallback):
        """eval/: deterministic episodes every cfg.eval_every steps, a line each in log.jsonl."""

        def __init__(self) -> None:
            super().__init__()
            self.next = resumed.get("next_eval", 0)

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                self.next = self.num_timesteps + cfg.eval_every
                stats = evaluate_model(self.model, cfg.eval_config, cfg.eval_episodes, seed=10_000)
                for k, v in stats.items():
                    self.logger.record(f"eval/{k}", v)
                with log_file.open("a") as f:
                    f.write(json.dumps({"timesteps": int(self.num_timesteps), "time": time.time(), **stats}) + "\n")
            return True

    class Progress(BaseCallback):
        """A bar over the run's steps (sketch2pose.progress: tqdm, or events with --json; SB3's own bar needs `rich`)."""

        def _on_training_start(self) -> None:
            from sketch2pose.progress import Bar

            total = self.locals["total_timesteps"]
            self.bar = Bar(total=total, initial=self.model.num_timesteps, desc=cfg.name, unit="step", mininterval=5)
            self.bar.n = self.model.num_timesteps

        def _on_step(self) -> bool:
            self.bar.update(self.num_timesteps - self.bar.n)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    class Checkpoint(BaseCallback):
        """checkpoints/model_<steps>_steps.zip at the first rollout start on or after each multiple
        of cfg.checkpoint_every steps, and at the end: between rollouts, where the network, its optimiser, the
        random generators and the environments' actions so far (on-policy algorithms) tell the
        whole training state (`resume_from`). Written to a hidden temporary name in the same
        folder, then renamed: a run killed while saving leaves the previous checkpoints intact."""

        def __init__(self, evaluate: Evaluate) -> None:
            super().__init__()
            self.evaluate, self.every = evaluate, max(1, cfg.checkpoint_every)
            self.actions = list(resumed.get("actions", []))  # each vectorised step's actions

        def _on_training_start(self) -> None:
            self.on_policy = isinstance(self.model, OnPolicyAlgorithm)
            self.next = (self.model.num_timesteps // self.every + 1) * self.every

        def _on_step(self) -> bool:
            if self.on_policy:
                self.actions.append(np.array(self.locals["clipped_actions"]))
            return True

        def _on_rollout_start(self) -> None:
            if self.model.num_timesteps >= self.next:
                self.next = (self.model.num_timesteps // self.every + 1) * self.every
                self.save()

        def _on_training_end(self) -> None:
            self.save()  # after the last update, a rollout boundary too: a longer --timesteps continues here

        def save(self) -> None:
            m = self.model
            np_state = np.random.get_state()
            state = {
                "num_timesteps": int(m.num_timesteps),
                "n_updates": int(m._n_updates),
                "next_eval": int(self.evaluate.next),
                "environments": self.on_policy,
                "random": random.getstate(),
                "numpy": [np_state[0], *(v.item() if hasattr(v, "item") else v for v in np_state[2:])],
            }
            arrays = {"numpy_rng": np_state[1], "torch_rng": torch.get_rng_state().numpy()}
            if m.device.type == "cuda":
                arrays.update({f"cuda_rng_{i}": s.numpy() for i, s in enumerate(torch.cuda.get_rng_state_all())})
            if self.on_policy:
                n_envs, shape = m.get_env().num_envs, m.action_space.shape
                arrays["actions"] = np.stack(self.actions) if self.actions else np.zeros((0, n_envs, *shape))
                arrays["episode_starts"] = np.asarray(m._last_episode_starts)
                obs = m._last_obs
                arrays.update({f"last_obs_{k}": v for k, v in obs.items()} if isinstance(obs, dict) else {"last_obs": obs})
                lstm = getattr(m, "_last_lstm_states", None)
                if lstm is not None:
                    for name, t in zip(("pi_h", "pi_c", "vf_h", "vf_c"), (*lstm.pi, *lstm.vf)):
                        arrays[f"lstm_{name}"] = t.detach().cpu().numpy()
            buf, npz = io.BytesIO(), io.BytesIO()
            m.save(buf)
            np.savez(npz, **arrays)
            with zipfile.ZipFile(buf, "a", compression=zipfile.ZIP_DEFLATED) as zf:
                zf.writestr("resume_state.json", json.dumps(state))
                zf.writestr("resume_state.npz", npz.getvalue())
            folder = run / "checkpoints"
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"model_{m.num_timesteps}_steps.zip"
            tmp = folder / f".{path.name}.tmp"
            with tmp.open("wb") as f:
                f.write(buf.getvalue())
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)

    evaluate = Evaluate()
    return CallbackList([Progress(), Charts(), evaluate, Checkpoint(evaluate)])
