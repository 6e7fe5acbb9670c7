"""Fitting a drawing's scale and centre when the camera spec gives only its directions.

The parts already placed (the base) are drawn in every step's sketch, so they fix the 2-D
similarity between world and image: with the view direction known, only the scale
(units_per_px) and the image position of the centre (center_world in the drawing plane) remain.
They are found by drawing the placed parts and minimising the mean distance from their lines to
the first step's sketch lines (directed: the sketch also shows the added part), over a coarse
grid of scales first, then by Nelder-Mead.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.optimize import minimize

from sketch2pose.drawing.distance import distance_to_lines
from sketch2pose.drawing.render import LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.errors import CameraError
from sketch2pose.geometry.camera import CameraSpec


def fit_camera(
    parts, poses: dict[str, np.ndarray], guess: CameraSpec, sketch_lines: np.ndarray, renders: int = 150
) -> tuple[CameraSpec, float]:
    """The camera (guess's directions and size) whose drawing of the placed parts best matches
    the sketch; returns it and the remaining mean line distance [px]."""
    placed = [p for p in parts if p.name in poses]
    sketch_lines = np.asarray(sketch_lines, bool)
    if not sketch_lines.any():
        raise CameraError("cannot fit the camera: the first step's sketch has no lines")
    dt = distance_to_lines(sketch_lines)
    rows, cols = np.nonzero(sketch_lines)
    h, w = sketch_lines.shape
    axes = np.stack([guess.screen_right, guess.screen_up])
    pts = np.concatenate([p.mesh.vertices @ poses[p.name][:3, :3].T + poses[p.name][:3, 3] for p in placed])
    base = CameraSpec.fit(pts, (w, h), margin=0.0)

    def camera(x: np.ndarray) -> CameraSpec:
        upp = base.units_per_px * float(np.exp(x[0]))
        c = np.asarray(base.center_world) - (x[1] * upp) * axes[0] + (x[2] * upp) * axes[1]
        return replace(base, units_per_px=upp, center_world=tuple(float(v) for v in c))

    with Scene(placed, base) as scene:
        renderer = LineRenderer(scene)

        def draw(x: np.ndarray) -> np.ndarray:
            scene.set_camera(camera(x))
            return renderer.draw({p.name: poses[p.name] for p in placed}).lines

        def cost(x: np.ndarray) -> float:
            lines = draw(x)
            if not lines.any():
                return float(np.hypot(h, w))
            # Every placed part's line is in the sketch; most of the sketch's lines are theirs
            # (the 20 % farthest may be the added part's).
            to_sketch = np.minimum(dt[lines], 0.25 * h).mean()
            back = np.sort(np.minimum(distance_to_lines(lines)[sketch_lines], 0.25 * h))
            return float(0.5 * (to_sketch + back[: max(1, int(0.8 * len(back)))].mean()))

        grid = []
        capped = np.minimum(dt, 0.25 * h)
        reach = int(0.2 * h)
        shifts = np.arange(-reach, reach + 1)
        for s in np.linspace(0.0, np.log(4.0), 40):
            lines = draw(np.array([s, 0.0, 0.0]))
            if not lines.any():
                continue
            r, c = np.nonzero(lines)
            # Offsets by brute force without re-drawing: shift the line pixels over the distance map,
            # around the offset that aligns the centroids of the two drawings.
            c0, r0 = round(cols.mean() - c.mean()), round(rows.mean() - r.mean())
            dx, dy = c0 + shifts[:, None, None], r0 + shifts[None, :, None]
            cc, rr = c[None, None, :] + dx, r[None, None, :] + dy
            inside = (cc >= 0) & (cc < w) & (rr >= 0) & (rr < h)
            vals = np.where(inside, capped[np.clip(rr, 0, h - 1), np.clip(cc, 0, w - 1)], 0.25 * h).mean(axis=2)
            i, j = np.unravel_index(np.argmin(vals), vals.shape)
            grid.append(np.array([s, c0 + shifts[i], r0 + shifts[j]], float))
        starts = sorted(grid, key=cost)[:3]
        runs = [
            minimize(cost, x0, method="Nelder-Mead", options={"maxfev": renders, "xatol": 1e-3, "fatol": 1e-4}) for x0 in starts
        ]
        res = min(runs, key=lambda r: r.fun)
    return replace(camera(res.x), image_size=guess.image_size), float(res.fun)
