"""Depth for a part that rests on nothing: what the hidden lines allow along the view.

In an isometric drawing a part slid along the view direction draws the same lines; only which of
them are hidden changes, where its outline crosses the placed parts' lines (it passes in front of
or behind them). A part that seats in a placed part, or rests square on one, is where the
assembly puts it; a part off square (tilted on its way in, an approach pose) cannot rest on the
contact the depth rule picked, and its depth is then whatever the hidden lines allow: the
interval of depths, free of penetration, whose line types draw the sketch as well as the pick.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import shifted
from sketch2pose.solver.config import SolverConfig
from sketch2pose.solver.contact import depth_candidates
from sketch2pose.solver.hover import on_fitting_axis, part_axis
from sketch2pose.solver.scoring import Scorer

TIE = 0.01  # line-type mismatches this close draw the hidden lines alike (settle_depth's tie)
OFF_SQUARE_DEG = 3.0  # a part this far [deg] from every square turn to the placed parts does not rest on a contact
# Depths scanned along the view [part sizes either way]: fine near the pick, where a part in a
# bore's mouth can leave it only a little way, coarse to the reach.
STEPS = (0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.0)


@dataclass(frozen=True)
class DepthInterval:
    """The depths along the view [units, offsets from the pose] that the hidden lines allow.

    Attributes:
        lo, hi: the interval's ends: the least and most of the scanned depths, free of
            penetration, whose line-type mismatch is within TIE of the pose's own (0 lies in it).
        better: the scanned depth whose hidden lines draw best, where it beats the pose's by over
            TIE (None: none does).
        off_square_deg: the pose's angle to the nearest square turn to the placed parts [deg].
    """

    lo: float
    hi: float
    better: float | None
    off_square_deg: float

    @property
    def width(self) -> float:
        return self.hi - self.lo


def off_square_deg(T: np.ndarray, part, aligned: np.ndarray, spin_free: bool = False) -> float:
    """The angle [deg] from T's rotation to the nearest of the `aligned` orientations (square to
    the placed parts' principal axes), up to the part's symmetry (for a round part, or with
    `spin_free` for a part on a shaft it fits, `hover.on_fitting_axis`: the angle between where
    its axis points); inf where there are none."""
    if aligned is None or not len(aligned):
        return float("inf")
    axis = part.symmetry.axis if part.symmetry.kind == "continuous" else None
    if spin_free and axis is None:
        axis = part_axis(part)[1]
    if axis is not None:
        # Round about its axis, or free to turn about it: only where the axis points counts (a
        # sampled spin would leave up to half a step; a collar is clamped at any turn).
        a = np.asarray(axis, float) / np.linalg.norm(axis)
        cos = np.abs(np.asarray(aligned) @ a @ (T[:3, :3] @ a))
        return float(np.degrees(np.arccos(np.clip(cos.max(), -1.0, 1.0))))
    S = part.symmetry.transforms()[:, :3, :3]
    Rs = np.einsum("aij,sjk->asik", np.asarray(aligned), S).reshape(-1, 3, 3)
    c = (np.einsum("ij,nij->n", T[:3, :3], Rs) - 1.0) / 2.0  # trace(R_T^T R) for each R
    return float(np.degrees(np.arccos(np.clip(c.max(), -1.0, 1.0))))


def depth_interval(
    scorer: Scorer, T: np.ndarray, part, placed: list, cam: CameraSpec, cfg: SolverConfig, aligned: np.ndarray
) -> DepthInterval:
    """The `DepthInterval` of the part at T: the depths of STEPS either way along view_dir
    (within the reach: the part's and the largest placed part's sizes), each drawn for its line
    types (`Scorer.line_type_mismatch`) where the part penetrates nothing."""
    v = np.asarray(cam.view_dir, float)
    reach = part.size + max(p.size for p, _ in placed)
    clearance = cfg.clearance_px * cam.units_per_px
    cands = depth_candidates(part, T, placed, v, reach, samples=cfg.depth_samples, clearance=clearance, seed=cfg.seed)
    steps = np.asarray(STEPS) * part.size
    steps = steps[steps <= reach]
    ts = np.concatenate([-steps[::-1], [0.0], steps])
    free = np.array([any(lo - 1e-9 <= t <= hi + 1e-9 for lo, hi in cands.feasible) for t in ts])
    free[ts == 0.0] = True
    scores = np.full(len(ts), np.inf)
    for i in np.flatnonzero(free):
        scores[i] = scorer.line_type_mismatch(shifted(T, ts[i] * v)) if ts[i] != 0.0 else np.nan
    i0 = int(np.flatnonzero(ts == 0.0)[0])
    s0 = scorer.line_type_mismatch(T)
    scores[i0] = s0
    # Free depths whose line types draw alike: the drawing cannot tell them from the pick, joined
    # or not (a part may pass behind a placed one and out again with the same hidden lines).
    tied = ts[scores <= s0 + TIE]
    best = int(np.argmin(scores))
    better = float(ts[best]) if scores[best] < s0 - TIE else None
    spin_free = on_fitting_axis(part, T, placed, max(clearance, 0.02 * part.size), OFF_SQUARE_DEG)
    return DepthInterval(float(tied.min()), float(tied.max()), better, off_square_deg(T, part, aligned, spin_free))
