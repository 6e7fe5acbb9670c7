from pathlib import Path

import numpy as np
import pytest

from sketch2pose.agents.rollout import POSE_OK_DEG, POSE_OK_PLANE, EpisodeResult, pose_ok, summarise
from sketch2pose.drawing.distance import chamfer_distance
from sketch2pose.drawing.perturb import PERTURBATIONS, reference_goal
from sketch2pose.envs.match_sketch import MatchSketchEnv


def _result(success: bool, rot: float, plane: float, steps: int = 10) -> EpisodeResult:
    return EpisodeResult("t", success, steps, 0.1, rot, plane, 0.0, 1.0)


def test_pose_ok_is_the_true_error_whatever_the_stop_test_said():
    assert pose_ok(_result(False, POSE_OK_DEG - 0.1, POSE_OK_PLANE - 0.01))
    assert not pose_ok(_result(True, POSE_OK_DEG + 0.1, 0.0))
    assert not pose_ok(_result(True, 0.0, POSE_OK_PLANE + 0.01))
    s = summarise([_result(True, 1.0, 0.01, 4), _result(False, 2.0, 0.02, 60), _result(False, 40.0, 0.3, 60)])
    assert s["success_rate"] == pytest.approx(1 / 3) and s["pose_ok_rate"] == pytest.approx(2 / 3)
    assert s["mean_steps_success"] == 4 and s["median_rotation_error_deg"] == 2.0


@pytest.mark.parametrize("name", ["clean", "width x3", "salt 1%"])
def test_reference_goal_reads_the_drawing_as_the_solver_does(name):
    env = MatchSketchEnv(sources=("seen",), image_size=64)
    env.reset(seed=1)
    cam = env._entry.scene.camera
    goal = reference_goal(env.task, env.T_goal, cam, PERTURBATIONS[name], np.random.default_rng(0))
    own = env._goal.lines
    env.close()
    assert goal.shape == own.shape and goal.any()
    # Read through the sketch loader, a thick or salted drawing lands near our own 64 px drawing
    # of the goal (the loader keeps centre lines and drops specks); raw, they lie 0.27-0.29 px off.
    assert chamfer_distance(goal, own) < 0.2


def test_fig8_sweep_configs_differ_only_in_the_number_of_goals():
    from sketch2pose.experiments.evaluate import SWEEP_GOALS
    from sketch2pose.training.config import TrainConfig

    cfgs = {k: TrainConfig.load(f"fig8_goals_{k}") for k in SWEEP_GOALS}
    pools = {k: c.env.get("goal_pool") for k, c in cfgs.items()}
    assert pools == {"1": 1, "4": 4, "16": 16, "all": None}
    strip = [({**c.to_dict(), "name": "", "env": {**c.env, "goal_pool": 0}}) for c in cfgs.values()]
    assert all(s == strip[0] for s in strip)


def test_fig8_sweep_evaluates_the_runs_it_finds(tmp_path):
    from dataclasses import replace

    from sketch2pose.agents.models import DEFAULT_MODEL
    from sketch2pose.experiments.evaluate import Run, fig8_sweep
    from sketch2pose.training.config import TrainConfig
    from sketch2pose.training.train import train

    cfg = TrainConfig.load("fig8_goals_4")
    hp = {**cfg.hyperparams, "n_steps": 32, "batch_size": 32, "n_epochs": 1}
    env = {**cfg.env, "sources": ["plate_peg"], "max_steps": 10}
    small = replace(cfg, total_timesteps=64, vec_env="dummy", hyperparams=hp, env=env, warm_start=None, eval_episodes=1)
    train(small, run=tmp_path / "runs" / "fig8_goals_4")
    rows = fig8_sweep(Run(None, DEFAULT_MODEL, tmp_path / "runs", 2, tmp_path, None))
    assert rows["4 goals; training goals"]["episodes"] == 2 and "success_rate" in rows["4 goals; new goals"]
    assert "missing" in rows["1 goal"] and (tmp_path / "fig8_sweep.png").is_file()


def test_the_shipped_agent_steps_toward_the_goal_from_far():
    from sketch2pose.agents.models import DEFAULT_MODEL, load_model
    from sketch2pose.experiments.protocol import env_config, step_errors

    model = load_model(DEFAULT_MODEL)
    cfg = env_config(DEFAULT_MODEL, sources=("seen",), start_translation_frac=(0.24, 0.24), start_rotation_deg=(24.0, 24.0))
    far = step_errors(model, cfg, 8)
    assert far["episodes"] == 8 and far["median_relative_error_all"] < 0.8


def test_sec45_splits_the_unseen_rate_by_step_task():
    from sketch2pose.agents.models import DEFAULT_MODEL, load_model
    from sketch2pose.envs.tasks import assembly_tasks
    from sketch2pose.experiments.evaluate import Run, sec45

    rows = sec45(Run(load_model(DEFAULT_MODEL), DEFAULT_MODEL, Path("runs"), 4, Path("out"), None))
    split = {k.removeprefix("unseen: "): v for k, v in rows.items() if k.startswith("unseen: ")}
    assert set(split) <= {t.key for t in assembly_tasks(["unseen"])} and split
    assert sum(v["episodes"] for v in split.values()) == rows["unseen, assembled goals"]["episodes"] == 4
    rate = sum(v["success_rate"] * v["episodes"] for v in split.values()) / 4
    assert rate == pytest.approx(rows["unseen, assembled goals"]["success_rate"])


def test_another_model_keeps_only_the_model_free_results(tmp_path):
    import json

    from sketch2pose.agents.models import DEFAULT_MODEL
    from sketch2pose.experiments.evaluate import evaluate

    sweep = {"1 goal; new goals": summarise([_result(True, 3.0, 0.01), _result(False, 20.0, 0.1), _result(True, 4.0, 0.02)])}
    old = {"model": "other.zip", "model_sha256": "0" * 64, "episodes_per_setting": 3, "fig8_sweep": sweep, "sec45": {}}
    (tmp_path / "evaluation.json").write_text(json.dumps(old))
    res = evaluate(DEFAULT_MODEL, tmp_path, experiments=(), n=3)
    assert res["fig8_sweep"] == sweep and "sec45" not in res
    assert evaluate(DEFAULT_MODEL, tmp_path, experiments=(), n=4).get("fig8_sweep") is None


def test_gaps_are_as_wide_as_named():
    from sketch2pose.drawing.perturb import erase_squares

    lines = np.ones((9, 9), bool)
    for gap in (1, 2, 3):
        out = erase_squares(lines, np.array([4]), np.array([4]), gap)
        assert (~out).sum() == gap * gap
    corner = erase_squares(lines, np.array([0]), np.array([0]), 2)
    assert (~corner).sum() == 1  # clipped at the border


def test_the_shipped_agents_budget_counts_both_stages():
    from sketch2pose.agents.models import DEFAULT_MODEL
    from sketch2pose.experiments.evaluate import training_budget

    b = training_budget(DEFAULT_MODEL)
    # stage 1: 2 rounds of 50k states and 10k PPO steps; stage 2: 6 DAgger rounds of 20k, no PPO
    assert b["train_timesteps"] == 10_000 and b["train_expert_states"] == 220_000
    assert len(b["train_stages"]) == 2 and b["train_wall_seconds"] > 3600


def test_episodes_on_ray_are_those_of_one_process(tmp_path, ray_cluster):
    """The tables of `evaluate --workers 2` are bit-identical to one process's (seeds per episode)."""
    import json

    from sketch2pose.cli import main

    args = ["evaluate", "--only", "fig8", "--episodes", "2", "--freecad", str(tmp_path / "none")]
    assert main([*args, "--out", str(tmp_path / "one")]) == 0
    assert main([*args, "--out", str(tmp_path / "ray"), "--workers", "2"]) == 0
    one, ray = (json.loads((tmp_path / d / "evaluation.json").read_text())["fig8"] for d in ("one", "ray"))
    assert one == ray and len(one) == 4
