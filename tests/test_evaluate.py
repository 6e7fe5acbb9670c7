import numpy as np
import pytest

from sketch2pose.distance import chamfer_distance
from sketch2pose.env import MatchSketchEnv
from sketch2pose.nuances import PERTURBATIONS, reference_goal
from sketch2pose.rollout import POSE_OK_DEG, POSE_OK_PLANE, EpisodeResult, pose_ok, summarise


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
