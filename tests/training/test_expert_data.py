import numpy as np

from sketch2pose.distributed import Pool
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.training.expert_data import collect_independent, independent, sharded


def _same(a, b) -> bool:
    return (
        all(np.array_equal(a.obs[k], b.obs[k]) for k in a.obs)
        and np.array_equal(a.actions, b.actions)
        and np.array_equal(a.starts, b.starts)
        and np.array_equal(a.returns, b.returns, equal_nan=True)
    )


def test_the_shards_fix_the_data_whatever_the_workers(ray_cluster):
    """The same seed gives the same dataset in this process and on two Ray workers, independent
    states and policy rollouts alike; shard s is its own environment's stream from seed + s."""
    from sb3_contrib import RecurrentPPO

    from sketch2pose.agents.policies import SiameseCnn

    env = MatchSketchEnv({"sources": ["plate_peg", "hinge"], "goal_mode": "sampled"})
    kwargs = {"features_extractor_class": SiameseCnn, "features_extractor_kwargs": {"width": 8, "features_dim": 32}}
    model = RecurrentPPO("MultiInputLstmPolicy", env, policy_kwargs={**kwargs, "lstm_hidden_size": 16}, n_steps=16, seed=0)
    kw = {"noise": 0.3, "max_episode_steps": 4, "gamma": 0.99}
    one = (collect_independent(env, 7, 3, seed=11), sharded(env, "rollouts", 9, 3, 21, Pool(), model, **kw))
    with Pool(workers=2) as pool:
        two = (collect_independent(env, 7, 3, seed=11, pool=pool), sharded(env, "rollouts", 9, 3, 21, pool, model, **kw))
    assert _same(one[0], two[0]) and _same(one[1], two[1])
    assert len(one[0].actions) == 7 and one[0].starts.all() and len(one[1].actions) == 9
    assert one[1].starts[[0, 3, 6]].all() and np.isfinite(one[1].returns).all()  # each shard starts an episode
    fresh = MatchSketchEnv(env.config)
    np.testing.assert_array_equal(independent(fresh, 2, 12).actions, one[0].actions[3:5])  # shard 1: seed + 1
    fresh.close()
    env.close()
