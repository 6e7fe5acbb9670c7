"""Sub-pixel centre lines of a line mask: where a drawn line really runs, and which way.

A one-pixel skeleton of a line w px wide lies on one of its middle pixels, up to half a pixel off
the line's true centre, and off to the same side along the whole line (thinning prefers a side),
so a fit against the skeleton inherits that bias. Here each skeleton pixel k is moved to the
centroid of the line pixels within a (2 r + 1)^2 window around it (r = ceil(w / 2)): across a
straight line the window holds the whole width, symmetric about the true centre, so the centroid
lies on it. Its normal n_k comes from the skeleton pixels within the same window: the
eigenvector of their scatter matrix with the smaller eigenvalue.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class CentreLines:
    """Sub-pixel line centres.

    Attributes:
        points: (K, 2) centres as (col, row), pixel centres at +0.5 [px].
        normals: (K, 2) unit normals (col, row) of the line at each centre.
        pixels: (K, 2) the skeleton pixels they came from, (row, col).
    """

    points: np.ndarray
    normals: np.ndarray
    pixels: np.ndarray

    def subset(self, keep: np.ndarray) -> CentreLines:
        return CentreLines(self.points[keep], self.normals[keep], self.pixels[keep])


def _box(img: np.ndarray, r: int) -> np.ndarray:
    return cv2.boxFilter(img, cv2.CV_64F, (2 * r + 1, 2 * r + 1), normalize=False, borderType=cv2.BORDER_CONSTANT)


def centre_lines(skeleton: np.ndarray, lines: np.ndarray, width_px: float) -> CentreLines:
    """The sub-pixel centres and normals of a drawing (module docstring).

    Args:
        skeleton: (H, W) bool, the one-pixel centre lines.
        lines: (H, W) bool, the drawn lines themselves (as read, before any redrawing).
        width_px: the drawn line width [px].
    """
    skeleton, lines = np.asarray(skeleton, bool), np.asarray(lines, bool)
    h, w = skeleton.shape
    r = max(1, int(np.ceil(width_px / 2)))
    rows, cols = np.mgrid[0:h, 0:w].astype(np.float64)
    m = lines.astype(np.float64)
    n_m = np.maximum(_box(m, r), 1e-12)
    cx, cy = _box(m * cols, r) / n_m, _box(m * rows, r) / n_m
    s = skeleton.astype(np.float64)
    n_s = np.maximum(_box(s, r + 1), 1e-12)
    mx, my = _box(s * cols, r + 1) / n_s, _box(s * rows, r + 1) / n_s
    sxx = _box(s * cols * cols, r + 1) / n_s - mx * mx
    syy = _box(s * rows * rows, r + 1) / n_s - my * my
    sxy = _box(s * cols * rows, r + 1) / n_s - mx * my
    pr, pc = np.nonzero(skeleton)
    a, b, c = sxx[pr, pc], sxy[pr, pc], syy[pr, pc]
    # The smaller eigenvalue's eigenvector of [[a, b], [b, c]]: the normal.
    lam = 0.5 * (a + c) - np.sqrt(0.25 * (a - c) ** 2 + b * b)
    nx, ny = b, lam - a
    alt = np.abs(b) < 1e-12  # axis-aligned scatter: the normal is the axis of least spread
    nx = np.where(alt, (a <= c).astype(float), nx)
    ny = np.where(alt, (a > c).astype(float), ny)
    norm = np.maximum(np.hypot(nx, ny), 1e-12)
    inside = lines[pr, pc]
    px = np.where(inside, cx[pr, pc], pc) + 0.5
    py = np.where(inside, cy[pr, pc], pr) + 0.5
    return CentreLines(np.stack([px, py], 1), np.stack([nx / norm, ny / norm], 1), np.stack([pr, pc], 1))
