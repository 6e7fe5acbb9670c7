"""States labelled by the simulator's expert: rollouts with action noise, and independent resets.

A round's states are cut into `shards`, each collected by its own environment from its own seed
(shard s of a round seeded `seed + s`): the shards, not the processes, fix the data, so any
number of workers, in this process or as Ray tasks (`sketch2pose.distributed.Pool`), gives the
same dataset in the same order. One shard is the stream of the environment handed in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sketch2pose.distributed import DistributedError, Pool, TaskFailure
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.progress import Bar


@dataclass
class ExpertData:
    """Labelled states (N of them).

    Attributes:
        obs: observation key -> (N, ...) arrays.
        actions: (N, 6) the expert's action in each state [action units].
        starts: (N,) True where an episode starts (the LSTM is reset there).
        returns: (N,) discounted returns of the rollouts; NaN where a state has none (independent).
    """

    obs: dict[str, np.ndarray]
    actions: np.ndarray
    starts: np.ndarray
    returns: np.ndarray


def concat(a: ExpertData | None, b: ExpertData) -> ExpertData:
    """`a` then `b` (`b` alone when `a` is None)."""
    if a is None:
        return b
    return ExpertData(
        {k: np.concatenate([a.obs[k], b.obs[k]]) for k in a.obs},
        np.concatenate([a.actions, b.actions]),
        np.concatenate([a.starts, b.starts]),
        np.concatenate([a.returns, b.returns]),
    )


def _policy_actor(model):
    from sketch2pose.agents.rollout import model_actor

    return model_actor(model, deterministic=True)


def rollouts(
    env: MatchSketchEnv,
    model,
    n_steps: int,
    noise: float,
    max_episode_steps: int,
    gamma: float,
    rng: np.random.Generator,
    seed: int,
) -> ExpertData:
    """Roll out (the expert when model is None, else the model) with Gaussian action noise of std
    `noise` [action units], episodes cut at `max_episode_steps`; every state labelled by the expert."""
    act = None if model is None else _policy_actor(model)
    keys = list(env.observation_space.spaces)
    obs_buf: dict[str, list] = {k: [] for k in keys}
    acts, starts, rewards, ends = [], [], [], []
    obs, _ = env.reset(seed=seed)
    state, start, t = None, True, 0
    for _ in Bar(range(n_steps), desc="collect", leave=False, mininterval=2.0):
        expert = np.asarray(env.expert_action(), np.float32)
        for k in keys:
            obs_buf[k].append(obs[k])
        acts.append(expert)
        starts.append(start)
        if act is None:
            a = expert
        else:
            a, state = act(obs, state, np.array([start]))
        a = np.clip(np.asarray(a, np.float32) + rng.normal(0.0, noise, 6).astype(np.float32), -1.0, 1.0)
        obs, r, term, trunc, _ = env.step(a)
        rewards.append(r)
        t += 1
        start = False
        done = term or trunc or t >= max_episode_steps
        ends.append(done)
        if done:
            obs, _ = env.reset()
            state, start, t = None, True, 0
    rewards_a, ends_a = np.asarray(rewards, np.float32), np.asarray(ends, bool)
    returns = np.zeros_like(rewards_a)
    g = 0.0
    for i in range(len(rewards_a) - 1, -1, -1):
        g = rewards_a[i] + (0.0 if ends_a[i] else gamma * g)
        returns[i] = g
    return ExpertData({k: np.stack(v) for k, v in obs_buf.items()}, np.stack(acts), np.asarray(starts, bool), returns)


def independent(env: MatchSketchEnv, n: int, seed: int, bar: bool = True) -> ExpertData:
    """n fresh resets (the first seeded, the rest following) and the expert's action in each."""
    keys = list(env.observation_space.spaces)
    obs_buf: dict[str, list] = {k: [] for k in keys}
    acts = []
    for i in Bar(range(n), desc="collect independent", leave=False, mininterval=2.0, enabled=bar):
        obs, _ = env.reset(seed=seed if i == 0 else None)
        for k in keys:
            obs_buf[k].append(obs[k])
        acts.append(np.asarray(env.expert_action(), np.float32))
    return ExpertData(
        {k: np.stack(v) for k, v in obs_buf.items()}, np.stack(acts), np.ones(n, bool), np.full(n, np.nan, np.float32)
    )


def shard_task(config: EnvConfig, kind: str, n: int, seed: int, model, noise: float, max_steps: int, gamma: float) -> ExpertData:
    """One shard in its own environment (a worker's task): `kind` "independent" or "rollouts"
    (noise from `np.random.default_rng(seed)`)."""
    env = MatchSketchEnv(config)
    try:
        if kind == "independent":
            return independent(env, n, seed, bar=False)
        return rollouts(env, model, n, noise, max_steps, gamma, np.random.default_rng(seed), seed)
    finally:
        env.close()


def sharded(env: MatchSketchEnv, kind: str, n_steps: int, shards: int, seed: int, pool: Pool, model=None, **kw) -> ExpertData:
    """`n_steps` states in `shards` pieces (shard s: n_steps // shards states, one more for the
    first n_steps % shards, seeded seed + s), run on `pool`, concatenated in shard order."""
    sizes = [n_steps // shards + (1 if s < n_steps % shards else 0) for s in range(shards)]
    shared = pool.share(model) if model is not None else None
    noise, max_steps, gamma = kw.get("noise", 0.0), kw.get("max_episode_steps", 1), kw.get("gamma", 0.99)
    args = [(env.config, kind, k, seed + s, shared, noise, max_steps, gamma) for s, k in enumerate(sizes) if k > 0]
    parts: dict[int, ExpertData] = {}
    for j, res in pool.run(shard_task, args):
        if isinstance(res, TaskFailure):
            raise DistributedError(f"expert data shard {j} (seed {args[j][3]}) failed: {res.reason}")
        parts[j] = res
    out = None
    for j in range(len(args)):
        out = concat(out, parts[j])
    assert out is not None
    return out


def collect_independent(env: MatchSketchEnv, n_steps: int, shards: int, seed: int, pool: Pool | None = None) -> ExpertData:
    """Independent states (see `sketch2pose.training.warm_start`): one shard is `env`'s own
    stream seeded `seed`; more are collected by `sharded` (the same data whatever `pool`)."""
    if shards == 1:
        return independent(env, n_steps, seed)
    return sharded(env, "independent", n_steps, shards, seed, pool or Pool())
