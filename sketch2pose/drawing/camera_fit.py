"""Fitting a step's camera when the camera spec gives only its directions.

The parts already placed (for the first step the base) are drawn in the step's sketch, so they
fix the 2-D similarity between world and image: with the view direction known, the scale
(units_per_px), the image position of the centre (center_world in the drawing plane) and a small
in-plane roll (a scanned page is seldom square to the scanner) remain. They are found by drawing
the placed parts and matching their lines to the sketch's:

1. a few scales (at which the placed parts fill between the whole image and a quarter of it),
   each drawn once and slid over the sketch by the solver's shift search (every pixel shift at
   once: `shift_search.ShiftSearch`, template matching on the distance maps);
2. the best few (scale, shift) by the robust line distance below, polished by Nelder-Mead over
   scale, shift and roll (at most MAX_ROLL_DEG).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize

from sketch2pose.drawing.distance import distance_to_lines
from sketch2pose.drawing.render import LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.drawing.shift_search import ShiftSearch
from sketch2pose.errors import CameraError
from sketch2pose.geometry.camera import CameraSpec

MAX_ROLL_DEG = 3.0  # a page scanned a few degrees askew; more is not a manual's drawing


@dataclass(frozen=True)
class CameraFit:
    """A fitted step camera.

    Attributes:
        camera: the camera (the guess's view_dir and image_size; screen axes turned by roll_deg).
        residual_px: the robust mean line distance left [px].
        roll_deg: screen_right turned towards screen_up [deg] (the drawing turns clockwise).
        renders: drawings made.
        seconds: wall time of the fit [s].
    """

    camera: CameraSpec
    residual_px: float
    roll_deg: float
    renders: int
    seconds: float


def rolled(camera: CameraSpec, roll_deg: float) -> CameraSpec:
    """The camera with screen_right turned towards screen_up by roll_deg about view_dir."""
    a = np.radians(roll_deg)
    r, u = np.asarray(camera.screen_right, float), np.asarray(camera.screen_up, float)
    r2, u2 = np.cos(a) * r + np.sin(a) * u, -np.sin(a) * r + np.cos(a) * u
    return replace(camera, screen_right=tuple(float(v) for v in r2), screen_up=tuple(float(v) for v in u2))


def _shift(lines: np.ndarray, dr: int, dc: int) -> np.ndarray:
    """The line mask moved by (dr, dc) px; lines leaving the image are dropped."""
    out = np.zeros_like(lines)
    h, w = lines.shape
    src = lines[max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)]
    out[max(0, dr) : max(0, dr) + src.shape[0], max(0, dc) : max(0, dc) + src.shape[1]] = src
    return out


def fit_camera(
    parts,
    poses: dict[str, np.ndarray],
    guess: CameraSpec,
    sketch_lines: np.ndarray,
    renders: int = 100,
    scales: int = 16,
    fixed_scale: bool = False,
    max_roll_deg: float = MAX_ROLL_DEG,
) -> CameraFit:
    """The camera whose drawing of the placed parts best matches the sketch.

    Args:
        parts: the problem's parts (those named in `poses` are drawn).
        poses: name -> T_world_part of the placed parts.
        guess: view directions, image_size [px] (the sketch's) and, with `fixed_scale`, units_per_px.
        sketch_lines: (H, W) bool, the sketch's lines.
        renders: most drawings of each polish run.
        scales: scales tried before the polish (one when `fixed_scale`).
        fixed_scale: keep guess.units_per_px (given by the problem) and fit centre and roll only.
        max_roll_deg: largest roll fitted [deg].
    """
    t0 = time.perf_counter()
    placed = [p for p in parts if p.name in poses]
    sketch_lines = np.asarray(sketch_lines, bool)
    if not placed:
        raise CameraError("cannot fit the camera: no placed part to fit it to")
    if not sketch_lines.any():
        raise CameraError("cannot fit the camera: the step's sketch has no lines")
    h, w = sketch_lines.shape
    if (w, h) != tuple(guess.image_size):
        raise CameraError(f"cannot fit the camera: the sketch is {w}x{h} px, the guess {list(guess.image_size)}")
    dt = distance_to_lines(sketch_lines)
    capped = np.minimum(dt, 0.25 * h)
    r0, u0, v0 = (np.asarray(a, float) for a in (guess.screen_right, guess.screen_up, guess.view_dir))
    pts = np.concatenate([p.mesh.vertices @ poses[p.name][:3, :3].T + poses[p.name][:3, 3] for p in placed])
    x, y = pts @ r0, pts @ u0
    # The placed parts' view box centred in the image, filling it (depth is not drawn).
    c0 = (x.max() + x.min()) / 2 * r0 + (y.max() + y.min()) / 2 * u0 + float((pts @ v0).mean()) * v0
    upp0 = guess.units_per_px if fixed_scale else max((x.max() - x.min()) / w, (y.max() - y.min()) / h, 1e-9)
    count = [0]

    def camera(p: np.ndarray) -> CameraSpec:
        """p = (log scale, col shift [px], row shift [px], roll [deg])."""
        upp = upp0 * float(np.exp(p[0]))
        cam = rolled(guess, float(np.clip(p[3], -max_roll_deg, max_roll_deg)))
        r, u = np.asarray(cam.screen_right), np.asarray(cam.screen_up)
        c = c0 - (p[1] * upp) * r + (p[2] * upp) * u
        return replace(cam, units_per_px=upp, center_world=tuple(float(v) for v in c))

    def robust(lines: np.ndarray) -> float:
        if not lines.any():
            return float(np.hypot(h, w))
        # Every placed part's line is in the sketch; most of the sketch's lines are theirs
        # (the 20 % farthest may be the added part's).
        to_sketch = capped[lines].mean()
        back = np.sort(np.minimum(distance_to_lines(lines)[sketch_lines], 0.25 * h))
        return float(0.5 * (to_sketch + back[: max(1, int(0.8 * len(back)))].mean()))

    with Scene(placed, replace(guess, units_per_px=upp0, center_world=tuple(c0))) as scene:
        renderer = LineRenderer(scene)
        names = {p.name: poses[p.name] for p in placed}

        def draw(p: np.ndarray) -> np.ndarray:
            scene.set_camera(camera(p))
            count[0] += 1
            return renderer.draw(names).lines

        def cost(q: np.ndarray) -> float:
            p = np.array([0.0, *q]) if fixed_scale else q
            over = max(0.0, abs(float(p[3])) - max_roll_deg)  # the clip makes a flat wall: slope it
            return robust(draw(p)) + over

        starts, search = [], ShiftSearch(dt, sketch_lines)
        for s in [0.0] if fixed_scale else np.linspace(0.0, np.log(4.0), scales):
            lines = draw(np.array([s, 0.0, 0.0, 0.0]))
            if not lines.any():
                continue
            for _, (dr, dc) in search.search(lines, top=3, radius=3):
                starts.append((robust(_shift(lines, dr, dc)), np.array([s, dc, dr, 0.0])))
        if not starts:
            raise CameraError("cannot fit the camera: the placed parts draw no line at any scale tried")
        starts.sort(key=lambda t: t[0])
        step = np.array([0.03, 1.5, 1.5, 1.0])  # [log scale, px, px, deg]: about a pixel at the drawing's edge
        if fixed_scale:
            step = step[1:]
        runs = []
        for _, p0 in starts[:2]:
            q0 = p0[1:] if fixed_scale else p0
            simplex = np.vstack([q0, q0 + np.diag(step)])
            opts = {"maxfev": renders, "xatol": 2e-3, "fatol": 1e-4, "initial_simplex": simplex}
            runs.append(minimize(cost, q0, method="Nelder-Mead", options=opts))
        res = min(runs, key=lambda r: r.fun)
    p = np.array([0.0, *res.x]) if fixed_scale else res.x
    roll = float(np.clip(p[3], -max_roll_deg, max_roll_deg))
    return CameraFit(camera(p), float(res.fun), roll, count[0], time.perf_counter() - t0)
