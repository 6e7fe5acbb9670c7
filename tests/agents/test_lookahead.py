import numpy as np
import pytest

from sketch2pose.agents.lookahead import Lookahead, actor_for, lookahead_actor, policy_std, random_search_actor
from sketch2pose.agents.models import DEFAULT_MODEL, load_agent
from sketch2pose.agents.rollout import model_actor, run_episode
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.errors import Sketch2PoseError

BENCH = {"sources": ["seen"], "goal_mode": "sampled", "start_translation_frac": [0.3, 0.3], "start_rotation_deg": [30, 30]}


@pytest.fixture(scope="module")
def shipped():
    saved = load_agent(DEFAULT_MODEL)
    model, cfg = saved.model, saved.config["env"]
    return model, {**cfg, **BENCH, "max_steps": 12}


def test_one_candidate_is_the_plain_policy(shipped):
    model, cfg = shipped
    env = MatchSketchEnv(cfg)
    obs, _ = env.reset(seed=5)
    start = np.ones((1,), bool)
    a, _ = lookahead_actor(model, env, 1, np.random.default_rng(0))(obs, None, start)
    b, _ = model_actor(model)(obs, None, start)
    env.close()
    assert np.allclose(a, np.clip(b, -1, 1))


def test_the_chosen_candidate_draws_no_farther_than_the_mean_action(shipped):
    model, cfg = shipped
    env = MatchSketchEnv(cfg)
    obs, _ = env.reset(seed=6)
    start = np.ones((1,), bool)
    mean, _ = model_actor(model)(obs, None, start)
    chosen, _ = lookahead_actor(model, env, 8, np.random.default_rng(0))(obs, None, start)
    assert env.preview(chosen) <= env.preview(np.clip(mean, -1, 1)) + 1e-12
    assert policy_std(model).shape == (6,) and (policy_std(model) > 0).all()
    env.close()


def test_lookahead_episodes_are_reproducible_under_a_seed(shipped):
    model, cfg = shipped
    env = MatchSketchEnv(cfg)
    agent = Lookahead(model, 4)
    a = run_episode(env, actor_for(agent, env, 11), 11)
    b = run_episode(env, actor_for(agent, env, 11), 11)
    env.close()
    assert a == b
    # Each step drew its 4 candidates (3 samples and the mean previewed) and the step itself.
    assert a.drawings == 1 + a.steps * 5


def test_lookahead_refuses_what_it_cannot_sample(shipped):
    model, cfg = shipped
    env = MatchSketchEnv(cfg)
    with pytest.raises(Sketch2PoseError, match=">= 1"):
        lookahead_actor(model, env, 0, np.random.default_rng(0))
    env.close()
    from stable_baselines3 import DQN

    denv = MatchSketchEnv(sources=("plate_peg",), action_type="discrete")
    with pytest.raises(Sketch2PoseError, match="continuous Gaussian policy"):
        lookahead_actor(DQN("MultiInputPolicy", denv, buffer_size=100), denv, 4, np.random.default_rng(0))
    denv.close()


def test_random_search_takes_its_best_candidate():
    env = MatchSketchEnv(sources=("plate_peg",))
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    chosen, _ = random_search_actor(env, 6, np.random.default_rng(0))(None, None, None)
    cands = np.clip(0.3 * rng.standard_normal((6, 6)), -1.0, 1.0).astype(np.float32)
    assert np.allclose(chosen, cands[int(np.argmin([env.preview(c) for c in cands]))])
    env.close()
