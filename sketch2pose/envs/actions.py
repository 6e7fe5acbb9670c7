"""The action of the environment: pose increments in the camera's axes, and the expert action.

A continuous action a in [-1, 1]^6 moves the part's bounding-box centre by
    dc = max_translation * (a0 * screen_right + a1 * screen_up + a2 * view_dir)      [units]
and turns the part about that centre by the rotation vector
    w = radians(max_rotation_deg) * (a3 * screen_right + a4 * screen_up + a5 * view_dir)   [rad]
(world frame: T_new = [Rot(w) R, c + dc - Rot(w) R c_part]).  Camera axes rather than world axes:
the first two translations and the rotation about view_dir are what the drawing shows directly.

The discrete action k in [0, 12) is +-1 unit on axis k // 2 (sign + for even k).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.symmetry import Symmetry

FRAMES = ("camera", "world")


@dataclass(frozen=True)
class ActionScale:
    """What one unit of action does.

    Attributes:
        max_translation: translation of a unit action [units].
        max_rotation_deg: rotation of a unit action [deg].
        frame: "camera" (screen_right, screen_up, view_dir) or "world" (x, y, z as in the thesis).
    """

    max_translation: float
    max_rotation_deg: float
    frame: str = "camera"


def camera_axes(camera: CameraSpec, frame: str = "camera") -> np.ndarray:
    """(3, 3) the action axes as rows (world frame): screen_right, screen_up, view_dir for
    "camera", the identity for "world"."""
    if frame == "world":
        return np.eye(3)
    return np.stack([camera.screen_right, camera.screen_up, camera.view_dir]).astype(float)


def discrete_to_continuous(k: int) -> np.ndarray:
    """The continuous action of discrete action k: +-1 on axis k // 2."""
    a = np.zeros(6, np.float32)
    a[int(k) // 2] = 1.0 if int(k) % 2 == 0 else -1.0
    return a


def apply_action(
    T_world_part: np.ndarray, centre_part: np.ndarray, action: np.ndarray, camera: CameraSpec, scale: ActionScale
) -> np.ndarray:
    """The pose after `action` (clipped to [-1, 1]); the part turns about its centre `centre_part`
    (part frame) [units]."""
    a = np.clip(np.asarray(action, float), -1.0, 1.0)
    axes = camera_axes(camera, scale.frame)
    dc = scale.max_translation * (a[:3] @ axes)
    w = np.radians(scale.max_rotation_deg) * (a[3:] @ axes)
    R = Rotation.from_rotvec(w).as_matrix() @ T_world_part[:3, :3]
    c = T_world_part[:3, :3] @ centre_part + T_world_part[:3, 3] + dc
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = c - R @ centre_part
    return T


def nearest_symmetric_goal(T_current: np.ndarray, T_goal: np.ndarray, symmetry: Symmetry) -> np.ndarray:
    """The goal pose T_goal S_k closest in rotation to T_current (all S_k draw the same part)."""
    S = symmetry.transforms(continuous_steps=720)
    cands = T_goal[None] @ S
    # trace(R_c^T R_g) is largest for the smallest angle between them.
    tr = np.einsum("ij,kij->k", T_current[:3, :3], cands[:, :3, :3])
    return cands[int(np.argmax(tr))]


def pose_delta(
    T_current: np.ndarray, T_goal: np.ndarray, centre_part: np.ndarray, camera: CameraSpec, frame: str = "camera"
) -> np.ndarray:
    """(6,) the goal relative to the current pose in the action axes: centre translation [units]
    and rotation vector of R_goal R_current^T [rad]."""
    axes = camera_axes(camera, frame)
    c_cur = T_current[:3, :3] @ centre_part + T_current[:3, 3]
    c_goal = T_goal[:3, :3] @ centre_part + T_goal[:3, 3]
    w = Rotation.from_matrix(T_goal[:3, :3] @ T_current[:3, :3].T).as_rotvec()
    return np.concatenate([axes @ (c_goal - c_cur), axes @ w])


def expert_action(
    T_current: np.ndarray,
    T_goal: np.ndarray,
    centre_part: np.ndarray,
    symmetry: Symmetry,
    camera: CameraSpec,
    scale: ActionScale,
) -> np.ndarray:
    """The action that moves straight to the nearest symmetric goal, scaled down (direction kept)
    where it would exceed one unit: translation and rotation are limited apart."""
    goal = nearest_symmetric_goal(T_current, T_goal, symmetry)
    d = pose_delta(T_current, goal, centre_part, camera, scale.frame)
    t = d[:3] / scale.max_translation
    r = d[3:] / np.radians(scale.max_rotation_deg)
    t /= max(1.0, float(np.abs(t).max()))
    r /= max(1.0, float(np.abs(r).max()))
    return np.concatenate([t, r]).astype(np.float32)


def expert_discrete(continuous: np.ndarray) -> int:
    """The discrete action nearest the expert's: the largest component's axis and sign."""
    k = int(np.argmax(np.abs(continuous)))
    return 2 * k + (0 if continuous[k] >= 0 else 1)
