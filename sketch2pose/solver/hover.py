"""Exploded views: a part drawn off its seat, moved out along its own axis.

An assembly manual draws a part that is still to go in hovering over where it goes, moved out
along its insertion axis (a bolt over its hole, a bearing in front of its bore). In orthographic
projection the drawing fixes the part's position in the drawing plane, not its depth t along
view_dir v. Moved along its axis a by s (which moves its drawing as well, a not being v), the
part seats at some (t, s) where its axis runs through the seat; drawn where it is, the part's
pose is T + t v, and s is how far it hovers. T + s a + t v seats in a placed part when the
overlap profile along v at T + s a has a clean seat at t (`contact.seats`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sketch2pose.geometry.poses import shifted
from sketch2pose.solver.contact import depth_candidates, seats

SCAN_SAMPLES = 150  # surface samples per part while scanning s; the seat found is confirmed at full count
SCAN_TOLERANCE = 0.01  # the scan's overlap profile on a grid of half this many part sizes (the solver's: 0.002)


@dataclass(frozen=True)
class Hover:
    """A seat reached by moving the part along its axis.

    Attributes:
        t: the part's depth along view_dir: T + t v is where it is drawn [units].
        s: how far it hovers: T + t v + s a seats (the least |s| found) [units].
        axis: a, the unit axis in the world frame.
    """

    t: float
    s: float
    axis: np.ndarray


def _clean_seats(
    part, T: np.ndarray, placed: list, v: np.ndarray, reach: float, samples: int, clearance: float, seed: int, tolerance=None
):
    cands = depth_candidates(part, T, placed, v, reach, samples=samples, tolerance=tolerance, clearance=clearance, seed=seed)
    return [st.t for st in seats(cands, 0.05 * part.size) if st.clean]


def hover_seat(
    part, T: np.ndarray, placed: list, v: np.ndarray, axis_world: np.ndarray, reach: float,
    max_hover: float, step: float, clearance: float, samples: int, seed: int,
) -> Hover | None:  # fmt: skip
    """The smallest hover |s| <= max_hover along axis_world (both ways, every `step` [units]) at
    which the part seats cleanly in a placed part somewhere along v (scanned with SCAN_SAMPLES
    samples a part and a profile at SCAN_TOLERANCE, the seat confirmed with `samples` at the
    solver's within 5 % of the part's size of where the scan found it); None when no hover seats."""
    a = np.asarray(axis_world, float) / np.linalg.norm(axis_world)
    if abs(a @ v) > 0.98:  # along the view: the hover is not drawn, and changes nothing
        return None
    scan = np.arange(step, max_hover + step / 2, step)
    for s in (float(x) for h in scan for x in (h, -h)):
        T_s = shifted(T, s * a)
        found = _clean_seats(part, T_s, placed, v, reach, SCAN_SAMPLES, clearance, seed, SCAN_TOLERANCE * part.size)
        if not found:
            continue
        t0 = min(found, key=abs)
        sure = [t for t in _clean_seats(part, T_s, placed, v, reach, samples, clearance, seed) if abs(t - t0) <= 0.05 * part.size]
        if sure:
            return Hover(min(sure, key=lambda t: abs(t - t0)), s, a)
    return None
