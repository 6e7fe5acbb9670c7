"""Warm start: behaviour cloning and DAgger from the simulator's expert.

The simulator knows the true pose, so the expert action (the pose difference clipped to the
action bounds, symmetry-aware; `sketch2pose.envs.actions.expert_action`) exists in every state.
Round 0 follows the expert with action noise (states near its path); later rounds follow the
policy being trained (DAgger: the states the policy visits, labelled by the expert). The first
`independent_rounds` rounds instead collect independent states: every state a fresh reset (its
start offset drawn anew), labelled by the expert, with no trajectory: they cover the start
distribution more evenly than trajectories do for the same CPU time (docs/experiments.md; the
shipped agent clones 50k independent states, then DAgger). They carry no return,
so the value head learns from the later rounds only. The policy's mean action regresses the
expert's (MSE); the value head regresses the discounted return of the rollouts. Recurrent
policies train on chunks of the rollout stream, the LSTM reset at episode
starts as in PPO-LSTM's own updates.
"""

from __future__ import annotations

import json
import logging
import zipfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from sketch2pose import schema
from sketch2pose.distributed import Pool
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.errors import Sketch2PoseError, choices_message
from sketch2pose.progress import Bar
from sketch2pose.training.expert_data import ExpertData, collect_independent, concat, rollouts, sharded

log = logging.getLogger(__name__)
LOSSES = ("mse", "relative")


def action_loss(mean: torch.Tensor, expert: torch.Tensor, kind: str, eps: float = 0.1) -> torch.Tensor:
    """Cloning loss of a batch (N, 6): "mse" = mean_i |a_i - e_i|^2 / 6 (torch's MSE);
    "relative" = mean_i |a_i - e_i|^2 / (|e_i|^2 + eps^2)."""
    if kind == "mse":
        return torch.nn.functional.mse_loss(mean, expert)
    err = ((mean - expert) ** 2).sum(dim=1)
    return (err / ((expert**2).sum(dim=1) + eps**2)).mean()


@dataclass(frozen=True)
class BCConfig:
    """Settings of the warm start.

    Attributes:
        steps_per_round: environment steps collected per round.
        rounds: collection rounds (round 0 expert, then DAgger).
        epochs: passes over all data after each round.
        batch_size: samples per gradient step.
        chunk: sequence length for recurrent policies [steps].
        lr: Adam learning rate.
        noise: std of the Gaussian noise added to executed actions.
        max_episode_steps: cut rollouts after this many steps.
        value_coef: weight of the value loss.
        log_std: the policy's log std set after cloning (exploration of the fine-tuning).
        loss: "mse": mean of |a - e|^2 over the batch (a the policy's mean action, e the
            expert's); "relative": mean of |a - e|^2 / (|e|^2 + relative_eps^2). Repeated steps
            converge where |a - e| < |e|, and under MSE the saturated steps far from the goal
            dominate; "relative" weighs the small steps near it. At 64 px it did worse at every
            offset (docs/experiments.md), as the drawings hardly show those last degrees; it is
            kept for drawings that do.
        relative_eps: floor of the relative loss's denominator [action units; 0.1 = 1.5 deg].
        independent_rounds: the first this many rounds collect independent states (see the
            module docstring) instead of rollouts.
        shards: a round's independent states come in this many pieces, each from its own
            environment seeded round seed + shard (`sketch2pose.training.expert_data`): part of
            the recipe, as it fixes the data. Absent from a config: `workers` (as before 0.2).
        rollout_shards: the same for rollout rounds (1: one stream of this process's
            environment, its action noise from the warm start's generator).
        workers: shards collected at once: 1 in this process, more as Ray tasks
            (`sketch2pose.distributed.Pool`; the data do not depend on it).
        expert_first: round 0, when it is not an independent round, follows the expert; False:
            it follows the policy (DAgger from the first round, for a network that already
            acts, e.g. one started from `init_from`).
    """

    steps_per_round: int = 20000
    rounds: int = 3
    epochs: int = 4
    batch_size: int = 128
    chunk: int = 8
    lr: float = 3e-4
    noise: float = 0.3
    max_episode_steps: int = 10
    value_coef: float = 0.02
    log_std: float = -1.6
    loss: str = "mse"
    relative_eps: float = 0.1
    independent_rounds: int = 0
    shards: int = 1
    rollout_shards: int = 1
    workers: int = 1
    expert_first: bool = True

    def __post_init__(self) -> None:
        if not 0 <= self.independent_rounds <= self.rounds:
            raise Sketch2PoseError(
                f"warm_start.independent_rounds must lie in [0, rounds={self.rounds}], got {self.independent_rounds}"
            )
        for name in ("workers", "shards", "rollout_shards"):
            if getattr(self, name) < 1:
                raise Sketch2PoseError(f"warm_start.{name} must be at least 1, got {getattr(self, name)}")
        if self.loss not in LOSSES:
            raise Sketch2PoseError(choices_message("warm_start.loss", self.loss, LOSSES))
        if self.relative_eps <= 0:
            raise Sketch2PoseError(f"warm_start.relative_eps must be positive, got {self.relative_eps}")

    @classmethod
    def from_dict(cls, spec: dict | None) -> BCConfig:
        """Settings from a config's `warm_start` mapping, each checked for its type and range."""
        if spec is not None and not isinstance(spec, dict):
            raise Sketch2PoseError(f"warm_start must be a mapping of setting: value (or null), got {spec!r}"[:200])
        spec = dict(spec or {})
        names = set(cls.__dataclass_fields__)
        unknown = sorted(set(spec) - names)
        if unknown:
            raise Sketch2PoseError(f"unknown warm_start settings {unknown}; valid settings: {', '.join(sorted(names))}")
        checked = {}
        for key, value in spec.items():
            default, where = getattr(cls, key), f"warm_start.{key}"
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise Sketch2PoseError(f"{where} must be true or false, got {value!r}"[:200])
                checked[key] = value
            elif isinstance(default, int):
                checked[key] = schema.integer(value, where, Sketch2PoseError, lo=0, hi=10**8)
            elif isinstance(default, float):
                checked[key] = schema.number(value, where, Sketch2PoseError, lo=-1e6, hi=1e6)
            else:
                checked[key] = value
        for key in ("steps_per_round", "epochs", "batch_size", "chunk", "max_episode_steps"):
            if checked.get(key, 1) < 1:
                raise Sketch2PoseError(f"warm_start.{key} must be at least 1, got {checked[key]}")
        if "shards" not in checked and "workers" in checked:
            checked["shards"] = checked["workers"]  # a config from before shards: its data as then
        if checked.get("lr", 1.0) <= 0:
            raise Sketch2PoseError(f"warm_start.lr must be positive, got {checked['lr']}")
        return cls(**checked)


def batch_obs(obs: dict[str, np.ndarray], idx: np.ndarray, device: torch.device | str = "cpu") -> dict[str, torch.Tensor]:
    """A batch of stored uint8 observations as the policy's forward pass takes them: raw values
    as floats, since SB3's `extract_features` scales images to [0, 1] itself (`predict` feeds the
    same): scaling here as well would clone the policy on drawings 255 x fainter than those it
    sees when acting."""
    return {k: torch.as_tensor(v[idx], device=device).float() for k, v in obs.items()}


def _mean_and_value(policy, obs: dict[str, torch.Tensor], starts: torch.Tensor, n_seq: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean action and value of a batch (recurrent: n_seq chunks laid end to end)."""
    if hasattr(policy, "lstm_actor"):
        from sb3_contrib.common.recurrent.type_aliases import RNNStates

        def zeros(lstm):
            shape = (lstm.num_layers, n_seq, lstm.hidden_size)
            return (torch.zeros(shape, device=policy.device), torch.zeros(shape, device=policy.device))

        states = RNNStates(zeros(policy.lstm_actor), zeros(policy.lstm_critic or policy.lstm_actor))
        features = policy.extract_features(obs)
        pi_f, vf_f = (features, features) if policy.share_features_extractor else features
        latent_pi, _ = policy._process_sequence(pi_f, states.pi, starts, policy.lstm_actor)
        if policy.lstm_critic is not None:
            latent_vf, _ = policy._process_sequence(vf_f, states.vf, starts, policy.lstm_critic)
        elif policy.shared_lstm:
            latent_vf = latent_pi.detach()
        else:
            latent_vf = policy.critic(vf_f)
        latent_pi = policy.mlp_extractor.forward_actor(latent_pi)
        latent_vf = policy.mlp_extractor.forward_critic(latent_vf)
        return policy.action_net(latent_pi), policy.value_net(latent_vf).flatten()
    dist = policy.get_distribution(obs)
    return dist.distribution.mean, policy.predict_values(obs).flatten()


def fit(model, data: ExpertData, cfg: BCConfig, rng: np.random.Generator) -> dict[str, float]:
    """Gradient steps of behaviour cloning on all data; returns the last epoch's mean losses."""
    policy = model.policy
    policy.set_training_mode(True)
    opt = torch.optim.Adam(policy.parameters(), lr=cfg.lr)
    recurrent = hasattr(policy, "lstm_actor")
    L = cfg.chunk if recurrent else 1
    n_chunks = len(data.actions) // L
    per_batch = max(1, cfg.batch_size // L)
    stats: dict[str, float] = {}
    for epoch in range(cfg.epochs):
        order = rng.permutation(n_chunks)
        losses = []
        for b in Bar(range(0, n_chunks, per_batch), desc=f"bc epoch {epoch + 1}/{cfg.epochs}", leave=False, mininterval=2.0):
            idx = (order[b : b + per_batch, None] * L + np.arange(L)[None]).ravel()
            dev = policy.device
            obs = batch_obs(data.obs, idx, dev)
            starts = torch.as_tensor(data.starts[idx], dtype=torch.float32, device=dev)
            if recurrent:
                starts = starts.reshape(-1, L)
                starts[:, 0] = 1.0  # each chunk starts from a zero LSTM state
                starts = starts.reshape(-1)
            mean, value = _mean_and_value(policy, obs, starts, len(idx) // L)
            expert = torch.as_tensor(data.actions[idx], device=dev)
            a_loss = torch.nn.functional.mse_loss(mean, expert)
            returns = torch.as_tensor(data.returns[idx], device=dev)
            has_return = torch.isfinite(returns)
            v_loss = (
                torch.nn.functional.mse_loss(value[has_return], returns[has_return]) if has_return.any() else value.sum() * 0.0
            )
            fit_loss = a_loss if cfg.loss == "mse" else action_loss(mean, expert, cfg.loss, cfg.relative_eps)
            loss = fit_loss + cfg.value_coef * v_loss
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(policy.parameters(), 1.0)
            opt.step()
            losses.append((a_loss.item(), v_loss.item() if has_return.any() else np.nan, fit_loss.item()))
        cols = np.asarray(losses)
        a, f = cols[:, 0].mean(), cols[:, 2].mean()
        v = float(np.nanmean(cols[:, 1])) if np.isfinite(cols[:, 1]).any() else float("nan")
        stats = {"bc/action_mse": float(a), f"bc/action_{cfg.loss}": float(f)}
        if np.isfinite(v):  # no value target when every sample is an independent state
            stats["bc/value_mse"] = v
        log.info("bc epoch %d: action mse %.4f (%s loss %.4f) value mse %.3f", epoch + 1, a, cfg.loss, f, v)
    policy.set_training_mode(False)
    return stats


def _save_round(folder: Path, k: int, new: ExpertData, model, history: list, rng: np.random.Generator, spec: dict) -> None:
    """Round k's data and model, then `rounds.json` (written last: it marks the round done). Each
    file goes to a temporary name first, then is renamed: a kill leaves whole files only."""
    folder.mkdir(parents=True, exist_ok=True)
    arrays = {"actions": new.actions, "starts": new.starts, "returns": new.returns}
    tmp = folder / f".round_{k}_data.npz.tmp"
    with tmp.open("wb") as f:
        np.savez_compressed(f, **arrays, **{f"obs_{key}": v for key, v in new.obs.items()})
    tmp.replace(folder / f"round_{k}_data.npz")
    tmp = folder / f".round_{k}_model.zip.tmp"
    with tmp.open("wb") as f:
        model.save(f)
    tmp.replace(folder / f"round_{k}_model.zip")
    tmp = folder / "rounds.json.tmp"
    tmp.write_text(json.dumps({"config": spec, "history": history, "rng": rng.bit_generator.state}))
    tmp.replace(folder / "rounds.json")


def _load_rounds(folder: Path, model, rng: np.random.Generator, spec: dict) -> tuple[ExpertData | None, list]:
    """The rounds a stopped warm start finished: their data, the model after the last, the rng."""
    state_file = folder / "rounds.json"
    if not state_file.is_file():
        return None, []
    state = json.loads(state_file.read_text())
    if state["config"] != spec:
        raise Sketch2PoseError(
            f"{folder} holds the rounds of a warm start with other settings ({state['config']}); "
            "delete the folder or train without --resume"
        )
    data = None
    try:
        for k in range(len(state["history"])):
            with np.load(folder / f"round_{k}_data.npz") as z:
                obs = {key[4:]: z[key] for key in z.files if key.startswith("obs_")}
                data = concat(data, ExpertData(obs, z["actions"], z["starts"], z["returns"]))
        model.set_parameters(str(folder / f"round_{len(state['history']) - 1}_model.zip"), device=model.device)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        raise Sketch2PoseError(
            f"{folder} holds an unreadable round of a stopped warm start ({exc}); delete the folder to start the "
            "warm start afresh"
        ) from None
    rng.bit_generator.state = state["rng"]
    print(f"warm start: resuming after round {len(state['history'])} from {folder}")
    return data, state["history"]


def resume_spec(cfg: BCConfig, seed: int) -> dict:
    """The settings a stopped warm start must share with its resume: all but `workers`, which do
    not change the data."""
    return {k: v for k, v in {**asdict(cfg), "seed": seed}.items() if k != "workers"}


def warm_start(
    model, env: MatchSketchEnv, cfg: BCConfig, seed: int, logger=None, folder: Path | None = None, address: str | None = None
) -> list[dict[str, float]]:
    """Behaviour cloning, then DAgger rounds; sets the policy's log std afterwards (continuous).

    With `folder`, each finished round's data and model are saved there, and a warm start stopped
    midway resumes after its last finished round (the same result as an uninterrupted run). The
    shards of a round are collected by `cfg.workers` Ray tasks at once (on the cluster at
    `address`, if given); the learner stays in this process.
    """
    rng = np.random.default_rng(seed)
    spec = resume_spec(cfg, seed)
    data, history = (None, []) if folder is None else _load_rounds(folder, model, rng, spec)
    sharded_rounds = (cfg.independent_rounds > 0 and cfg.shards > 1) or (
        cfg.rounds > cfg.independent_rounds and cfg.rollout_shards > 1
    )
    with Pool(
        cfg.workers if sharded_rounds else 1, address if sharded_rounds else None, warm=("sketch2pose.training.expert_data",)
    ) as pool:
        for k in range(len(history), cfg.rounds):
            new = _collect_round(model, env, cfg, k, seed + 1000 * k, rng, pool)
            data = concat(data, new)
            stats = fit(model, data, cfg, rng)
            stats["bc/samples"] = float(len(data.actions))
            history.append(stats)
            if folder is not None:
                _save_round(folder, k, new, model, history, rng, spec)
            if logger is not None:
                for key, v in stats.items():
                    logger.record(key, v)
                logger.dump(k)
            print(f"warm start round {k + 1}/{cfg.rounds}: {len(data.actions)} samples, action mse {stats['bc/action_mse']:.4f}")
    if hasattr(model.policy, "log_std"):
        with torch.no_grad():
            model.policy.log_std.fill_(cfg.log_std)
    return history


def _collect_round(
    model, env: MatchSketchEnv, cfg: BCConfig, k: int, seed: int, rng: np.random.Generator, pool: Pool
) -> ExpertData:
    """Round k's states: independent resets, or rollouts of the expert (round 0) or the policy."""
    if k < cfg.independent_rounds:
        return collect_independent(env, cfg.steps_per_round, cfg.shards, seed, pool)
    policy = None if k == 0 and cfg.expert_first else model
    if cfg.rollout_shards == 1:
        return rollouts(env, policy, cfg.steps_per_round, cfg.noise, cfg.max_episode_steps, model.gamma, rng, seed)
    kw = {"noise": cfg.noise, "max_episode_steps": cfg.max_episode_steps, "gamma": model.gamma}
    return sharded(env, "rollouts", cfg.steps_per_round, cfg.rollout_shards, seed, pool, policy, **kw)
