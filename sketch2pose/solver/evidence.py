"""Acceptance by evidence: does a step's final drawing explain its sketch within the sketch's noise?

A step's pose is accepted (`ok`) only when its drawing explains the sketch both ways, per region:
  - the moved part's drawn lines that the sketch lacks (`missing`), and
  - the sketch's lines near the moved part that no part's drawing explains (`unexplained`),
each measured on centre lines (one pixel wide, so that line width does not count) against a
tolerance band, and each compared with the sketch's own noise floor: how well the placed parts,
whose poses are known, explain their own lines in this sketch (`NoiseFloor`). Another program's
drawing (TechDraw's tessellation, its dash phase, a scan) leaves the placed parts' lines a little
off too: what they show is what "explained" can mean for this sketch.

The one margin function is `explains(value, floor, margin)`; the thresholds are declared once here.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import cv2
import numpy as np

from sketch2pose.drawing.distance import distance_to_lines
from sketch2pose.drawing.sketch import skeleton

MISSING_MARGIN = 0.06  # share of the part's lines that may be off the sketch beyond the floor's
UNEXPLAINED_MARGIN = 0.06  # share (of the part's drawn length) of nearby sketch lines left unexplained beyond the floor's
FLOOR_CAP = 0.4  # a floor above this: the placed parts do not explain their own lines (camera, crop)
MARGINAL = 0.5  # explained, but past this share of a margin: the ladder looks one rung further
CLEARLY = 0.02  # a rung's pose replaces an explained one where it leaves this much less unexplained
REGION_MIN = 0.04  # a region of unexplained lines this long [share of the part's drawn length] is marked
REGION_MAX = 0.12  # a single region this long [share of the part's drawn length] fails the step
NEAR = 0.25  # the sketch is read within the part's drawn box grown by this share of its size (at least 8 px)


def explains(value: float, floor: float, margin: float) -> bool:
    """Whether a measured share of unexplained lines is within the sketch's own noise:

        value <= floor + margin,

    with `floor` the share the placed parts (poses known) leave unexplained of their own lines
    in the same sketch (0 where nothing is placed) and `margin` the share a right pose may add
    (another program's edges end, join and dash differently from ours)."""
    return bool(value <= floor + margin)


def tolerance_px(line_width_px: float, dash_off_px: float) -> float:
    """How far [px] a centre-line pixel may lie from the other drawing's centre lines and count
    as explained: half the sketch's line width plus a pixel (a redrawn line moves by up to one),
    and at least half a dash gap plus a pixel (dashes start where each program's edge chain
    does), never under 2 px."""
    return max(2.0, 0.5 * line_width_px + 1.0, 0.5 * dash_off_px + 1.0)


def line_width(raw: np.ndarray) -> float:
    """The sketch's mean line width [px]: its line area over its centre-line length."""
    raw = np.asarray(raw, bool)
    n = int(skeleton(raw).sum())
    return float(raw.sum() / n) if n else 0.0


@dataclass(frozen=True)
class NoiseFloor:
    """How well the placed parts (poses known) explain their own lines in this sketch.

    Attributes:
        tolerance_px: the band within which a centre-line pixel counts as explained [px].
        line_width_px: the sketch's mean line width [px].
        placed_missing: share of the placed parts' centre-line pixels farther than the band from
            the sketch's (0 where nothing is placed).
        placed_mean_px: their mean distance to the sketch's centre lines [px] (0 where nothing is placed).
        placed_px: their centre-line pixels counted.
    """

    tolerance_px: float
    line_width_px: float
    placed_missing: float = 0.0
    placed_mean_px: float = 0.0
    placed_px: int = 0

    @property
    def share(self) -> float:
        """The floor `explains` compares with: the placed parts' missing share."""
        return self.placed_missing


@dataclass(frozen=True)
class Region:
    """A connected stretch of lines one drawing has and the other lacks; box [px] (x0, y0, x1, y1)."""

    kind: str  # "unexplained" (sketch lines no part explains) or "missing" (drawn lines the sketch lacks)
    box: tuple[int, int, int, int]
    length_px: int


@dataclass(frozen=True)
class Evidence:
    """What the final drawing of a step says about its sketch (shares of the part's drawn length).

    Attributes:
        missing: share of the moved part's drawn centre-line pixels farther than the band from
            the sketch's lines.
        unexplained: sketch centre-line pixels near the part that no part's drawing comes within
            the band of, over the part's drawn centre-line pixels.
        mean_px: mean distance [px] of the part's drawn centre lines to the sketch's (each
            distance capped at 4 bands: a line far off counts as far, not as its distance); for
            the record, not the verdict: a mostly hidden part's dashes, whose phase each program
            starts where its edge chain does, lie a pixel or more off where right.
        part_px: the moved part's drawn centre-line pixels.
        floor: the sketch's noise floor.
        regions: the stretches of lines marked (unexplained and missing), longest first.
        explained: `explains` both ways (`missing` against the floor's share, `unexplained`
            against `unexplained_floor`), no region longer than REGION_MAX of the part's length
            (an unexplained one: nor than any left elsewhere), the floor under FLOOR_CAP.
        why: what failed ("" when explained).
        unexplained_floor: the `unexplained` that noise alone would leave near the part: the
            share of the sketch's lines away from it that nothing explains, times its lines near
            it, over the part's drawn length.
        hidden_lines: whether the drawing compared had hidden lines (the sketch's style).
        on_placed: share of the part's drawn centre-line pixels within the band of a placed
            part's line: near 1, the part draws only lines the placed parts draw already (an
            insert flush in one of several like pockets), and its drawing cannot say where it is.
    """

    missing: float
    unexplained: float
    mean_px: float
    part_px: int
    floor: NoiseFloor
    regions: tuple[Region, ...] = field(default_factory=tuple)
    explained: bool = True
    why: str = ""
    unexplained_floor: float = 0.0
    hidden_lines: bool = True
    on_placed: float = 0.0

    @property
    def left(self) -> float:
        """The share left unexplained both ways: missing + unexplained."""
        return self.missing + self.unexplained

    @property
    def marginal(self) -> bool:
        """Explained, but with over MARGINAL of a margin used: a wider search may explain it clearly better."""
        over_missing = self.missing > self.floor.share + MARGINAL * MISSING_MARGIN
        return over_missing or self.unexplained > self.unexplained_floor + MARGINAL * UNEXPLAINED_MARGIN

    def to_json(self) -> dict:
        d = asdict(self)
        d["regions"] = [asdict(r) for r in self.regions]
        return d


def noise_floor(sketch_centre: np.ndarray, placed_centre: np.ndarray | None, width_px: float, dash_off_px: float) -> NoiseFloor:
    """The sketch's `NoiseFloor` from the placed parts' centre lines (None: nothing placed)."""
    tol = tolerance_px(width_px, dash_off_px)
    if placed_centre is None or not placed_centre.any():
        return NoiseFloor(tol, width_px)
    d = distance_to_lines(sketch_centre)[placed_centre]
    return NoiseFloor(tol, width_px, float((d > tol).mean()), float(np.minimum(d, 4 * tol).mean()), len(d))


def near_box(lines: np.ndarray, grow: float = NEAR) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1) [px] of the lines' box grown by `grow` of its size (at least 8 px), or None."""
    rows, cols = np.nonzero(lines)
    if len(rows) == 0:
        return None
    h, w = lines.shape
    m = max(8, int(grow * max(np.ptp(rows), np.ptp(cols))))
    return max(0, cols.min() - m), max(0, rows.min() - m), min(w, cols.max() + m + 1), min(h, rows.max() + m + 1)


def regions(mask: np.ndarray, kind: str, join_px: float, min_px: int) -> list[Region]:
    """Connected stretches of `mask` (pixels joined across gaps of up to `join_px`), each at least `min_px` long."""
    k = max(1, round(join_px))
    grown = cv2.dilate(mask.astype(np.uint8), np.ones((2 * k + 1, 2 * k + 1), np.uint8))
    n, labels = cv2.connectedComponents(grown, connectivity=8)
    out = []
    lab = labels[mask]
    counts = np.bincount(lab, minlength=n)
    rows, cols = np.nonzero(mask)
    for i in np.flatnonzero(counts >= max(min_px, 1)):
        if i == 0:
            continue
        sel = lab == i
        r, c = rows[sel], cols[sel]
        out.append(Region(kind, (int(c.min()), int(r.min()), int(c.max()) + 1, int(r.max()) + 1), int(counts[i])))
    return sorted(out, key=lambda g: -g.length_px)


def evidence(
    sketch_centre: np.ndarray,
    drawn_centre: np.ndarray,
    moved_centre: np.ndarray,
    floor: NoiseFloor,
    placed_centre: np.ndarray | None = None,
) -> Evidence:
    """The `Evidence` of a drawing (all parts' centre lines, and the moved part's) against the
    sketch's centre lines, all (H, W) bool of one shape. With `placed_centre` (the placed parts'
    drawn centre lines), a sketch line left unexplained nearer a placed part's line than the
    moved part's, within 3 bands of it, is that part's drawn another way (a groove drawn as two
    lines), not the moved part's doing."""
    tol = floor.tolerance_px
    n = int(moved_centre.sum())
    if n == 0:
        return Evidence(1.0, 1.0, float("inf"), 0, floor, (), False, "the part draws no line in the sketch's frame")
    d_sketch = distance_to_lines(sketch_centre)
    off = moved_centre & (d_sketch > tol)
    mean_px = float(np.minimum(d_sketch[moved_centre], 4 * tol).mean())
    box = near_box(moved_centre)
    near = np.zeros_like(sketch_centre)
    x0, y0, x1, y1 = box
    near[y0:y1, x0:x1] = True
    left = sketch_centre & (distance_to_lines(drawn_centre) > tol)  # sketch lines no part's drawing explains
    on_placed = 0.0
    if placed_centre is not None and placed_centre.any():
        d_placed, d_moved = distance_to_lines(placed_centre), distance_to_lines(moved_centre)
        on_placed = float((moved_centre & (d_placed <= tol)).sum() / n)
        left &= ~((d_placed <= 3 * tol) & (d_placed < d_moved))
    lack = left & near
    missing, unexplained = float(off.sum() / n), float(lack.sum() / n)
    # Like with like: the sketch's lines away from the part that the placed parts leave
    # unexplained (another program's edges: a groove drawn as two lines, seams) say how much of
    # the lines near it would be left unexplained by noise alone.
    outside = sketch_centre & ~near
    rate = float((left & ~near).sum() / outside.sum()) if outside.sum() >= n // 2 else 0.0
    unexplained_floor = rate * float((sketch_centre & near).sum()) / n
    min_px = int(REGION_MIN * n)
    elsewhere = max((g.length_px for g in regions(left & ~near, "unexplained", 2 * tol, min_px)), default=0)
    found = regions(lack, "unexplained", 2 * tol, min_px) + regions(off, "missing", 2 * tol, min_px)
    found.sort(key=lambda g: -g.length_px)
    why = []
    if floor.share > FLOOR_CAP:
        why.append(f"the placed parts leave {100 * floor.share:.0f} % of their own lines unexplained (camera or crop off?)")
    if not explains(missing, floor.share, MISSING_MARGIN):
        why.append(f"{100 * missing:.0f} % of the part's lines are not in the sketch (floor {100 * floor.share:.0f} %)")
    if not explains(unexplained, unexplained_floor, UNEXPLAINED_MARGIN):
        why.append(
            f"sketch lines near the part {100 * unexplained:.0f} % of its length are unexplained "
            f"(noise elsewhere {100 * unexplained_floor:.0f} %)"
        )
    # A stretch longer than any the placed parts leave elsewhere (unexplained) or than REGION_MAX.
    long = [g for g in found if g.length_px > max(REGION_MAX * n, elsewhere if g.kind == "unexplained" else 0)]
    if long:
        g = long[0]
        why.append(f"a stretch of {g.kind} lines {g.length_px} px long at {list(g.box)}")
    on_placed = (
        float((moved_centre & (distance_to_lines(placed_centre) <= tol)).sum() / n)
        if placed_centre is not None and placed_centre.any()
        else 0.0
    )
    return Evidence(
        missing, unexplained, mean_px, n, floor, tuple(found), not why, "; ".join(why), unexplained_floor, True, on_placed
    )


def with_parts_to_come(ev: Evidence, pending: int) -> Evidence:
    """The verdict on a part of a step that adds several, before the rest are placed: the sketch
    holds their lines too, so its lines left unexplained say nothing yet; the part's own lines
    must still be in the sketch (`missing`), and the last part of the step is judged in full."""
    why = []
    if ev.floor.share > FLOOR_CAP:
        why.append(f"the placed parts leave {100 * ev.floor.share:.0f} % of their own lines unexplained (camera or crop off?)")
    if not explains(ev.missing, ev.floor.share, MISSING_MARGIN):
        why.append(f"{100 * ev.missing:.0f} % of the part's lines are not in the sketch (floor {100 * ev.floor.share:.0f} %)")
    long = [g for g in ev.regions if g.kind == "missing" and g.length_px > REGION_MAX * ev.part_px]
    if long:
        why.append(f"a stretch of missing lines {long[0].length_px} px long at {list(long[0].box)}")
    note = f"unexplained lines not judged: {pending} part(s) of this step still to come"
    return replace(ev, explained=not why, why="; ".join(why) or note, regions=tuple(g for g in ev.regions if g.kind == "missing"))
