"""Coarse starts: the quarter-turn orientations and the principal alignments with the placed parts,
each slid over the sketch to where it fits best."""

from __future__ import annotations

import weakref

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.drawing.distance import chamfer_distance
from sketch2pose.drawing.resample import pixel_to_plane
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.mirrors import principal_frame
from sketch2pose.geometry.poses import pose_about_centre, shifted
from sketch2pose.solver.scoring import Scorer

# Super-Fibonacci spiral constants (Alexa, "Super-Fibonacci Spirals", CVPR 2022).
SPIRAL_PHI, SPIRAL_PSI = np.sqrt(2.0), 1.533751168755204288118041


def uniform_rotations(n: int) -> np.ndarray:
    """n rotations (n, 3, 3) spread evenly over SO(3), the same for every call: the super-Fibonacci
    spiral of unit quaternions, s = i + 1/2, q = (r sin a, r cos a, R sin b, R cos b) with
    r = sqrt(s / n), R = sqrt(1 - s / n), a = 2 pi s / sqrt(2), b = 2 pi s / 1.5337.
    288 of them leave no rotation more than 33 deg from one (median 18 deg); 576, 27 deg (15)."""
    s = np.arange(n) + 0.5
    r, R = np.sqrt(s / n), np.sqrt(1.0 - s / n)
    a, b = 2.0 * np.pi * s / SPIRAL_PHI, 2.0 * np.pi * s / SPIRAL_PSI
    q = np.stack([r * np.sin(a), r * np.cos(a), R * np.sin(b), R * np.cos(b)], axis=1)
    return Rotation.from_quat(q).as_matrix()


def distinct_rotations(Rs: np.ndarray, S: np.ndarray, tol_deg: float, after: np.ndarray | None = None) -> np.ndarray:
    """The rotations of Rs (n, 3, 3), in order, each kept unless it lies within tol_deg [deg] of
    one kept before it, or of one of `after` (m, 3, 3), up to a symmetry of the part: R_a and
    R_b @ S_k (S: (K, 3, 3), the part's symmetry rotations in its own frame) draw the same part."""
    cos_tol = np.cos(np.radians(tol_deg))
    kept: list[np.ndarray] = []
    # every rotation to compare with, times every symmetry
    bank = np.empty((0, 3, 3)) if after is None else (after[:, None] @ S[None]).reshape(-1, 3, 3)
    for R in Rs:
        # cos of the angle between R and Q: (trace(R^T Q) - 1) / 2
        if len(bank) and ((np.einsum("ij,kij->k", R, bank) - 1.0) / 2.0).max() > cos_tol:
            continue
        kept.append(R)
        bank = np.concatenate([bank, R[None] @ S])
    return np.asarray(kept).reshape(-1, 3, 3)


# R_part_principal per mesh object (weak keys: they go with the mesh).
_PRINCIPAL: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def principal_axes(part) -> np.ndarray:
    """R_part_principal of the part's physics mesh (`geometry.mirrors.principal_frame`), once per mesh."""
    if part.mesh not in _PRINCIPAL:
        _PRINCIPAL[part.mesh] = principal_frame(part.physics_mesh(5000))
    return _PRINCIPAL[part.mesh]


ALIGNED_APART_DEG = 5.0  # a principal alignment this close to a quarter turn already tried adds nothing [deg]


def principal_alignments(R_part_principal: np.ndarray, R_world_principal: list[np.ndarray]) -> np.ndarray:
    """(24 k, 3, 3) orientations R_world_part that lay the part's principal axes along each of k
    frames' (the world's, the placed parts' principal axes in the world) in each of the 24 ways:
    R = R_world_principal Q R_part_principal^T for Q in the rotation group of the cube."""
    Q = Rotation.create_group("O").as_matrix()
    return np.concatenate([R_f @ Q @ R_part_principal.T for R_f in R_world_principal]).reshape(-1, 3, 3)


def coarse_orientations(
    R_frames: list[np.ndarray], grid: int = 0, S: np.ndarray | None = None, aligned: np.ndarray | None = None
) -> list[np.ndarray]:
    """The 24 quarter-turn orientations in each frame (world and the known parts' frames), then
    the `aligned` orientations (`principal_alignments`), then `grid` rotations spread over all of
    SO(3) (`uniform_rotations`), the repeats dropped up to the part's symmetry rotations S (within
    1 deg among the quarter turns, ALIGNED_APART_DEG for the aligned, half the grid's spacing
    among the rest): CAD parts are mostly placed at quarter turns of the product, whose frame the
    known base part gives even when the drawing does not look along its axes, and square to each
    other's principal axes when their files' frames say nothing (a vendor's mesh); the grid covers
    a part at any other angle. A part round about an axis has 6 distinct quarter turns (the
    directions its axis can point), not 24: the others draw the same lines."""
    S = np.eye(3)[None] if S is None else S
    quarter = np.concatenate([R_f @ Rotation.create_group("O").as_matrix() for R_f in R_frames])
    out = distinct_rotations(quarter, S, 1.0)
    if aligned is not None and len(aligned):
        out = np.concatenate([out, distinct_rotations(aligned, S, ALIGNED_APART_DEG, after=out)])
    if grid:
        covering = 33.0 * (288.0 / grid) ** (1.0 / 3.0)  # [deg]; it scales as n^(-1/3)
        out = np.concatenate([out, distinct_rotations(uniform_rotations(grid), S, covering / 2.0, after=out)])
    return list(out)


def coarse_starts(
    scorer: Scorer,
    part,
    cam: CameraSpec,
    c_depth: np.ndarray,
    n: int,
    R_frames: list[np.ndarray] | None = None,
    grid: int = 0,
    aligned: np.ndarray | None = None,
) -> list[tuple[float, np.ndarray]]:
    """The n best of the quarter-turn orientations (`coarse_orientations`), each at its best place in the drawing
    plane: drawn alone once at the unexplained lines' centroid, its lines are slid over the
    sketch (`ShiftSearch`, every pixel shift at once, the placed parts' lines counted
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
    S = part.symmetry.transforms(36)[:, :3, :3]
    search = scorer.shift_search
    for R in coarse_orientations(R_frames or [np.eye(3)], grid, S, aligned):
        T = pose_about_centre(part.centre, R, c)
        alone = scorer.draw_alone(T)
        if not alone.any():
            scored.append((diagonal, T, alone))
            continue
        d, (dr, dc) = search.search(alone, top=3, subpixel=True)[0]
        mask = shift_mask(alone, round(dr), round(dc))
        scored.append((d, shifted(T, cam.units_per_px * (dc * right - dr * up)), mask))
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
