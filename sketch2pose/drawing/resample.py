"""Moving a drawing's lines between view boxes of the same view direction."""

from __future__ import annotations

import numpy as np

from sketch2pose.drawing.render import stamp
from sketch2pose.geometry.camera import CameraSpec


def pixel_to_plane(cam: CameraSpec, cols: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """World points on the plane through center_world drawn at (col, row) [units]."""
    w, h = cam.image_size
    x = (cols + 0.5 - w / 2) * cam.units_per_px
    y = -(rows + 0.5 - h / 2) * cam.units_per_px
    return np.asarray(cam.center_world) + x[:, None] * np.asarray(cam.screen_right) + y[:, None] * np.asarray(cam.screen_up)


def resample_lines(centre_lines: np.ndarray, src: CameraSpec, dst: CameraSpec, width_px: int) -> np.ndarray:
    """A sketch's one-pixel centre lines redrawn in another view box (same view direction) at
    the canonical width of the destination."""
    rows, cols = np.nonzero(centre_lines)
    pts = pixel_to_plane(src, cols.astype(float), rows.astype(float))
    # Densify: one source pixel spans several destination pixels when zooming in.
    k = max(1, int(np.ceil(src.units_per_px / dst.units_per_px)))
    if k > 1:
        offs = (np.arange(k) - (k - 1) / 2) / k * src.units_per_px
        r, u = np.asarray(src.screen_right), np.asarray(src.screen_up)
        pts = (pts[:, None, None, :] + offs[None, :, None, None] * r + offs[None, None, :, None] * u).reshape(-1, 3)
    p = dst.project(pts)
    return stamp((dst.image_size[1], dst.image_size[0]), p[:, 0], p[:, 1], width_px)
