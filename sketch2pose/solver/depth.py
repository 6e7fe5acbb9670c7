"""Depth along view_dir: seats, contacts and hidden lines; mirror twins; seat before shape."""

from __future__ import annotations

import logging
import weakref

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.mirrors import Mirror, mirror_planes
from sketch2pose.geometry.poses import pose_about_centre, rotation_error_deg, shifted
from sketch2pose.solver.coarse import distinct_rotations
from sketch2pose.solver.config import SolverConfig
from sketch2pose.solver.contact import depth_candidates, seats, touching
from sketch2pose.solver.decisions import Depth
from sketch2pose.solver.hover import axis_line, coaxial_depths, crossing_depths, hover_seat, part_axis
from sketch2pose.solver.refine import refine
from sketch2pose.solver.scoring import Scorer

log = logging.getLogger(__name__)

# Per mesh object (weak keys: they go with the mesh; an id() could be a freed mesh's, reused by
# another part's in a batch or benchmark), per symmetry, centre and tolerance.
_MIRRORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def mirror_symmetries(part, tolerance: float = 0.005) -> list[Mirror]:
    """The part's mirror planes (`geometry.mirrors.mirror_planes` on its physics mesh), found
    once per mesh, symmetry and centre."""
    found = _MIRRORS.setdefault(part.mesh, {})
    key = (part.symmetry, tuple(np.round(np.asarray(part.centre, float), 9)), tolerance)
    if key not in found:
        found[key] = mirror_planes(part.physics_mesh(5000), part.symmetry, part.centre, tolerance)
    return found[key]


def mirror_twins(T: np.ndarray, part, view_dir: np.ndarray) -> list[np.ndarray]:
    """Poses that draw the same wireframe as T: reflected through the drawing plane (through a
    point of the part's mirror plane) and back onto the part by that plane's reflection S about
    its point o: R' = M R S with M = I - 2 v v^T, o kept where T puts it; one of each set that the
    part's symmetry rotations map onto each other. Only their hidden lines differ."""
    v = np.asarray(view_dir, float)
    M = np.eye(3) - 2.0 * np.outer(v, v)
    mirrors = mirror_symmetries(part)
    Rs = np.asarray([M @ T[:3, :3] @ m.S for m in mirrors]).reshape(-1, 3, 3)
    # Twins that one of the part's symmetry rotations maps onto each other are one pose (the two
    # mirror planes through a round part's axis give the same twin): settled once.
    sym = part.symmetry.transforms(36)[:, :3, :3]
    out: list[np.ndarray] = []
    for R, m in zip(Rs, mirrors):
        if len(distinct_rotations(R[None], sym, 0.5, np.asarray([Q[:3, :3] for Q in out]).reshape(-1, 3, 3))) == 0:
            continue
        out.append(pose_about_centre(m.origin, R, T[:3, :3] @ m.origin + T[:3, 3]))
    return out


def settle_depth(
    scorer: Scorer, T: np.ndarray, part, placed: list, cam: CameraSpec, cfg: SolverConfig, hover: bool = False
) -> Depth:
    """Depth along view_dir by what an assembly means (see the module docstring), in order:
    seats first (a V-shaped dip of the overlap profile: the part fits into another; a clean one,
    free of penetration, is taken at once; one that still overlaps, as a pose a fraction of a
    degree off does in a tight socket, only when the hidden lines agree with it as well as with the
    best contact: such dips also occur where parts pass through each other), else contacts (the
    ends of the penetration-free intervals: the part touches a placed part); the sketch's hidden
    lines choose among several, ties going to the depth nearest the placed parts; with no contact
    in reach, the hidden lines alone along a depth grid. Returns the `Depth` (the pose, the rule's
    kind and text, the number of candidates and the spread of the depths the evidence could not
    tell apart [units]).
    With `hover`, a part with an axis (`hover.part_axis`) whose depth the drawing leaves open and that has no
    clean seat along v is put where its axis lies on a placed part's (`solver.hover.coaxial_depths`),
    else, if it seats nowhere, searched for a seat it hovers off along its axis (`hover_seat`):
    an exploded view; either taken where its hidden lines agree with it as well as with the best
    candidate and it penetrates nothing."""
    v = np.asarray(cam.view_dir, float)
    if not placed:
        return Depth(T, "first", "none (first part: nothing to rest on; depth kept)", 0, float("inf"))
    reach = part.size + max(p.size for p, _ in placed)
    clearance = cfg.clearance_px * cam.units_per_px
    cands = depth_candidates(part, T, placed, v, reach, samples=cfg.depth_samples, clearance=clearance, seed=cfg.seed)
    found = [st for st in seats(cands, 0.05 * part.size) if st.overlap <= LOOSE_SEAT_MAX * part.size]
    clean = [st.t for st in found if st.clean]
    loose = [st.t for st in found if not st.clean]
    contacts = [float(t) for t in cands.contacts]
    overlap = max((st.overlap for st in found if not st.clean), default=0.0)
    seat_rule = f"{CLEAN_SEAT}{clearance:.2f} {part.units})"
    loose_rule = f"seat (mean overlap {overlap:.2f} {part.units} left: pose slightly off"
    if clean:
        ts, kind, rule = clean, "clean seat", seat_rule
    elif loose and contacts:
        scores = np.asarray([scorer.line_type_mismatch(shifted(T, t * v)) for t in loose + contacts])
        # Lines drawn far thicker than ours merge dashes into solid lines: their line types are
        # weak evidence then, and refute a seat only by a wide margin.
        refute = THICK_REFUTE if scorer.floor.line_width_px > THICK * scorer.width else 0.005
        if scores[: len(loose)].min() <= scores[len(loose) :].min() + refute:
            ts, kind, rule = loose, "loose seat", loose_rule + "; confirmed by hidden lines)"
        else:
            ts, kind, rule = contacts, "contact", "contact (a seat found was refuted by the hidden lines)"
    elif loose:
        ts, kind, rule = loose, "loose seat", loose_rule + ")"
    elif contacts:
        ts, kind, rule = contacts, "contact", "contact"
    else:
        ts = list(np.linspace(-reach, reach, 41))
        kind, rule = "hidden lines", "hidden lines (no contact within reach)"
    ts_a = np.asarray(ts)
    if len(ts) > 1:
        scores = np.asarray([scorer.line_type_mismatch(shifted(T, t * v)) for t in ts])
        tie = scores <= scores.min() + 0.01
        # Still tied: the depth closest to the placed parts (an assembly is compact).
        centre = np.mean([Tp[:3, :3] @ p.centre + Tp[:3, 3] for p, Tp in placed], axis=0)
        c0 = T[:3, :3] @ part.centre + T[:3, 3]
        gap = np.abs((c0 - centre) @ v + ts_a)
        best = int(np.flatnonzero(tie)[np.argmin(gap[tie])])
        rule += f"; hidden lines chose among {len(ts)} ({int(tie.sum())} tied)"
    else:
        tie, best = np.ones(1, bool), 0
    spread = float(ts_a[tie].max() - ts_a[tie].min())
    open_depth = hover and not clean and spread > UNDETERMINED_DEPTH * part.size and part_axis(part) is not None
    if open_depth and cfg.coaxial:
        # The drawing leaves the depth open: an exploded view draws a part on the axis of the part
        # it goes onto, where it does not penetrate anything.
        slack = 0.01 * part.size
        for c in coaxial_depths(part, T, placed, v, max(2 * clearance, 0.02 * part.size)):
            free = any(lo - slack <= c.t <= hi + slack for lo, hi in cands.feasible)
            how = "free" if free else "penetrates"
            log.debug("%s on the axis of %s at t %.2f (miss %.2f): %s", part.name, c.partner, c.t, c.miss, how)
            if not free:
                continue
            T_c = shifted(T, c.t * v)
            if scorer.line_type_mismatch(T_c) <= scores.min() + 0.01:
                rule = f"coaxial with {c.partner} (axes {c.miss:.2f} {part.units} apart: an exploded view)"
                return Depth(T_c, "coaxial", rule, 1, coaxial_doubt(c, part, T, placed, v, cands, cam, spread), c.partner)
    if hover and not clean and (open_depth or kind == "loose seat") and part_axis(part) is not None:
        # Drawn tilted over a hole it fits: on its way in, its axis through the hole's (a seat
        # with overlap left, as a tilted part finds on any rim, is no better a reading).
        slack = 0.01 * part.size
        taken = scorer.line_type_mismatch(shifted(T, float(ts[best]) * v))
        for c in crossing_depths(part, T, placed, v):
            free = any(lo - slack <= c.t <= hi + slack for lo, hi in cands.feasible)
            log.debug("%s tilted over %s, axes crossing at t %.2f: %s", part.name, c.partner, c.t, free)
            if not free:
                continue
            T_c = shifted(T, c.t * v)
            if scorer.line_type_mismatch(T_c) <= taken + 0.01:
                rule = f"tilted over {c.partner}, its axis through the axis it fits (an exploded view)"
                return Depth(T_c, "crossing", rule, 1, max(spread, abs(c.t - float(ts[best]))), c.partner)
    if open_depth and not found and cfg.max_hover > 0:
        # The drawing leaves the depth open and the part fits nowhere along the view: an exploded
        # view may draw it off its seat along its axis.
        h = hover_seat(part, T, placed, v, axis_line(part, T)[1], reach,
                       cfg.max_hover * part.size, max(clearance, 0.02 * part.size), clearance, cfg.depth_samples,
                       cfg.seed)  # fmt: skip
        if h is not None:
            T_h = shifted(T, h.t * v)
            if scorer.line_type_mismatch(T_h) <= scores.min() + 0.01:
                rule = f"hovering {abs(h.s):.1f} {part.units} (or more) off a clean seat along its axis (an exploded view)"
                # The smallest hover that seats is a convention, not what the drawing shows: the
                # depths its hidden lines could not tell apart stay the step's doubt.
                return Depth(T_h, "hovering", rule, 1, spread)
    t_best = float(ts[best])
    if clearance > 0 and kind in ("contact", "clean seat", "loose seat"):
        # Found with the clearance (so that a pose a little off still fits), placed without it:
        # the clearance would leave the part in the other by up to its width, or a tight fit's V
        # off its bottom by as much.
        exact = depth_candidates(part, T, placed, v, reach, samples=cfg.depth_samples, clearance=0.0, seed=cfg.seed)
        if kind in ("clean seat", "contact"):
            t_fit, how = touching(cands, exact, t_best, 0.05 * part.size)
        else:
            dips = [st.t for st in seats(exact, 0.05 * part.size) if abs(st.t - t_best) <= 0.05 * part.size]
            t_fit = min(dips, key=lambda x: abs(x - t_best)) if dips else t_best
            how = "the bottom of the same seat" if dips else ""
        if how:
            rule += f"; without the clearance at {how}: moved {t_fit - t_best:+.2f} {part.units}"
        t_best = t_fit
    T_out = T.copy()
    T_out[:3, 3] += t_best * v
    return Depth(T_out, kind, rule, len(ts), spread)


# A loose seat is a pose a fraction of a degree off in a tight fit: every one in the benchmarks
# leaves a mean penetration under 0.002 part sizes (0.15 mm on an 81 mm shaft). A V in the overlap
# profile with more left is two parts passing through each other where their faces line up (the
# gearbox's housing sunk into its base plate, its foot level with the plate: 0.005-0.006), no seat.
LOOSE_SEAT_MAX = 0.004  # [part sizes]
THICK = 2.0  # a sketch whose lines are this many times our width or more is drawn thick
THICK_REFUTE = 0.05  # how much better a contact's line types must be to refute a seat in a thick sketch
GENERIC_PX = 1.5  # a part's axis drawn this close [px] to a placed part's lies on it, where no other axis is drawn there


def coaxial_doubt(c, part, T: np.ndarray, placed: list, v: np.ndarray, cands, cam: CameraSpec, spread: float) -> float:
    """The doubt [units] left by putting the part on a placed part's axis (`Coaxial` c): the
    drawing decides it, by the generic-view reading (two axes drawn on one line lie on one line,
    or the drawing would be a coincidence), where its axis is drawn within GENERIC_PX of that
    axis and of no other placed axis at another free depth (a square hole pattern seen
    isometrically lines up with its shaft); 0 then. Otherwise the exploded-view rule, a
    convention, picked among the depths the hidden lines tied: their `spread`, or the farthest
    other axis's depth."""
    near = GENERIC_PX * cam.units_per_px
    if c.miss > near:
        return spread
    slack = 0.01 * part.size
    others = [
        o.t
        for o in coaxial_depths(part, T, placed, v, near, per_partner=False)
        if abs(o.t - c.t) > UNDETERMINED_DEPTH * part.size and any(lo - slack <= o.t <= hi + slack for lo, hi in cands.feasible)
    ]
    return max((abs(t - c.t) for t in others), default=0.0)


CLEAN_SEAT = "seat (clearance "
UNDETERMINED_DEPTH = 0.05  # depths this far apart [part sizes] that explain the drawing alike: a guess


def choose_twin(options: list[tuple[float, Depth, bool]], margin: float) -> tuple[Depth, bool, str]:
    """The pose among a pose and its mirror twins, each (line-type mismatch, Depth, is_twin): a
    twin must draw its hidden lines better by `margin` (those of other CAD programs differ in
    detail); where they cannot tell the poses apart within it (a part drawn all hidden, inside a
    housing), the one that fits the placed parts best (`Depth.fit_rank`: seat before shape).
    Returns (the Depth taken, whether it is a twin, what decided)."""

    def cost(o):
        return o[0] + (margin if o[2] else 0.0)

    best = min(options, key=cost)
    lowest = min(x[0] for x in options)
    tied = [o for o in options if o[0] <= best[0] + margin and (not o[2] or o[0] <= lowest + margin)]
    fitting = min(tied, key=lambda o: (o[1].fit_rank, cost(o)))
    if fitting[1].fit_rank < best[1].fit_rank:
        return fitting[1], fitting[2], "its fit to the placed parts, the hidden lines tied"
    return best[1], best[2], "hidden lines"


UNPOLISHED_MARGIN_PX = 1.0


BETTER_PX = 0.05  # an alternative drawing this much better than the best-drawn pose replaces it [px]


def prefer_seated(
    scorer: Scorer, d_best: float, best: Depth, others: list, part, placed: list, cam: CameraSpec, cfg: SolverConfig
) -> Depth:
    """Among poses the drawing hardly tells apart (a leg the right way up or upside down, where
    only a small tenon differs), the one that seats in a placed part is what the assembly means:
    the best-drawn pose only touching (or seating with overlap left) is replaced by another
    candidate of a different orientation within `seat_margin_px` that, polished, still draws
    within the margin and seats better (cleanly; or at all where the best one only touches). One
    that draws better by over BETTER_PX becomes the best on the way (its polish found what the
    best one's missed: a hole block upside down, 0.49 against 0.15 px). `d_best` is the best
    pose's drawing distance [px], `others` the other candidates (distance, T)."""
    T_best = best.T
    found = best  # what is returned: the best pose, or an alternative that draws clearly better
    tried: list[np.ndarray] = [T_best[:3, :3]]
    # The best pose turned end over end about its own axes (through its centre) draws nearly the
    # same outline: those flips are candidates too, polished like the others.
    c = T_best[:3, :3] @ part.centre + T_best[:3, 3]
    flips = []
    for axis in np.eye(3):
        R = T_best[:3, :3] @ Rotation.from_rotvec(np.pi * axis).as_matrix()
        T_f = np.eye(4)
        T_f[:3, :3], T_f[:3, 3] = R, c - R @ part.centre
        flips.append((scorer(T_f), T_f))
    # Tilted toward or away from the viewer (about the drawing plane's axes) the outline hardly
    # changes either, so the polish may stop a few degrees off, where the part cannot seat.
    for axis in (cam.screen_right, cam.screen_up):
        for sign in (-1.0, 1.0):
            R = Rotation.from_rotvec(np.radians(6.0) * sign * np.asarray(axis, float)).as_matrix() @ T_best[:3, :3]
            T_f = np.eye(4)
            T_f[:3, :3], T_f[:3, 3] = R, c - R @ part.centre
            flips.append((scorer(T_f), T_f))
    # The turned and tilted best pose first (what the drawing cannot tell apart), then the others.
    near = [(d, T, UNPOLISHED_MARGIN_PX if k < 3 else cfg.seat_margin_px) for k, (d, T) in enumerate(flips)]
    for d, T, margin in [*sorted(near, key=lambda x: x[0]), *((d, T, cfg.seat_margin_px) for d, T in others)]:
        # Unpolished, a part turned end over end may draw up to a pixel worse (it turns about its
        # box centre, not where it would seat): its margin applies once it is polished.
        if d > d_best + margin or min(rotation_error_deg(T[:3, :3], R) for R in tried) < 3.0:
            continue
        if len(tried) > 5:  # the render budget: five alternatives polished at most
            break
        tried.append(T[:3, :3])
        d, T = refine(scorer, T, part, cam, cfg, 0.5)
        if d > d_best + cfg.seat_margin_px:
            log.info("seat alternative: polished to %.3f px, beyond the margin", d)
            continue
        alt = settle_depth(scorer, T, part, placed, cam, cfg)
        log.info("seat alternative: %.3f px, %s", d, alt.text)
        if alt.kind == "clean seat" or (alt.seated and not best.seated):
            how = "seated with overlap" if best.seated else "only touched"
            return alt.noted(f"; seated orientation chosen over the best-drawn one ({d - d_best:+.3f} px), which {how}")
        if d < d_best - BETTER_PX:
            # Turned end over end, the pose draws clearly better: the polish of the best had
            # stopped on a look-alike. It is the pose from now on (a later one may still seat).
            found = alt.noted(f"; turned orientation chosen: draws {d_best:.3f} -> {d:.3f} px")
            d_best = d
    return found
