"""Refinement of a pose in the drawing plane: edge tracking (default) or Nelder-Mead on the drawing
distance. Depth is not seen there; it stays."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_about_centre
from sketch2pose.solver.config import SolverConfig
from sketch2pose.solver.edge_tracking import track_edges
from sketch2pose.solver.scoring import Scorer


def refine(
    scorer: Scorer, T0: np.ndarray, part, cam: CameraSpec, cfg: SolverConfig, share: float = 1.0
) -> tuple[float, np.ndarray]:
    """(drawing distance [px], pose) after refining T0 with `cfg.refiner`, given `share` of its
    budget (cfg.track_renders drawings for "edges", cfg.refine_renders for "nelder-mead")."""
    if cfg.refiner == "edges":
        res = track_edges(scorer, T0, part, cam, iterations=max(2, round(cfg.track_renders * share)))
        return res.distance, res.T
    return nelder_mead(scorer, T0, part, cam, max(4, round(cfg.refine_renders * share)))


# The finish's first simplex: a quarter pixel and a quarter degree from the pose; half of each
# ended at 0.27 instead of 0.18 deg median rotation on the seen manuals (FreeCAD's: 0.62, 0.35).
FINISH_STEP_PX, FINISH_STEP_DEG = 0.25, 0.25


def finish(scorer: Scorer, T0: np.ndarray, part, cam: CameraSpec, cfg: SolverConfig) -> tuple[float, np.ndarray]:
    """The last polish of a step's pose: `cfg.finish_renders` drawings of Nelder-Mead on the drawing
    distance from a simplex a quarter pixel and a quarter degree wide (nothing when 0 or with the
    "nelder-mead" refiner, whose own runs end the same way).

    Why, after edge tracking: a binary sketch puts each line on whole pixels, up to half a pixel
    off where it really runs, the same way along a straight line; the drawing distance compares
    like with like (our drawing rasterised as the sketch was) and so recovers the last tenth of a
    pixel and degree that the sub-pixel edge model cannot see through the rasterisation."""
    if cfg.refiner != "edges" or cfg.finish_renders == 0:
        return scorer(T0), T0
    step = (FINISH_STEP_PX * cam.units_per_px, np.radians(FINISH_STEP_DEG))
    return nelder_mead(scorer, T0, part, cam, cfg.finish_renders, step)


# The largest order of a symmetry whose turns `best_equivalent` draws (a hex nut's 6, a gear's none).
MAX_EQUIVALENTS = 8


def best_equivalent(scorer: Scorer, T: np.ndarray, part) -> np.ndarray:
    """Of the poses the part's n-fold symmetry makes one solid in one place (T S_k), the one
    that draws nearest the sketch (n drawings; for n up to MAX_EQUIVALENTS, else T as it is).

    Why: they draw the same lines, but a hidden line's dashes start where its edge chain starts,
    which the turn moves: the rail's T-nut half a turn from its truth drew 0.27 px from its own
    sketch (the truth 0.00), and the finish chased the dashes instead of the pose."""
    sym = part.symmetry
    if sym.kind != "nfold" or sym.n > MAX_EQUIVALENTS:
        return T
    options = [T @ S for S in sym.transforms()]
    return min(options, key=scorer)


def nelder_mead(
    scorer: Scorer, T0: np.ndarray, part, cam: CameraSpec, renders: int, step: tuple[float, float] | None = None
) -> tuple[float, np.ndarray]:
    """Nelder-Mead over (right, up) translation [units] and the rotation vector [rad] in camera
    axes, applied about the part centre, on the full-size drawing distance; at most `renders`
    drawings. The first simplex steps `step` = (translation [units], rotation [rad]) from T0
    (default 5 % of the part size and 5 deg)."""
    axes = np.stack([cam.screen_right, cam.screen_up, cam.view_dir]).astype(float)
    s_t, s_r = step if step is not None else (0.05 * part.size, np.radians(5.0))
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


def fit_translation(scorer: Scorer, T0: np.ndarray, part, cam: CameraSpec, renders: int = 12) -> tuple[float, np.ndarray]:
    """(drawing distance [px], pose): T0's translation in the drawing plane fitted by Nelder-Mead
    on the drawing distance (steps of half a pixel, at most `renders` drawings), its rotation kept."""
    axes = np.stack([cam.screen_right, cam.screen_up]).astype(float)
    s_t = 0.5 * cam.units_per_px

    def pose(x: np.ndarray) -> np.ndarray:
        T = T0.copy()
        T[:3, 3] += (x * s_t) @ axes
        return T

    simplex = np.vstack([np.zeros(2), np.eye(2)])
    options = {"maxfev": renders, "xatol": 0.05, "fatol": 1e-3, "initial_simplex": simplex}
    res = minimize(lambda x: scorer(pose(x)), np.zeros(2), method="Nelder-Mead", options=options)
    return float(res.fun), pose(res.x)
