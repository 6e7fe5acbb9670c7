"""Nuances of a reference drawing (line width, salt noise, gaps, JPEG) and the path by which the
solver reads one into the agent's view: the drawing at REFERENCE_PX, read by `load_sketch`,
redrawn by `resample_lines`. The robustness evaluation perturbs goals with them; training may
draw goals through the same path (`EnvConfig.reference_goal_weight`).

A perturbation is f(lines, rng) -> lines on a (H, W) bool line mask.
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

REFERENCE_PX = 224  # the reference drawing's size (the bundled manuals' size)


def reference_sketch(task, T_goal: np.ndarray, view, transform: Callable, rng: np.random.Generator):
    """A user's drawing of the step as the solver reads it: drawn at REFERENCE_PX over the
    agent's view box, perturbed there (a nuance of the reference drawing) and read by
    `load_sketch` (binarised, centre lines). Returns (centre lines, the camera they are in)."""
    from dataclasses import replace

    from sketch2pose.drawing.render import LineRenderer
    from sketch2pose.drawing.scene import Scene
    from sketch2pose.drawing.sketch import load_sketch

    upp = view.units_per_px * view.image_size[0] / REFERENCE_PX
    big = replace(view, image_size=(REFERENCE_PX, REFERENCE_PX), units_per_px=upp)
    with Scene([*task.placed, task.moved], big, task.units) as scene:
        lines = LineRenderer(scene).draw({**task.placed_poses, task.moved.name: T_goal}).lines
    drawn = transform(lines, rng)
    return load_sketch(np.where(drawn, 0, 255).astype(np.uint8)).centre_lines, big


def redraw(sketch, view) -> np.ndarray:
    """A `reference_sketch` redrawn in a view box (the agent's, or a zoomed one inside it) at
    that view's line width (`resample_lines`, as the solver does)."""
    from sketch2pose.drawing.render import LineStyle
    from sketch2pose.drawing.resample import resample_lines

    centre_lines, src = sketch
    return resample_lines(centre_lines, src, view, LineStyle.for_image(view.image_size[0]).visible_width_px)


def reference_goal(task, T_goal: np.ndarray, view, transform: Callable, rng: np.random.Generator) -> np.ndarray:
    """The goal as the agent gets it from a user's drawing in the solver: `reference_sketch`
    over the agent's view box, redrawn in it."""
    return redraw(reference_sketch(task, T_goal, view, transform, rng), view)


def thicken(factor: float) -> Callable:
    def f(lines: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        k = max(1, round(factor))
        return cv2.dilate(lines.astype(np.uint8), np.ones((k, k), np.uint8)).astype(bool) if k > 1 else lines

    return f


def thin(lines: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    from skimage.morphology import skeletonize

    return skeletonize(lines)


def salt(fraction: float) -> Callable:
    def f(lines: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return lines | (rng.random(lines.shape) < fraction)

    return f


def erase_squares(lines: np.ndarray, rows: np.ndarray, cols: np.ndarray, gap_px: int) -> np.ndarray:
    """`lines` with a gap_px x gap_px square [px] cleared around each (row, col)."""
    out = lines.copy()
    lo = gap_px // 2
    for r, c in zip(rows, cols):
        out[max(0, r - lo) : max(0, r - lo + gap_px), max(0, c - lo) : max(0, c - lo + gap_px)] = False
    return out


def gaps(every_px: int = 10, gap_px: int = 2) -> Callable:
    """Breaks in the lines: about one line pixel in every_px gets a gap_px-wide square cleared
    around it."""

    def f(lines: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        rows, cols = np.nonzero(lines)
        pick = rng.random(len(rows)) < 1.0 / every_px
        return erase_squares(lines, rows[pick], cols[pick], gap_px)

    return f


def jpeg(quality: int) -> Callable:
    def f(lines: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        img = np.where(lines, 0, 255).astype(np.uint8)
        _, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, quality])
        back = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
        return back < 128

    return f


PERTURBATIONS = {
    "clean": lambda lines, rng: lines,
    "width x0.5 (1 px skeleton)": thin,
    "width x2": thicken(2),
    "width x3": thicken(3),
    "salt 1%": salt(0.01),
    "2-px gaps": gaps(),
    "JPEG q=20": jpeg(20),
}
