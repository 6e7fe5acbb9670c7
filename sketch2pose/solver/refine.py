"""Refinement: Nelder-Mead on the full-size drawing distance (depth is not seen there)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_about_centre
from sketch2pose.solver.scoring import Scorer


def refine(scorer: Scorer, T0: np.ndarray, part, cam: CameraSpec, renders: int) -> tuple[float, np.ndarray]:
    """Nelder-Mead over (right, up) translation [units] and the rotation vector [rad] in camera
    axes, applied about the part centre; depth stays."""
    axes = np.stack([cam.screen_right, cam.screen_up, cam.view_dir]).astype(float)
    s_t, s_r = 0.05 * part.size, np.radians(5.0)
    c0 = T0[:3, :3] @ part.centre + T0[:3, 3]

    def pose(x: np.ndarray) -> np.ndarray:
        R = Rotation.from_rotvec((x[2:] * s_r) @ axes).as_matrix() @ T0[:3, :3]
        return pose_about_centre(part.centre, R, c0 + (x[0] * s_t) * axes[0] + (x[1] * s_t) * axes[1])

    res = minimize(
        lambda x: scorer(pose(x)),
        np.zeros(5),
        method="Nelder-Mead",
        options={"maxfev": renders, "xatol": 0.01, "fatol": 1e-3, "initial_simplex": np.vstack([np.zeros(5), np.eye(5)])},
    )
    return float(res.fun), pose(res.x)
