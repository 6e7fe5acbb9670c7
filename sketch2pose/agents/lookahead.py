"""Policy-guided lookahead: at each step, K actions drawn from the policy's own Gaussian (its mean
among them) are each drawn in the simulator and the one whose drawing comes closest to the goal
sketch is taken.

Why: the policy's mean action brings a part near its goal in a few steps, then stalls where the
drawing distance stays a little above the stop threshold (the failures of the shipped agent end
at 0.3-1.1 px against 0.25, most of them still after 200 steps). The drawing distance is what
the solver can compute without ground truth (it is the reward), so scoring the policy's own
proposals by it uses no information the agent lacks at solve time; it costs K drawings per step
instead of one (64 px drawings, ~2 ms).
With K = 1 the actor is the plain deterministic policy.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sketch2pose.agents.rollout import model_actor
from sketch2pose.errors import Sketch2PoseError


def policy_std(model: object) -> np.ndarray:
    """(action_dim,) the standard deviation of a continuous SB3 policy's Gaussian [action units]."""
    log_std = getattr(model.policy, "log_std", None)
    if log_std is None:
        raise Sketch2PoseError(
            f"lookahead needs a continuous Gaussian policy (PPO or RecurrentPPO with a Box action); "
            f"got {type(model).__name__} with {model.action_space}"
        )
    return np.exp(log_std.detach().cpu().numpy()).astype(np.float32)


def lookahead_actor(model: object, env, k: int, rng: np.random.Generator, std: np.ndarray | None = None) -> Callable:
    """act(obs, state, start) -> (action, state) that tries k actions before taking one.

    Candidates: the policy's mean action a and k - 1 samples a + std * N(0, 1) (std: the policy's
    own, `policy_std`, unless given), clipped to [-1, 1]; each is scored by `env.preview` (the
    drawing distance after it, nothing changed) and the smallest wins, ties to the mean. The LSTM
    state does not depend on the action taken, so it is carried as for the plain policy. `rng`
    alone supplies the samples (seed it per episode for reproducible episodes).
    """
    if k < 1:
        raise Sketch2PoseError(f"lookahead k must be >= 1 (1 = the plain policy), got {k}")
    sigma = policy_std(model) if std is None else np.asarray(std, np.float32)
    mean_action = model_actor(model)

    def act(obs, state, start):
        a, state = mean_action(obs, state, start)
        a = np.clip(np.asarray(a, np.float32), -1.0, 1.0)
        if k == 1:
            return a, state
        noise = rng.standard_normal((k - 1, a.shape[-1])).astype(np.float32)
        cands = np.concatenate([a[None], np.clip(a + sigma * noise, -1.0, 1.0)])
        scores = [env.preview(c) for c in cands]
        return cands[int(np.argmin(scores))], state

    return act


@dataclass(frozen=True)
class Lookahead:
    """A trained continuous policy that tries `k` of its own actions per step (`lookahead_actor`).

    Attributes:
        model: an SB3 / sb3-contrib model with a Gaussian policy.
        k: candidates per step (1: the plain policy).
    """

    model: object
    k: int


def actor_for(agent: object, env, seed: int) -> Callable:
    """The act() of one episode: a `Lookahead`'s (its samples seeded by `seed`) or a plain model's
    deterministic policy."""
    if isinstance(agent, Lookahead):
        return lookahead_actor(agent.model, env, agent.k, np.random.default_rng([seed, agent.k]))
    return model_actor(agent)


def random_search_actor(env, k: int, rng: np.random.Generator, std: float = 0.3) -> Callable:
    """The control without a policy: each step tries k moves std * N(0, 1) [action units] and
    takes the one drawn closest to the goal (greedy search on the drawing distance). It spends
    the lookahead's drawings, so what the policy adds is the difference
    (`benchmarks/lookahead.py`)."""
    if k < 1:
        raise Sketch2PoseError(f"random search k must be >= 1, got {k}")
    dim = env.action_space.shape[0]

    def act(obs, state, start):
        cands = np.clip(std * rng.standard_normal((k, dim)), -1.0, 1.0).astype(np.float32)
        return cands[int(np.argmin([env.preview(c) for c in cands]))], state

    return act
