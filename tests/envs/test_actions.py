import numpy as np

from sketch2pose.envs.actions import (
    ActionScale,
    apply_action,
    discrete_to_continuous,
    expert_action,
    expert_discrete,
    nearest_symmetric_goal,
    pose_delta,
)
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_from_euler, rotation_error_deg
from sketch2pose.geometry.symmetry import Symmetry

CAM = CameraSpec()
SCALE = ActionScale(max_translation=2.0, max_rotation_deg=10.0)
CENTRE = np.array([1.0, 2.0, 3.0])


def test_unit_action_moves_one_step_along_camera_axes():
    T = pose_from_euler([5, 0, 0], [0, 0, 0])
    T2 = apply_action(T, CENTRE, np.array([1, 0, 0, 0, 0, 0]), CAM, SCALE)
    d = pose_delta(T, T2, CENTRE, CAM)
    np.testing.assert_allclose(d, [2.0, 0, 0, 0, 0, 0], atol=1e-12)
    T3 = apply_action(T, CENTRE, np.array([0, 0, 0, 0, 0, -1]), CAM, SCALE)
    d = pose_delta(T, T3, CENTRE, CAM)
    np.testing.assert_allclose(d, [0, 0, 0, 0, 0, -np.radians(10)], atol=1e-12)


def test_actions_are_clipped():
    T = np.eye(4)
    a = apply_action(T, CENTRE, np.array([5, 0, 0, 0, 0, 0]), CAM, SCALE)
    b = apply_action(T, CENTRE, np.array([1, 0, 0, 0, 0, 0]), CAM, SCALE)
    np.testing.assert_allclose(a, b)


def test_expert_reaches_goal_and_stays_in_bounds():
    goal = pose_from_euler([3, -4, 1], [20, -10, 35])
    T = pose_from_euler([0, 0, 0], [0, 0, 0])
    for _ in range(20):
        a = expert_action(T, goal, CENTRE, Symmetry(), CAM, SCALE)
        assert np.abs(a).max() <= 1 + 1e-6
        T = apply_action(T, CENTRE, a, CAM, SCALE)
    assert rotation_error_deg(T[:3, :3], goal[:3, :3]) < 1e-6
    np.testing.assert_allclose(T[:3, 3], goal[:3, 3], atol=1e-9)


def test_symmetric_goal_is_the_nearest_twin():
    sym = Symmetry("nfold", (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 4)
    goal = pose_from_euler([0, 0, 0], [0, 0, 80])
    cur = np.eye(4)
    near = nearest_symmetric_goal(cur, goal, sym)
    assert rotation_error_deg(near[:3, :3], cur[:3, :3]) < 10.0 + 1e-9


def test_discrete_actions():
    for k in range(12):
        a = discrete_to_continuous(k)
        assert np.count_nonzero(a) == 1 and expert_discrete(a) == k


def test_world_frame_actions_move_along_world_axes():
    world = ActionScale(2.0, 10.0, frame="world")
    T2 = apply_action(np.eye(4), CENTRE, np.array([0, 0, 1, 0, 0, 0]), CAM, world)
    np.testing.assert_allclose(T2[:3, 3], [0, 0, 2.0], atol=1e-12)
    goal = pose_from_euler([3, -4, 1], [20, -10, 35])
    T = np.eye(4)
    for _ in range(20):
        T = apply_action(T, CENTRE, expert_action(T, goal, CENTRE, Symmetry(), CAM, world), CAM, world)
    np.testing.assert_allclose(T, goal, atol=1e-9)
