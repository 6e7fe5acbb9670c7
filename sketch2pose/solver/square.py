"""Square turns: parts of a product lie square to each other, a prior that breaks ties.

A pose a few degrees off square with the placed parts' principal axes (or off a placed part's
axis) is tried square; it replaces the settled pose only where it draws about as well and fits
the placed parts at least as well.
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_about_centre
from sketch2pose.solver.coarse import principal_alignments, principal_axes
from sketch2pose.solver.config import SolverConfig
from sketch2pose.solver.decisions import Depth
from sketch2pose.solver.depth import UNDETERMINED_DEPTH, settle_depth
from sketch2pose.solver.hover import axis_starts, part_axis
from sketch2pose.solver.refine import fit_translation, refine
from sketch2pose.solver.scoring import Scorer

log = logging.getLogger(__name__)


ALIGNED_NEAR_DEG = 15.0  # a principal alignment this close to the settled rotation is tried [deg]


def nearest_alignment(
    T: np.ndarray, part, aligned: np.ndarray, near_deg: float = ALIGNED_NEAR_DEG, least_deg: float = 0.5
) -> np.ndarray | None:
    """T turned about the part's centre onto the nearest of the `aligned` orientations
    (`coarse.principal_alignments`: the part square to a placed part's principal axes), up to the
    part's symmetry; None when none lies within `near_deg` or T already holds one (`least_deg`) [deg]."""
    if aligned is None or not len(aligned):
        return None
    S = part.symmetry.transforms(36)[:, :3, :3]
    # cos of the angle between T's rotation and each aligned one times each symmetry
    cos = (np.einsum("ij,aik,skj->as", T[:3, :3], aligned, S) - 1.0) / 2.0
    a = int(cos.max(axis=1).argmax())
    angle = float(np.degrees(np.arccos(np.clip(cos[a].max(), -1.0, 1.0))))
    if angle > near_deg or angle < least_deg:
        return None
    return pose_about_centre(part.centre, aligned[a], T[:3, :3] @ part.centre + T[:3, 3])


def prefer_aligned(
    scorer: Scorer, settled: Depth, part, placed: list, cam: CameraSpec, cfg: SolverConfig, aligned: np.ndarray | None = None
) -> Depth:
    """A part whose depth the drawing leaves open and that seats nowhere cleanly may be drawn some
    degrees off in tilt toward the viewer (mostly hidden, or seen near edge-on): so far off it cannot
    seat. Tried from there, each polished: the settled pose turned square to the nearest principal
    alignment with a placed part (`nearest_alignment`), and, with `coaxial` and an axis (`part_axis`),
    turned and moved onto a nearby placed part's axis (`hover.axis_starts`: a shaft inside a
    housing, 30 deg off). One is taken where it draws better than the settled pose, or within
    `seat_margin_px` of it and then seats cleanly or lies on that axis by the depth rule
    (`coaxial_depths`)."""
    T_best = settled.T
    if settled.kind in ("coaxial", "clean seat") or settled.spread <= UNDETERMINED_DEPTH * part.size:
        return settled
    v = np.asarray(cam.view_dir, float)
    starts = []
    T_a = nearest_alignment(T_best, part, aligned)
    if T_a is not None:
        starts.append(("the principal axes of the placed parts", T_a))
    if cfg.coaxial and part_axis(part) is not None:
        starts += [(f"the axis of {name}", T) for name, T in axis_starts(part, T_best, placed, v, 0.1 * part.size)]
    if not starts:
        return settled
    d_best = scorer(T_best)
    for name, T in starts:
        d, T = refine(scorer, T, part, cam, cfg, 0.5)
        log.info("start square to %s: polished to %.3f px (settled %.3f)", name, d, d_best)
        if d > d_best + cfg.seat_margin_px:
            continue
        alt = settle_depth(scorer, T, part, placed, cam, cfg, hover=True)
        if alt.kind in ("coaxial", "clean seat") or d < d_best:
            return alt.noted(f"; turned square to {name} ({d - d_best:+.3f} px)")
    return settled


SQUARE_NEAR_DEG = 12.0  # a pose this close to square with the placed parts is tried square [deg]
SQUARE_MARGIN_PX = 0.1  # and kept square while it draws at most this much worse [px]


def squared(T: np.ndarray, part, R_principal: list[np.ndarray]) -> np.ndarray | None:
    """T turned about the part's centre the least way to lie square to the placed parts: a part
    with a symmetry axis turned so that its axis runs along the nearest of their principal axes
    (its spin about the axis kept: a nut's phase is its own), another onto the nearest principal
    alignment (`nearest_alignment`); None when none is within SQUARE_NEAR_DEG or T is already
    square (0.2 deg)."""
    if part.symmetry.kind == "none":
        aligned = principal_alignments(principal_axes(part), R_principal)
        return nearest_alignment(T, part, aligned, SQUARE_NEAR_DEG, 0.2)
    a = T[:3, :3] @ np.asarray(part.symmetry.axis, float)
    a /= np.linalg.norm(a)
    dirs = np.concatenate([R.T for R in R_principal])  # every principal axis, one per row
    cos = np.abs(dirs @ a)
    d = dirs[int(cos.argmax())]
    d = d if d @ a >= 0 else -d
    angle = float(np.degrees(np.arccos(np.clip(d @ a, -1.0, 1.0))))
    if angle > SQUARE_NEAR_DEG or angle < 0.2:
        return None
    axis = np.cross(a, d)
    R = Rotation.from_rotvec(np.radians(angle) * axis / np.linalg.norm(axis)).as_matrix()
    return pose_about_centre(part.centre, R @ T[:3, :3], T[:3, :3] @ part.centre + T[:3, 3])


def prefer_square(
    scorer: Scorer, settled: Depth, part, placed: list, cam: CameraSpec, cfg: SolverConfig, R_principal: list[np.ndarray]
) -> Depth:
    """Parts of a product lie square to each other: a pose a few degrees off square with the placed
    parts (`squared`), its translation in the drawing plane fitted again at that rotation
    (`refine.fit_translation`), replaces the settled pose where it draws at most SQUARE_MARGIN_PX
    worse (a mostly hidden bolt whose visible head draws as well 7 deg tilted) and its depth then
    fits the placed parts as well (`Depth.fit_rank`)."""
    T_best = settled.T
    T_sq = squared(T_best, part, R_principal)
    if T_sq is None:
        return settled
    d_best = scorer(T_best)
    d, T_sq = fit_translation(scorer, T_sq, part, cam)
    log.info("square to the placed parts: %.3f px (settled %.3f)", d, d_best)
    if d > d_best + SQUARE_MARGIN_PX:
        return settled
    alt = settle_depth(scorer, T_sq, part, placed, cam, cfg, hover=True)
    if alt.fit_rank > settled.fit_rank:  # square, but no longer seated or on its axis
        return settled
    return alt.noted(f"; turned square to the placed parts ({d - d_best:+.3f} px)")
