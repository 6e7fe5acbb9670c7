import itertools

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.errors import Sketch2PoseError

ENV_IDS = ["sketch2pose/MatchSketch-v0", "sketch2pose/MatchSketchDiscrete-v0"]


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_checkers_pass(env_id):
    env = gym.make(env_id, config={"sources": ["plate_peg", "hinge"]})
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    env.close()


@pytest.mark.parametrize("sources", [("seen",), ("procedural",)])
def test_seeded_determinism(sources):
    def rollout(seed):
        env = MatchSketchEnv(sources=sources, procedural_pool=20)
        obs, info = env.reset(seed=seed)
        env.action_space.seed(seed)
        frames, rewards = [obs["current"].copy()], []
        for _ in range(5):
            obs, r, term, trunc, info = env.step(env.action_space.sample())
            frames.append(obs["current"].copy())
            rewards.append(r)
            if term or trunc:
                break
        env.close()
        return info["task"], np.stack(frames), rewards

    a, b, c = rollout(3), rollout(3), rollout(4)
    assert a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2] == b[2]
    assert not (a[0] == c[0] and np.array_equal(a[1], c[1]))


def test_observation_layout():
    env = MatchSketchEnv(sources=("plate_peg",), diff=True)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"goal", "current", "diff"}
    for v in obs.values():
        assert v.shape == (2, 64, 64) and v.dtype == np.uint8
        assert set(np.unique(v)) <= {0, 255}
    # The moved part's lines (channel 1) are a subset of all lines (channel 0).
    assert not (obs["current"][1] & ~obs["current"][0]).any()
    assert obs["current"][1].any()
    env.close()


def test_224_px_works():
    env = MatchSketchEnv(sources=("plate_peg",), image_size=224)
    obs, _ = env.reset(seed=0)
    assert obs["goal"].shape == (2, 224, 224)
    env.step(env.expert_action())
    env.close()


def test_move_toward_goal_earns_positive_reward():
    env = MatchSketchEnv(sources=("hinge",), start_translation_frac=(0.3, 0.3), start_rotation_deg=(0.0, 0.0))
    env.reset(seed=1)
    toward = env.expert_action()
    _, r_toward, _, _, info = env.step(toward)
    assert info["reward_improvement"] > 0 and r_toward > 0
    for key in ("reward_improvement", "reward_time", "reward_terminal"):
        assert key in info
    env.reset(seed=1)
    _, r_away, _, _, info_away = env.step(-toward)
    assert info_away["reward_improvement"] < 0 and r_away < r_toward


def test_expert_reaches_success_and_true_errors_vanish():
    env = MatchSketchEnv(sources=("seen",), start_translation_frac=(0.3, 0.3), start_rotation_deg=(30, 30))
    for seed in range(5):
        env.reset(seed=seed)
        for _ in range(20):
            _, _, term, trunc, info = env.step(env.expert_action())
            if term or trunc:
                break
        assert info["success"] and info["reward_terminal"] == env.config.success_bonus
        assert info["rotation_error_deg"] < 10 and info["translation_error_plane_frac"] < 0.05
    env.close()


def test_leaving_the_view_fails():
    env = MatchSketchEnv(sources=("plate_peg",), max_translation_frac=2.0)
    env.reset(seed=0)
    for _ in range(10):
        _, _, term, _, info = env.step(np.array([1, 0, 0, 0, 0, 0], np.float32))
        if term:
            break
    assert info["left_view"] and not info["success"] and info["reward_terminal"] == -env.config.fail_penalty


def test_truncation_at_max_steps():
    env = MatchSketchEnv(sources=("plate_peg",), max_steps=3)
    env.reset(seed=0)
    out = [env.step(np.zeros(6, np.float32)) for _ in range(3)]
    assert out[-1][3] and not out[-1][2]


def test_bad_settings_are_explained():
    with pytest.raises(Sketch2PoseError, match="valid settings"):
        MatchSketchEnv(colour="red")
    with pytest.raises(Sketch2PoseError, match="valid choices"):
        EnvConfig(distance="l2")
    with pytest.raises(Exception, match="task source"):
        MatchSketchEnv(sources=("no_such_assembly",))
    env = MatchSketchEnv(sources=("plate_peg",))
    with pytest.raises(Sketch2PoseError, match="blank"):
        env.reset(seed=0, options={"goal_sketch": np.zeros((64, 64), bool)})
    with pytest.raises(Sketch2PoseError, match="64x64"):
        env.reset(seed=0, options={"goal_sketch": np.ones((32, 32), bool)})


def test_thesis_distance_option():
    env = MatchSketchEnv(sources=("plate_peg",), distance="thesis")
    _, info = env.reset(seed=0)
    assert info["distance"] > 0
    env.close()


@pytest.mark.parametrize("weight", [0.0, 1.0])
def test_procedural_weight_sets_the_share_of_procedural_episodes(weight):
    env = MatchSketchEnv(EnvConfig(sources=("seen", "procedural"), procedural_weight=weight, max_steps=5))
    keys = [env.reset(seed=s)[1]["task"] for s in range(6)]
    env.close()
    procedural = [k.startswith("procedural") for k in keys]
    assert all(procedural) if weight == 1.0 else not any(procedural)


def test_task_repeats_keep_the_task_and_draw_new_goals_and_starts():
    env = MatchSketchEnv(EnvConfig(sources=("procedural",), procedural_pool=1000, goal_mode="sampled", task_repeats=3))
    resets = [env.reset(seed=5 if i == 0 else None) for i in range(6)]
    keys = [info["task"] for _, info in resets]
    assert keys[0] == keys[1] == keys[2] and keys[3] == keys[4] == keys[5] and keys[0] != keys[3]
    goals = {obs["goal"].tobytes() for obs, _ in resets[:3]}
    assert len(goals) == 3
    # a seeded reset draws a new task: the same seed gives the same episode
    again = env.reset(seed=5)
    assert again[1]["task"] == keys[0] and np.array_equal(again[0]["current"], resets[0][0]["current"])
    env.close()
    with pytest.raises(Sketch2PoseError, match="task_repeats"):
        EnvConfig(task_repeats=0)


def test_procedural_mates_choose_how_pairs_meet_and_keep_the_default_pool():
    spec = {"sources": ["procedural"], "procedural_pool": 50, "procedural_mates": ["slot", "under"]}
    env = MatchSketchEnv(EnvConfig.from_dict(spec))
    keys = {env.reset(seed=s)[1]["task"] for s in range(4)}
    env.close()
    assert all(k.startswith("procedural/slot+under/0/") for k in keys)
    default = MatchSketchEnv(EnvConfig(sources=("procedural",), procedural_pool=50))
    assert default.reset(seed=0)[1]["task"].startswith("procedural/0/")  # the keys (and pairs) of before
    default.close()
    with pytest.raises(Sketch2PoseError, match="valid choices.*slot"):
        EnvConfig(procedural_mates=("dovetail",))
    with pytest.raises(Sketch2PoseError, match="procedural_mates is empty"):
        EnvConfig(procedural_mates=())


def test_procedural_weight_out_of_range_is_refused():
    with pytest.raises(Sketch2PoseError, match="procedural_weight"):
        EnvConfig(procedural_weight=1.5)


def test_world_frame_without_depth_action_never_moves_along_view_dir():
    env = MatchSketchEnv(EnvConfig(sources=("plate_peg",), action_frame="world", max_steps=5))
    env.reset(seed=0)
    v = np.asarray(env._entry.scene.camera.view_dir)
    c0 = env.T_current[:3, :3] @ env.task.moved.centre + env.T_current[:3, 3]
    env.step(np.array([0.5, -0.3, 0.8, 0, 0, 0], np.float32))
    c1 = env.T_current[:3, :3] @ env.task.moved.centre + env.T_current[:3, 3]
    env.close()
    assert abs((c1 - c0) @ v) < 1e-6 * np.linalg.norm(c1 - c0)  # float32 actions


def test_reference_goals_are_seeded_and_close_to_the_direct_drawing():
    from sketch2pose.drawing.distance import chamfer_distance

    def goal(weight, seed):
        env = MatchSketchEnv(sources=("seen",), reference_goal_weight=weight)
        env.reset(seed=seed)
        lines = env._goal.lines.copy()
        env.close()
        return lines

    a, b, direct = goal(1.0, 5), goal(1.0, 5), goal(0.0, 5)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, direct) and chamfer_distance(a, direct) < 0.5
    with pytest.raises(Sketch2PoseError, match="reference_goal_weight"):
        EnvConfig(reference_goal_weight=1.5)


def test_goal_pool_fixes_the_goals_of_each_task():
    def goals(pool, seeds):
        env = MatchSketchEnv(sources=("plate_peg",), goal_mode="sampled", goal_pool=pool)
        out = []
        for s in seeds:
            env.reset(seed=s)
            out.append(tuple(np.round(env.T_goal, 9).ravel()))
        assembled = env.task.T_goal
        env.close()
        return out, assembled

    three, assembled = goals(3, range(12))
    assert len(set(three)) == 3
    assert tuple(np.round(assembled, 9).ravel()) in three  # goal 0 is the assembled pose
    other_seeds, _ = goals(3, range(100, 112))
    assert set(other_seeds) <= set(three)  # the same fixed goals in every run
    one, _ = goals(1, range(4))
    assert set(one) == {tuple(np.round(assembled, 9).ravel())}
    free, _ = goals(None, range(6))
    assert len(set(free)) == 6
    with pytest.raises(Sketch2PoseError, match="goal_pool"):
        EnvConfig(goal_pool=0)


def test_supersampled_observations_place_lines_within_a_pixel():
    from sketch2pose.envs.observation import observe

    def centroid(row: int) -> float:
        mask = np.zeros((64, 64), bool)
        mask[row, 8:56] = True
        obs = observe(mask, 4).astype(float)
        return float((obs.sum(1) * np.arange(16)).sum() / obs.sum())

    rows = [centroid(r) for r in range(28, 33)]
    assert all(b > a for a, b in itertools.pairwise(rows))  # one render pixel = a quarter observation pixel
    assert rows[-1] - rows[0] == pytest.approx(1.0, abs=0.1)
    assert observe(np.eye(8, dtype=bool), 1).max() == 255


def test_supersampled_env_passes_the_checkers_and_wants_full_size_sketches():
    env = MatchSketchEnv(sources=("plate_peg",), supersample=2)
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=True)
    obs, _ = env.reset(seed=0)
    assert obs["goal"].shape == (2, 64, 64) and len(np.unique(obs["current"])) > 2
    with pytest.raises(Sketch2PoseError, match="128x128"):
        env.reset(seed=0, options={"goal_sketch": np.ones((64, 64), bool)})
    env.close()
    for bad in (0, 2.5):
        with pytest.raises(Sketch2PoseError, match="supersample"):
            EnvConfig(supersample=bad)


def test_preview_scores_a_move_without_taking_it():
    env = MatchSketchEnv(sources=("plate_peg",))
    env.reset(seed=2)
    T0, obs0 = env.T_current.copy(), env._get_obs()
    a = env.expert_action()
    d = env.preview(a)
    env.preview(-a)
    # Nothing moved, no step counted; only the drawings' count grew.
    assert np.array_equal(env.T_current, T0) and env._steps == 0
    assert all(np.array_equal(obs0[k], v) for k, v in env._get_obs().items())
    obs, _, _, _, info = env.step(a)
    assert info["distance"] == pytest.approx(d, abs=1e-9) and info["drawings"] == 4
    # The same step without the previews gives the same drawing.
    again = MatchSketchEnv(sources=("plate_peg",))
    again.reset(seed=2)
    obs2, *_ = again.step(a)
    assert all(np.array_equal(obs[k], obs2[k]) for k in obs)
    env.close()
    again.close()
