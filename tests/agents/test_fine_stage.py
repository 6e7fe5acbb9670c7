import numpy as np
import pytest

from sketch2pose.agents.fine_stage import FineStage, TwoStage, refine_episode, split_agent
from sketch2pose.agents.rollout import expert_actor, run_episode, summarise
from sketch2pose.drawing.perturb import PERTURBATIONS, redraw, reference_sketch
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.errors import Sketch2PoseError

VIEW = {
    "image_size": 64,
    "supersample": 2,
    "motion_range": 0.15,
    "action_frame": "camera",
    "max_translation_frac": 0.03,
    "max_rotation_deg": 4.0,
    "max_steps": 12,
}
COARSE = EnvConfig(sources=("seen",), goal_mode="sampled", max_steps=30)


def _coarse_episode(seed: int):
    """A coarse episode the expert ends at the stop test (a coarse agent's result)."""
    env = MatchSketchEnv(COARSE)
    result = run_episode(env, expert_actor(env), seed)
    assert result.success
    return env, result


def test_the_fine_view_keeps_the_experiment_and_takes_the_agents_view():
    cfg = FineStage(None, VIEW).config(COARSE)
    assert cfg.sources == COARSE.sources and cfg.goal_mode == COARSE.goal_mode
    assert cfg.motion_range == 0.15 and cfg.render_size == 128 and cfg.max_rotation_deg == 4.0
    assert cfg.view_jitter_frac == 0.0


def test_the_fine_stage_with_the_expert_lands_within_a_degree():
    env, coarse = _coarse_episode(3)
    fine_env = MatchSketchEnv(FineStage(None, VIEW).config(COARSE))
    # Start the fine stage from a pose 6 deg off: what a coarse agent leaves.
    T = env.T_current.copy()
    from scipy.spatial.transform import Rotation

    R = Rotation.from_rotvec(np.radians(6.0) * np.array([0.6, 0.0, 0.8])).as_matrix()
    c = T[:3, :3] @ env.task.moved.centre + T[:3, 3]
    T[:3, :3] = R @ T[:3, :3]
    T[:3, 3] = c - T[:3, :3] @ env.task.moved.centre
    env.T_current = T
    out = refine_episode(env, coarse, fine_env, expert_actor(fine_env), 3)
    env.close()
    fine_env.close()
    assert out.fine_success is True and out.fine_steps >= 1
    assert out.rotation_error_deg < 1.0 and out.translation_error_plane_frac < 0.01
    assert out.steps == coarse.steps + out.fine_steps and out.drawings > coarse.drawings
    assert out.success == coarse.success and out.distance == coarse.distance  # the coarse stop test's
    row = summarise([out, coarse])
    assert row["fine_runs"] == 1 and row["fine_stop_rate"] == 1.0


def test_the_fine_stage_keeps_its_closest_drawing():
    """An actor that only pushes the part away: the result keeps the fine stage's start."""
    env, coarse = _coarse_episode(4)
    fine_env = MatchSketchEnv(FineStage(None, VIEW).config(COARSE))
    _, start = fine_env.reset(
        seed=4,
        options={
            "task": env.task,
            "T_goal": env.T_goal,
            "T_start": env.T_current,
            "view_center": env.T_current[:3, :3] @ env.task.moved.centre + env.T_current[:3, 3],
        },
    )

    def away(obs, state, start_):
        return np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0], np.float32), state

    out = refine_episode(env, coarse, fine_env, away, 4)
    env.close()
    fine_env.close()
    assert out.fine_success is False and 1 <= out.fine_steps <= VIEW["max_steps"]
    assert out.rotation_error_deg == pytest.approx(start["rotation_error_deg"])
    assert out.translation_error_plane_frac == pytest.approx(start["translation_error_plane_frac"])


def test_a_reference_drawing_is_read_once_and_redrawn_in_both_views():
    env = MatchSketchEnv(COARSE)
    env.reset(seed=8)
    cam = env._entry.scene.camera
    sketch = reference_sketch(env.task, env.T_goal, cam, PERTURBATIONS["clean"], np.random.default_rng(0))
    fine_env = MatchSketchEnv(FineStage(None, VIEW).config(COARSE))
    c = env.T_goal[:3, :3] @ env.task.moved.centre + env.T_goal[:3, 3]
    fine_env.reset(seed=8, options={"task": env.task, "T_goal": env.T_goal, "view_center": c})
    fine_cam = fine_env._entry.scene.camera
    coarse_lines, fine_lines = redraw(sketch, cam), redraw(sketch, fine_cam)
    assert coarse_lines.shape == (64, 64) and fine_lines.shape == (128, 128)
    # The redrawn goal lies on the fine view's own drawing of the goal (within 2 px at 128 px).
    import cv2

    direct = fine_env._goal.lines
    dt = cv2.distanceTransform((~direct).astype(np.uint8), cv2.DIST_L2, 3)
    assert np.median(dt[fine_lines]) <= 2.0
    env.close()
    fine_env.close()


def test_split_agent_and_a_missing_fine_config(tmp_path):
    assert split_agent("m") == ("m", None)
    stage = FineStage(None, VIEW)
    assert split_agent(TwoStage("m", stage)) == ("m", stage)
    (tmp_path / "model.zip").write_bytes(b"")
    with pytest.raises(Sketch2PoseError, match="config.yaml"):
        FineStage.load(tmp_path / "model.zip")


def test_the_shipped_fine_stage_reads_the_last_degrees():
    """The shipped fine agent from poses 6 deg / 2 % off the goal (where the coarse stop test
    fires): the median error falls under 3 deg on seeded episodes."""
    from scipy.spatial.transform import Rotation

    from sketch2pose.agents.lookahead import actor_for
    from sketch2pose.agents.models import FINE_MODEL

    stage = FineStage.load(FINE_MODEL)
    fine_env = MatchSketchEnv(stage.config(COARSE))
    errors = []
    for seed in range(6):
        env, coarse = _coarse_episode(20 + seed)
        rng = np.random.default_rng(seed)
        axis = rng.normal(size=3)
        T, c0 = env.T_current.copy(), env.task.moved.centre
        c = T[:3, :3] @ c0 + T[:3, 3] + 0.02 * env.task.moved.size * np.asarray(env._entry.scene.camera.screen_right)
        T[:3, :3] = Rotation.from_rotvec(np.radians(6.0) * axis / np.linalg.norm(axis)).as_matrix() @ T[:3, :3]
        T[:3, 3] = c - T[:3, :3] @ c0
        env.T_current = T
        out = refine_episode(env, coarse, fine_env, actor_for(stage.agent, fine_env, seed), seed)
        errors.append(out.rotation_error_deg)
        env.close()
    fine_env.close()
    assert np.median(errors) < 3.0, errors


def test_evaluate_runs_both_stages_and_records_the_fine_model(tmp_path):
    import json

    from sketch2pose.agents.models import DEFAULT_MODEL, FINE_MODEL
    from sketch2pose.experiments.evaluate import evaluate

    fine = FINE_MODEL
    res = evaluate(DEFAULT_MODEL, tmp_path, experiments=("sec45",), n=3, fine_model=fine)
    row = res["sec45"]["seen, new goals"]
    assert res["fine"]["model"] == "assets/models/ppo_lstm_fine/model.zip" and len(res["fine"]["model_sha256"]) == 64
    # The fine stage ran on every episode whose stop test fired, and only there.
    assert row["fine_runs"] == round(row["success_rate"] * 3)
    assert "fine stage" in (tmp_path / "evaluation.md").read_text()
    # The same coarse model without the fine stage is another evaluation: nothing is kept.
    assert "sec45" not in evaluate(DEFAULT_MODEL, tmp_path, experiments=(), n=3)
    assert json.loads((tmp_path / "evaluation.json").read_text())["fine"] is None


def test_a_missing_fine_model_is_a_message(tmp_path):
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "sketch2pose.cli", "evaluate", "--fine", str(tmp_path / "none.zip"), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--fine" in r.stderr and "Traceback" not in r.stderr
