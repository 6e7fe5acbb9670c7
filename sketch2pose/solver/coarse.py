"""Coarse starts: the quarter-turn orientations, each slid over the sketch to where it fits best."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.drawing.distance import chamfer_distance, shifted_moved_distance
from sketch2pose.drawing.resample import pixel_to_plane
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_about_centre, rotation_error_deg, shifted
from sketch2pose.solver.scoring import Scorer


def coarse_orientations(R_frames: list[np.ndarray]) -> list[np.ndarray]:
    """The 24 quarter-turn orientations in each frame (world and the known parts' frames), the
    repeats dropped: CAD parts are mostly placed at quarter turns of the product, whose frame the
    known base part gives even when the drawing does not look along the product's axes."""
    out: list[np.ndarray] = []
    for R_f in R_frames:
        for R in Rotation.create_group("O").as_matrix():
            R_w = R_f @ R
            if all(rotation_error_deg(R_w, Q) > 1.0 for Q in out):
                out.append(R_w)
    return out


def coarse_starts(
    scorer: Scorer, part, cam: CameraSpec, c_depth: np.ndarray, n: int, R_frames: list[np.ndarray] | None = None
) -> list[tuple[float, np.ndarray]]:
    """The n best of the quarter-turn orientations (`coarse_orientations`), each at its best place in the drawing
    plane: drawn alone once at the unexplained lines' centroid, its lines are slid over the
    sketch (`shifted_moved_distance`, every pixel shift at once, the placed parts' lines counted
    as explaining the sketch's) and it is scored where they fit best: one drawing per orientation.
    The centroid alone misplaces a part whose lines are mostly hidden in or coincide with the
    placed parts' (a shaft in its bore: only its ends are left)."""
    rows, cols = np.nonzero(scorer.residual if scorer.residual.any() else scorer.sketch)
    c_plane = pixel_to_plane(cam, np.array([cols.mean()]), np.array([rows.mean()]))[0]
    v = np.asarray(cam.view_dir)
    c = c_plane + v * (v @ (c_depth - c_plane))
    right, up = np.asarray(cam.screen_right, float), np.asarray(cam.screen_up, float)
    diagonal = float(np.hypot(*scorer.sketch.shape))
    scored = []
    for R in coarse_orientations(R_frames or [np.eye(3)]):
        T = pose_about_centre(part.centre, R, c)
        alone = scorer.draw_alone(T)
        if not alone.any():
            scored.append((diagonal, T, alone))
            continue
        d, (dr, dc) = shifted_moved_distance(scorer.sketch_dt, scorer.residual, alone, scorer.placed_dt, top=3)[0]
        scored.append((d, shifted(T, cam.units_per_px * (dc * right - dr * up)), shift_mask(alone, dr, dc)))
    scored.sort(key=lambda x: x[0])
    # Distinct starts only: orientations a symmetry makes look alike draw the same lines.
    kept: list = []
    for d, T, moved in scored:
        if all(chamfer_distance(moved, m) > 1.0 for _, _, m in kept):
            kept.append((d, T, moved))
        if len(kept) == n:
            break
    return [(d, T) for d, T, _ in kept]


def shift_mask(mask: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """The mask moved by (rows, cols) pixels; what leaves the image is dropped."""
    h, w = mask.shape
    out = np.zeros_like(mask)
    r0, r1 = max(0, rows), min(h, h + rows)
    c0, c1 = max(0, cols), min(w, w + cols)
    if r1 > r0 and c1 > c0:
        out[r0:r1, c0:c1] = mask[r0 - rows : r1 - rows, c0 - cols : c1 - cols]
    return out
