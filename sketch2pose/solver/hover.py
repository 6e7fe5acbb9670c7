"""Exploded views: a part drawn off its seat, moved out along its own axis.

An assembly manual draws a part that is still to go in hovering over where it goes, moved out
along its insertion axis (a bolt over its hole, a bearing in front of its bore). In orthographic
projection the drawing fixes the part's position in the drawing plane, not its depth t along
view_dir v. Moved along its axis a by s (which moves its drawing as well, a not being v), the
part seats at some (t, s) where its axis runs through the seat; drawn where it is, the part's
pose is T + t v, and s is how far it hovers. T + s a + t v seats in a placed part when the
overlap profile along v at T + s a has a clean seat at t (`contact.seats`).

A part drawn off a part that has an axis of its own (a nut off its bolt, a pulley off its shaft,
a peg over its hole) is drawn on that axis: exploded views keep mating parts coaxial. Where the
two axes are parallel, one depth t puts the part's axis on the other's (`coaxial_depths`); other
parallel parts' axes miss it by their spacing in the drawing plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.poses import shifted
from sketch2pose.solver.contact import depth_candidates, seats
from sketch2pose.solver.mates import part_cylinders, radii_match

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


COAXIAL_ANGLE_DEG = 15.0  # axes this close in direction count as parallel [deg]: a mostly hidden part is often some degrees off


@dataclass(frozen=True)
class Coaxial:
    """A depth at which the part's axis runs along a placed part's.

    Attributes:
        t: the depth along view_dir: T + t v puts the axes on one line [units].
        miss: the distance left between the two axis lines there [units].
        partner: the placed part's name.
        fits: whether a cylinder of the part on its axis mates one of the partner's on that axis
            (a shaft and a bore of matching radii, `mates.radii_match`): the hole it goes into,
            not a bolt hole of a flange that its drawing happens to line up with.
    """

    t: float
    miss: float
    partner: str
    fits: bool = False


ROUND_RADIUS = 0.15  # a part whose largest cylinder is this wide [part sizes, radius] is round about it


def part_axis(part) -> tuple[np.ndarray, np.ndarray] | None:
    """The part's axis in its own frame, (a point [units], the unit direction): its declared
    symmetry axis (round, or n-fold with n >= 3), else the axis of its largest cylinder, through
    the largest hole in line with it (a collar's bore, a cover's hole: `geometry.cylinders`; a
    set screw spoils the symmetry, not the axis it goes on by), else a 2-fold axis, else None.
    A half turn maps any box-like shape onto itself, about axes that need not be the one it goes
    on by: a collar with a set screw has one along the screw. So a part with a 2-fold axis takes a
    cylinder's only where it is round (its largest cylinder's radius at least ROUND_RADIUS of its
    size: the collar 0.34, a saddle with bolt holes 0.04)."""
    sym = part.symmetry
    if sym.kind == "continuous" or (sym.kind != "none" and sym.n >= 3):
        a = np.asarray(sym.axis, float)
        return np.asarray(sym.origin, float), a / np.linalg.norm(a)
    cylinders = part_cylinders(part)
    if cylinders and (sym.kind == "none" or cylinders[0].radius >= ROUND_RADIUS * part.size):
        # The largest hole in line with the largest cylinder is where the part goes on: a
        # collar's outside is fitted off-centre by its set-screw boss, its bore is not.
        c0 = cylinders[0]
        bore = next((c for c in cylinders if c.hole and _on_line(c.point, c.axis, c0.point, c0.axis, 0.1 * c0.radius)), c0)
        return bore.point, bore.axis
    if sym.kind != "none":
        a = np.asarray(sym.axis, float)
        return np.asarray(sym.origin, float), a / np.linalg.norm(a)
    return None


def axis_line(part, T_world_part: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The part's axis (`part_axis`, which it must have) in the world: (a point [units], the unit direction)."""
    o, a = part_axis(part)
    return T_world_part[:3, :3] @ o + T_world_part[:3, 3], T_world_part[:3, :3] @ a


def placed_axes(placed: list) -> list[tuple[str, np.ndarray, np.ndarray, tuple]]:
    """(name, point, unit direction, cylinders) in the world of the placed parts' axes: each one's
    declared symmetry axis and the axes of its cylinders (a pin of a base without a symmetry), one
    per line (within 2 deg and a hundredth of the part's size: a bolt's shank and head are one
    axis); cylinders: (radius [units], hole) of the part's cylinders on that line."""
    out: list[tuple[str, np.ndarray, np.ndarray, list]] = []
    for q, T_q in placed:
        cylinders = [c.moved(T_q) for c in part_cylinders(q)]
        lines = [axis_line(q, T_q)] if q.symmetry.kind != "none" else []
        lines += [(c.point, c.axis) for c in cylinders]
        for o, a in lines:
            on = [(c.radius, c.hole) for c in cylinders if _on_line(c.point, c.axis, o, a, max(0.01 * q.size, 0.1 * c.radius))]
            for _, o2, a2, on2 in out:
                if _on_line(o, a, o2, a2, 0.01 * q.size):
                    on2.extend(on)  # one line: the first part named on it, every part's cylinders
                    break
            else:
                out.append((q.name, o, a, on))
    return [(name, o, a, tuple(on)) for name, o, a, on in out]


def _on_line(p: np.ndarray, d: np.ndarray, o: np.ndarray, a: np.ndarray, tolerance: float, angle_deg: float = 2.0) -> bool:
    """Whether the line through p along d lies on the line (o, a) (unit directions): parallel
    within angle_deg [deg], p within `tolerance` [units] of the line."""
    if abs(float(d @ a)) < np.cos(np.radians(angle_deg)):
        return False
    w = p - o
    return float(np.linalg.norm(w - (w @ a) * a)) <= tolerance


def _own_cylinders(part) -> list[tuple[float, bool]]:
    """(radius [units], hole) of the part's cylinders on its own axis (`part_axis`)."""
    o, a = part_axis(part)
    cylinders = part_cylinders(part)
    r0 = max((c.radius for c in cylinders), default=0.0)
    return [(c.radius, c.hole) for c in cylinders if _on_line(c.point, c.axis, o, a, max(0.01 * part.size, 0.1 * r0))]


def _fits(own: list[tuple[float, bool]], theirs: tuple) -> bool:
    return any(h1 != h2 and radii_match(r1, r2) for r1, h1 in own for r2, h2 in theirs)


def coaxial_depths(part, T: np.ndarray, placed: list, v: np.ndarray, tolerance: float, per_partner: bool = True) -> list[Coaxial]:
    """The depths t along v at which the part's axis lies on a placed part's axis, axes it fits
    first (`Coaxial.fits`), then nearest miss: for each placed part's axis (`placed_axes`)
    parallel to the part's (within COAXIAL_ANGLE_DEG), with P = I - a a^T projecting square to
    its axis a and w the offset of the two axes' points, t = -(P v . P w) / |P v|^2 minimises the
    miss |P (w + t v)|, kept where the miss is at most `tolerance` [units], one per partner (the
    first in that order: a flange's bore and a bolt hole seen in line along v give two depths;
    `per_partner` False: every axis line). None where the axes run along v (then depth moves
    neither)."""
    o_m, a_m = axis_line(part, T)
    own = _own_cylinders(part)
    out = []
    for name, o_q, a_q, theirs in placed_axes(placed):
        if abs(a_m @ a_q) < np.cos(np.radians(COAXIAL_ANGLE_DEG)):
            continue
        P = np.eye(3) - np.outer(a_q, a_q)
        Pv, Pw = P @ v, P @ (o_m - o_q)
        if Pv @ Pv < 1e-6:
            continue
        t = -float(Pv @ Pw) / float(Pv @ Pv)
        miss = float(np.linalg.norm(Pw + t * Pv))
        if miss <= tolerance:
            out.append(Coaxial(t, miss, name, _fits(own, theirs)))
    out.sort(key=lambda c: (not c.fits, c.miss))
    if not per_partner:
        return out
    best: dict[str, Coaxial] = {}
    for c in out:
        best.setdefault(c.partner, c)  # a partner's axes on other lines (its pins) give one depth each; its first
    return sorted(best.values(), key=lambda c: (not c.fits, c.miss))


def on_fitting_axis(part, T: np.ndarray, placed: list, tolerance: float, angle_deg: float) -> bool:
    """Whether the part's axis at T lies on a placed part's axis that it fits (`Coaxial.fits`):
    parallel within angle_deg [deg], each line within `tolerance` [units] of the other at the
    part's axis point. A collar on its shaft: its turn about that axis is free."""
    if part_axis(part) is None:
        return False
    o_m, a_m = axis_line(part, T)
    own = _own_cylinders(part)
    return any(
        _fits(own, theirs) and _on_line(o_m, a_m, o_q, a_q, tolerance, angle_deg) for _, o_q, a_q, theirs in placed_axes(placed)
    )


CROSSING_DEG = (3.0, 30.0)  # a part's axis this far off a placed one's [deg] is tilted, not parallel


def crossing_depths(part, T: np.ndarray, placed: list, v: np.ndarray) -> list[Coaxial]:
    """The depths t along v at which the part's axis, tilted off a placed part's axis that it fits
    (`Coaxial.fits`; by CROSSING_DEG), crosses that axis within half the part's size of its centre:
    a part drawn tilted over its hole, on its way in. With n = a_m x a_q / |a_m x a_q| the normal
    of both axes, the lines' distance |(w + t v) . n| (w the offset of their points) is 0 at
    t = -(w . n) / (v . n); none where |v . n| < 0.1 (seen nearly along their common plane, depth
    hardly moves the distance). Nearest crossing to the part's centre first; miss 0."""
    o_m, a_m = axis_line(part, T)
    own = _own_cylinders(part)
    c_m = T[:3, :3] @ part.centre + T[:3, 3]
    lo, hi = (np.cos(np.radians(d)) for d in CROSSING_DEG)
    out: list[tuple[float, Coaxial]] = []
    for name, o_q, a_q, theirs in placed_axes(placed):
        cos = abs(float(a_m @ a_q))
        if not (hi <= cos <= lo) or not _fits(own, theirs):
            continue
        n = np.cross(a_m, a_q)
        n /= np.linalg.norm(n)
        if abs(float(v @ n)) < 0.1:
            continue
        t = -float((o_m - o_q) @ n) / float(v @ n)
        # Where the lines cross: o_m + t v + s a_m = o_q + r a_q, solved for (s, r) in least squares.
        (s, _), *_ = np.linalg.lstsq(np.stack([a_m, -a_q], axis=1), o_q - o_m - t * v, rcond=None)
        off = abs(float((o_m + s * a_m - c_m) @ a_m))
        if off <= 0.5 * part.size:
            out.append((off, Coaxial(t, 0.0, name, True)))
    return [c for _, c in sorted(out, key=lambda x: x[0])]


AXIS_START_DEG = 45.0  # a placed part's axis this far from the part's is tried as its own [deg]


def axis_starts(part, T: np.ndarray, placed: list, v: np.ndarray, reach: float) -> list[tuple[str, np.ndarray]]:
    """Poses of the part on a placed part's axis: turned so that its axis runs along the other's
    (the least turn, at most AXIS_START_DEG) and its axis point moved to the nearest point of that
    axis, for each placed part whose axis, seen along v, passes within `reach` [units] of the
    part's axis point: starts for a mostly hidden part whose drawing leaves its tilt toward the
    viewer loose. (partner name, pose); coaxial partners give one."""
    o_m, a_m = axis_line(part, T)
    o_p = part_axis(part)[0]
    out: list[tuple[str, np.ndarray]] = []
    for name, o_q, a_q, _ in placed_axes(placed):
        a_q = a_q if a_q @ a_m >= 0 else -a_q
        cos = float(np.clip(a_q @ a_m, -1.0, 1.0))
        # Seen along v: the offset of the axis point from the partner's axis line, in the drawing plane.
        P = np.eye(3) - np.outer(v, v)
        d2, w2 = P @ a_q, P @ (o_m - o_q)
        miss = float(np.linalg.norm(w2 - (w2 @ d2) / max(d2 @ d2, 1e-12) * d2)) if d2 @ d2 > 1e-6 else float(np.linalg.norm(w2))
        if np.degrees(np.arccos(cos)) > AXIS_START_DEG or miss > reach:
            continue
        axis = np.cross(a_m, a_q)
        angle = float(np.arctan2(np.linalg.norm(axis), cos))
        R = Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix() if angle > 1e-9 else np.eye(3)
        R_new = R @ T[:3, :3]
        if any(np.linalg.norm(R_new - Tp[:3, :3]) < 1e-3 for _, Tp in out):
            continue
        # On the partner's axis (the nearest point of it): only the slide along it is left open.
        o_new = o_q + ((o_m - o_q) @ a_q) * a_q
        T_new = np.eye(4)
        T_new[:3, :3] = R_new
        T_new[:3, 3] = o_new - R_new @ o_p
        out.append((name, T_new))
    return out


def _clean_seats(
    part, T: np.ndarray, placed: list, v: np.ndarray, reach: float, samples: int, clearance: float, seed: int, tolerance=None
):
    cands = depth_candidates(part, T, placed, v, reach, samples=samples, tolerance=tolerance, clearance=clearance, seed=seed)
    return [st.t for st in seats(cands, 0.05 * part.size) if st.clean]


def hover_seat(
    part, T: np.ndarray, placed: list, v: np.ndarray, axis_world, reach: float,
    max_hover: float, step: float, clearance: float, samples: int, seed: int,
) -> Hover | None:  # fmt: skip
    """The smallest hover |s| <= max_hover along axis_world (a unit vector, or several: the
    nearest seat along any of them, all scanned together so that a direction with no seat costs
    no more than the one that has it), both ways, every `step` [units], at which the part seats
    cleanly in a placed part somewhere along v (scanned with SCAN_SAMPLES samples a part and a
    profile at SCAN_TOLERANCE, the seat confirmed with `samples` at the solver's within 5 % of the
    part's size of where the scan found it); None when no hover seats."""
    axes = np.atleast_2d(np.asarray(axis_world, float))
    axes = [a / np.linalg.norm(a) for a in axes]
    axes = [a for a in axes if abs(a @ v) <= 0.98]  # along the view: the hover is not drawn, and changes nothing
    scan = np.arange(step, max_hover + step / 2, step)
    for s, a in ((float(x), a) for h in scan for a in axes for x in (h, -h)):
        T_s = shifted(T, s * a)
        found = _clean_seats(part, T_s, placed, v, reach, SCAN_SAMPLES, clearance, seed, SCAN_TOLERANCE * part.size)
        if not found:
            continue
        t0 = min(found, key=abs)
        sure = [t for t in _clean_seats(part, T_s, placed, v, reach, samples, clearance, seed) if abs(t - t0) <= 0.05 * part.size]
        if sure:
            return Hover(min(sure, key=lambda t: abs(t - t0)), s, a)
    return None
