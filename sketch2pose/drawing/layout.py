"""Finding the line drawings on a manual page (a pure function of the page's dark pixels).

A manual page holds one or more step drawings plus captions, step numbers, arrows and a border.
The drawings are found from the 8-connected components of the dark pixels, with sizes relative
to the page's longer side L [px], so the same rules hold at any resolution:

0. a drawing sheet: a component spanning SHEET_SPAN of the page both ways whose pixels lie
   almost all (RULED_SHARE) on long horizontal and vertical strokes (a CAD program's border
   with its title block and zone marks joined to it) is dropped, and with it every component
   outside the sheet's drawing area: the cells its strokes enclose that are at least
   CELL_MIN_REL of the largest one (the title block's cells, the margins' zone letters, a parts
   list are not drawing);
1. frames: a component at least `seed_frac` L across whose convex hull is a rectangle (four
   corners) and whose pixels lie almost all on its outline (a page border, a panel around a
   step, also askew) is dropped;
2. seeds: a component at least `seed_frac` L across (the outline of a drawing) seeds a drawing;
   seeds whose boxes come within `gap_frac` L of each other are one drawing (a part drawn apart
   from the base, an exploded view);
3. small components (dashes of hidden lines, small circles, glyphs): one inside a drawing's box
   is the drawing's; one within `near_frac` L of it is too, unless it lies in a text row (two or
   more components of similar height side by side: a caption); every other one is dropped
   (captions, step numbers, isolated marks);
4. a drawing under `min_rel` of the largest drawing's size is dropped (an arrow, a large digit).

Boxes are returned in reading order: rows of drawings top to bottom, each row left to right.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

Box = tuple[int, int, int, int]  # (x0, y0, x1, y1) [px]; x1, y1 exclusive
SHEET_SPAN = 0.8  # a sheet's border spans this share of the page's width and height
RULED_SHARE = 0.8  # ... with this share of its pixels on long horizontal or vertical strokes (tiny text lowers it)
RULE_FRAC = 0.02  # a stroke that long counts as ruled [share of the page's longer side]
CELL_MIN_REL = 0.1  # a cell of the sheet is drawing area when this share of the largest cell's area
TABLE_SHARE = 0.6  # a piece this ruled, in a corner of the drawing area, is a title block or parts list
CORNER_FRAC = 0.03  # ... within this share of the page's longer side of two of the area's sides


@dataclass(frozen=True, eq=False)
class Region:
    """One drawing found on a page.

    Attributes:
        box: (x0, y0, x1, y1) [px of the page], the drawing's lines plus a margin, within the page.
        lines_box: the box of the drawing's own dark pixels [px of the page].
        mask: (y1 - y0, x1 - x0) bool, the drawing's dark pixels within `box` (others dropped).
    """

    box: Box
    lines_box: Box
    mask: np.ndarray


def _groups(n: int, pairs: list[np.ndarray]) -> np.ndarray:
    """Connected-component labels (n,) of the graph of index pairs."""
    if not pairs or not any(len(p) for p in pairs):
        return np.arange(n)
    ij = np.concatenate(pairs)
    graph = coo_matrix((np.ones(len(ij)), (ij[:, 0], ij[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def _close_boxes(boxes: np.ndarray, gap: float) -> np.ndarray:
    """Pairs (i, j) of boxes (x0, y0, x1, y1) whose gap is at most `gap` [px] along both axes."""
    out = []
    for s in range(0, len(boxes), 512):  # chunks keep memory at 512 x N
        a = boxes[s : s + 512, None, :]
        gx = np.maximum(a[..., 0] - boxes[None, :, 2], boxes[None, :, 0] - a[..., 2])
        gy = np.maximum(a[..., 1] - boxes[None, :, 3], boxes[None, :, 1] - a[..., 3])
        i, j = np.nonzero((gx <= gap) & (gy <= gap))
        out.append(np.stack([i + s, j], 1))
    return np.concatenate(out) if out else np.zeros((0, 2), int)


def _text_rows(boxes: np.ndarray) -> np.ndarray:
    """(N,) bool: the box is in a row of at least two boxes of similar height side by side
    (centres level within half a height, gaps under 1.5 heights): letters of a caption."""
    if len(boxes) < 2:
        return np.zeros(len(boxes), bool)
    hgt = (boxes[:, 3] - boxes[:, 1]).astype(float)
    cy = (boxes[:, 1] + boxes[:, 3]) / 2.0
    pairs = []
    for s in range(0, len(boxes), 512):
        sl = slice(s, s + 512)
        big = np.maximum(hgt[sl, None], hgt[None, :])
        similar = big <= 2.0 * np.minimum(hgt[sl, None], hgt[None, :])
        level = np.abs(cy[sl, None] - cy[None, :]) <= 0.5 * big
        gap = np.maximum(boxes[sl, None, 0] - boxes[None, :, 2], boxes[None, :, 0] - boxes[sl, None, 2])
        i, j = np.nonzero(similar & level & (gap <= 1.5 * big) & (hgt[sl, None] >= 3))
        keep = i + s != j
        pairs.append(np.stack([i[keep] + s, j[keep]], 1))
    labels = _groups(len(boxes), pairs)
    return np.bincount(labels)[labels] >= 2


def _ruled_share(sub: np.ndarray, length: int) -> float:
    """The share of a component's pixels on horizontal or vertical strokes `length` px long."""
    u8 = sub.astype(np.uint8)
    horizontal = cv2.morphologyEx(u8, cv2.MORPH_OPEN, np.ones((1, length), np.uint8))
    vertical = cv2.morphologyEx(u8, cv2.MORPH_OPEN, np.ones((length, 1), np.uint8))
    return float(((horizontal | vertical) & u8).sum() / max(1, u8.sum()))


def drawing_area(dark: np.ndarray) -> np.ndarray | None:
    """(H, W) bool: where a drawing sheet's drawings may lie, or None when the page is no sheet
    (rule 0 of the module docstring). The sheet's own strokes are outside it."""
    h, w = dark.shape
    long = max(h, w)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(dark.astype(np.uint8), connectivity=8)
    length = max(8, round(RULE_FRAC * long))
    sheet, rules = False, np.zeros((h, w), bool)
    tables = []  # ruled pieces that may be a title block or parts list standing apart from the border
    for i in range(1, n):
        x, y, bw, bh = (stats[i, k] for k in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT))
        if max(bw, bh) < length:
            continue
        sub = labels[y : y + bh, x : x + bw] == i
        share = _ruled_share(sub, length)
        if share >= TABLE_SHARE:
            tables.append((x, y, x + bw, y + bh))
        if share >= RULED_SHARE:
            # The border's own pieces (a title block drawn apart from it) are walls too.
            rules[y : y + bh, x : x + bw] |= sub
            sheet = sheet or (bw >= SHEET_SPAN * w and bh >= SHEET_SPAN * h)
    if not sheet:
        return None
    walls = cv2.dilate(rules.astype(np.uint8), np.ones((5, 5), np.uint8))  # closes gaps of a few px
    _, cells, cstats, _ = cv2.connectedComponentsWithStats(1 - walls, connectivity=4)
    area = cstats[1:, cv2.CC_STAT_AREA]
    x0, y0 = cstats[1:, cv2.CC_STAT_LEFT], cstats[1:, cv2.CC_STAT_TOP]
    x1, y1 = x0 + cstats[1:, cv2.CC_STAT_WIDTH], y0 + cstats[1:, cv2.CC_STAT_HEIGHT]
    inner = (x0 > 0) & (y0 > 0) & (x1 < w) & (y1 < h)  # the margin outside the border touches the page's edge
    if not inner.any():
        return None
    keep = np.flatnonzero(inner & (area >= CELL_MIN_REL * area[inner].max())) + 1
    out = np.isin(cells, keep)
    # A table in a corner of the drawing area (a title block drawn apart from the border, its
    # text breaking its strokes) is the sheet's too, with everything in its box.
    ys, xs = np.nonzero(out)
    ax0, ay0, ax1, ay1 = xs.min(), ys.min(), xs.max() + 1, ys.max() + 1
    tol = CORNER_FRAC * long
    for tx0, ty0, tx1, ty1 in tables:
        side = min(tx0 - ax0, ax1 - tx1) <= tol
        end = min(ty0 - ay0, ay1 - ty1) <= tol
        if side and end and (tx1 - tx0) < SHEET_SPAN * w:
            out[ty0:ty1, tx0:tx1] = False
    return out


def _is_frame(sub: np.ndarray, edge: int) -> bool:
    """Whether a component's pixels (the mask of its box) lie almost all within `edge` px of its
    convex hull's outline: a border or panel, also when scanned askew or cut by the page edge (a
    drawing has lines inside its outline)."""
    pts = cv2.findNonZero(sub.astype(np.uint8))
    hull = cv2.convexHull(pts)
    # A frame is a rectangle (also turned, as a scan is): an ISO drawing of a thin plate also
    # lies near its hull, but that hull is a hexagon or, its short sides lost, a parallelogram.
    corners = cv2.approxPolyDP(hull, 0.03 * cv2.arcLength(hull, True), True).reshape(-1, 2).astype(float)
    if len(corners) != 4:
        return False
    sides = np.roll(corners, -1, axis=0) - corners
    cosines = [abs(sides[i] @ sides[i - 1]) / (np.linalg.norm(sides[i]) * np.linalg.norm(sides[i - 1]) + 1e-9) for i in range(4)]
    if max(cosines) > np.cos(np.radians(75.0)):  # a corner off square by over 15 deg: an ISO plate's parallelogram
        return False
    band = np.zeros(sub.shape, np.uint8)
    cv2.polylines(band, [hull], True, 1, thickness=2 * edge + 1)
    return bool(sub[band.astype(bool)].sum() >= 0.9 * sub.sum())


def reading_order(boxes: list[Box]) -> list[int]:
    """Indices of boxes in reading order: rows (boxes overlapping vertically by half the
    smaller height) top to bottom, each left to right."""
    order = sorted(range(len(boxes)), key=lambda i: boxes[i][1])
    rows: list[list[int]] = []
    for i in order:
        y0, y1 = boxes[i][1], boxes[i][3]
        for row in rows:
            r0, r1 = min(boxes[j][1] for j in row), max(boxes[j][3] for j in row)
            if min(y1, r1) - max(y0, r0) >= 0.5 * min(y1 - y0, r1 - r0):
                row.append(i)
                break
        else:
            rows.append([i])
    return [i for row in rows for i in sorted(row, key=lambda j: boxes[j][0])]


def find_drawings(
    dark: np.ndarray,
    *,
    seed_frac: float = 0.08,
    gap_frac: float = 0.05,
    near_frac: float = 0.015,
    min_rel: float = 0.3,
    pad_frac: float = 0.1,
) -> list[Region]:
    """The line drawings on a page, in reading order (module docstring for the rules).

    Args:
        dark: (H, W) bool, the page's dark pixels (True = ink).
        seed_frac, gap_frac, near_frac: fractions of the page's longer side (see above).
        min_rel: smallest drawing kept, as a fraction of the largest one's longer side.
        pad_frac: margin added around each drawing's lines, a fraction of its longer side
            (at least 4 px; the solver slides lines a little beyond their box).
    """
    dark = np.asarray(dark, bool)
    h, w = dark.shape
    long = max(h, w)
    area = drawing_area(dark)
    if area is not None:
        # Only the components whose pixels lie in the sheet's drawing area (a line touching the
        # border is cut at it).
        dark = dark & area
    n, labels, stats, _ = cv2.connectedComponentsWithStats(dark.astype(np.uint8), connectivity=8)
    if n <= 1:
        return []
    x, y, bw, bh = (stats[1:, k] for k in (cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT))
    boxes = np.stack([x, y, x + bw, y + bh], 1).astype(np.int64)
    big = np.maximum(bw, bh) >= seed_frac * long
    edge = max(2, round(0.01 * long))
    frame = np.zeros(n - 1, bool)
    for i in np.nonzero(big)[0]:
        sub = labels[y[i] : y[i] + bh[i], x[i] : x[i] + bw[i]] == i + 1
        frame[i] = _is_frame(sub, edge)
    seeds = np.nonzero(big & ~frame)[0]
    if len(seeds) == 0:
        return []
    group = _groups(len(seeds), [_close_boxes(boxes[seeds], gap_frac * long)])
    members = [list(seeds[group == g]) for g in range(group.max() + 1)]
    cboxes = np.array([[*boxes[m, :2].min(0), *boxes[m, 2:].max(0)] for m in members])
    small = np.nonzero(~big)[0]
    if len(small):
        centre = (boxes[small, :2] + boxes[small, 2:]) / 2.0
        text = _text_rows(boxes[small])
        near = near_frac * long
        for g, cb in enumerate(cboxes):
            inside = (centre[:, 0] >= cb[0]) & (centre[:, 0] < cb[2]) & (centre[:, 1] >= cb[1]) & (centre[:, 1] < cb[3])
            gx = np.maximum(cb[0] - boxes[small, 2], boxes[small, 0] - cb[2])
            gy = np.maximum(cb[1] - boxes[small, 3], boxes[small, 1] - cb[3])
            close = (gx <= near) & (gy <= near) & ~text
            members[g] += list(small[inside | close])
    regions = []
    for m in members:
        m = np.asarray(m)
        lb = (*boxes[m, :2].min(0), *boxes[m, 2:].max(0))
        regions.append((tuple(int(v) for v in lb), m))
    longest = max(max(b[2] - b[0], b[3] - b[1]) for b, _ in regions)
    regions = [(b, m) for b, m in regions if max(b[2] - b[0], b[3] - b[1]) >= min_rel * longest]
    keep = np.zeros(n, bool)
    out = []
    for lb, m in regions:
        pad = max(4, round(pad_frac * max(lb[2] - lb[0], lb[3] - lb[1])))
        box = (max(0, lb[0] - pad), max(0, lb[1] - pad), min(w, lb[2] + pad), min(h, lb[3] + pad))
        keep[:] = False
        keep[m + 1] = True
        out.append(Region(box, lb, keep[labels[box[1] : box[3], box[0] : box[2]]]))
    return [out[i] for i in reading_order([r.lines_box for r in out])]
