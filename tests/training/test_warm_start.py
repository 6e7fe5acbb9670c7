import numpy as np
import pytest
import torch

from sketch2pose.errors import Sketch2PoseError
from sketch2pose.training.warm_start import BCConfig, action_loss


def test_action_losses_follow_their_formulas():
    rng = np.random.default_rng(0)
    a, e = (torch.as_tensor(rng.normal(size=(5, 6))) for _ in range(2))
    mse = ((a - e) ** 2).mean()
    rel = (((a - e) ** 2).sum(1) / ((e**2).sum(1) + 0.2**2)).mean()
    assert torch.isclose(action_loss(a, e, "mse"), mse)
    assert torch.isclose(action_loss(a, e, "relative", eps=0.2), rel)


def test_relative_loss_weighs_small_steps_as_much_as_large_ones():
    e = torch.tensor([[0.05, 0, 0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0]])
    a = e * 1.5  # both off by half their step
    per = [action_loss(a[i : i + 1], e[i : i + 1], "relative", eps=1e-3).item() for i in range(2)]
    assert per[0] == pytest.approx(per[1], rel=1e-3)
    mse = [action_loss(a[i : i + 1], e[i : i + 1], "mse").item() for i in range(2)]
    assert mse[0] < mse[1] / 100


def test_bad_warm_start_settings_are_explained():
    with pytest.raises(Sketch2PoseError, match="valid choices"):
        BCConfig(loss="huber")
    with pytest.raises(Sketch2PoseError, match="valid settings"):
        BCConfig.from_dict({"epoch": 3})
    with pytest.raises(Sketch2PoseError, match="relative_eps"):
        BCConfig(relative_eps=0.0)


def test_independent_states_are_fresh_resets_labelled_by_the_expert_and_seeded():
    from sketch2pose.envs.match_sketch import MatchSketchEnv
    from sketch2pose.training.expert_data import collect_independent

    cfg = {"sources": ["plate_peg", "hinge"], "goal_mode": "sampled"}
    env = MatchSketchEnv(cfg)
    data = collect_independent(env, 6, shards=1, seed=3)
    again = collect_independent(env, 6, shards=1, seed=3)
    assert np.array_equal(data.obs["current"], again.obs["current"]) and np.array_equal(data.actions, again.actions)
    assert data.starts.all() and np.isnan(data.returns).all()  # no trajectory, no return
    # each state is a new reset: its expert action is the one the environment gives at that reset
    env.reset(seed=3)
    assert np.allclose(env.expert_action(), data.actions[0])
    assert len({a.tobytes() for a in data.actions}) == 6
    env.close()


def test_independent_rounds_must_fit_the_rounds():
    with pytest.raises(Sketch2PoseError, match="independent_rounds"):
        BCConfig(rounds=2, independent_rounds=3)
    with pytest.raises(Sketch2PoseError, match="workers"):
        BCConfig(workers=0)
    with pytest.raises(Sketch2PoseError, match="rollout_shards"):
        BCConfig(rollout_shards=0)
    # A config from before `shards` keeps its data: its workers were its shards.
    assert BCConfig.from_dict({"workers": 2}).shards == 2 and BCConfig.from_dict({"workers": 2, "shards": 4}).shards == 4


def test_cloning_sees_the_observations_as_the_acting_policy_does():
    """The loss's forward pass must give the action `predict` gives on the same stored states."""
    from sb3_contrib import RecurrentPPO

    from sketch2pose.agents.policies import SiameseCnn
    from sketch2pose.envs.match_sketch import MatchSketchEnv
    from sketch2pose.training.expert_data import collect_independent
    from sketch2pose.training.warm_start import _mean_and_value, batch_obs

    env = MatchSketchEnv({"sources": ["plate_peg"]})
    kwargs = {
        "features_extractor_class": SiameseCnn,
        "features_extractor_kwargs": {"width": 8, "features_dim": 32},
        "lstm_hidden_size": 16,
    }
    model = RecurrentPPO("MultiInputLstmPolicy", env, policy_kwargs=kwargs, n_steps=16, batch_size=16, seed=0, device="cpu")
    data = collect_independent(env, 4, shards=1, seed=0)
    idx = np.arange(4)
    with torch.no_grad():
        mean, _ = _mean_and_value(model.policy, batch_obs(data.obs, idx), torch.ones(4), 4)
    acted = [
        model.predict({k: v[i] for k, v in data.obs.items()}, episode_start=np.ones(1, bool), deterministic=True)[0] for i in idx
    ]
    env.close()
    assert np.allclose(np.clip(mean.numpy(), -1, 1), np.stack(acted), atol=1e-5)


@pytest.mark.parametrize("expert_first", [True, False])
def test_the_first_round_follows_the_expert_or_the_policy(tmp_path, expert_first):
    """Round 0's second state is where the expert's action (no noise) leads, or, with
    expert_first false, where the policy's leads (an untrained policy's differs)."""
    from sb3_contrib import RecurrentPPO

    from sketch2pose.agents.policies import SiameseCnn
    from sketch2pose.envs.match_sketch import MatchSketchEnv
    from sketch2pose.training.warm_start import BCConfig, warm_start

    env = MatchSketchEnv({"sources": ["plate_peg"], "max_steps": 60})
    kwargs = {
        "features_extractor_class": SiameseCnn,
        "features_extractor_kwargs": {"width": 8, "features_dim": 32},
        "lstm_hidden_size": 16,
    }
    model = RecurrentPPO("MultiInputLstmPolicy", env, policy_kwargs=kwargs, n_steps=16, batch_size=16, seed=0, device="cpu")
    cfg = BCConfig(steps_per_round=4, rounds=1, epochs=1, batch_size=4, chunk=2, noise=0.0, expert_first=expert_first)
    warm_start(model, env, cfg, seed=5, folder=tmp_path)
    with np.load(tmp_path / "round_0_data.npz") as z:
        second = z["obs_current"][1]
    env.reset(seed=5)
    after_expert, *_ = env.step(np.asarray(env.expert_action(), np.float32))
    env.close()
    assert np.array_equal(second, after_expert["current"]) == expert_first
