"""Manual pages from step drawings, for benchmarks/real_inputs.py: drawings laid out two or three to a
page (or one to a page), each with a large step number and a caption line beside it, then the page
turned by a small seeded angle, blurred like a scan and printed on grey, noisy paper.

`lay_out` is a pure function of its figures, dots per inch and seed: it returns the page images,
where each drawing went (`Placement`: the crop box in page pixels and the exact map from drawing
pixels to page pixels) and the clean drawings. `deskewed` cuts a drawing back out of its page
through that map (the registered crop the full-camera baseline is given).

Coordinates: continuous pixel coordinates as in sketch2pose.geometry.camera, (0, 0) the top-left
corner of the image, pixel (r, c) covering [c, c+1) x [r, r+1); lengths on paper in mm.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

MM_PER_INCH = 25.4
PAPERS = {"A4": (210.0, 297.0), "A5": (148.0, 210.0)}  # (width, height) [mm], portrait


def mm_to_px(mm: float, dpi: float) -> int:
    """A length on paper [mm] in page pixels at `dpi` [px per inch], rounded."""
    return round(mm * dpi / MM_PER_INCH)


@dataclass(frozen=True)
class Figure:
    """One step's drawing to lay out.

    Attributes:
        key: a unique name ("problem/step_k").
        number: the step number printed beside the drawing.
        caption: the line of text printed beside it.
        draw: side [px] -> (side, side) uint8 drawing, 0 = line, 255 = paper, rendered at that size.
    """

    key: str
    number: int
    caption: str
    draw: Callable[[int], np.ndarray]


@dataclass(frozen=True)
class Placement:
    """Where a drawing lies on its page.

    Attributes:
        page: the page's index (0-based).
        origin: (x, y) of the drawing's top-left corner on the page before it was turned [px].
        side: the drawing's width and height [px].
        angle_deg: the page's turn, counter-clockwise as seen on the page [deg].
        pivot: the point the page was turned about, continuous page coordinates [px].
        crop: [x0, y0, x1, y1], the box in page pixels around the turned drawing with a margin
            (x1, y1 exclusive; within the page).
    """

    page: int
    origin: tuple[int, int]
    side: int
    angle_deg: float
    pivot: tuple[float, float]
    crop: tuple[int, int, int, int]

    def affine(self) -> np.ndarray:
        """(2, 3) map from continuous drawing coordinates to continuous page coordinates."""
        a = np.radians(self.angle_deg)
        c, s = np.cos(a), np.sin(a)
        R = np.array([[c, s], [-s, c]])  # counter-clockwise on screen: rows point down
        p = np.asarray(self.pivot, float)
        t = R @ (np.asarray(self.origin, float) - p) + p
        return np.hstack([R, t[:, None]])

    def to_page(self, points: np.ndarray) -> np.ndarray:
        """Continuous drawing coordinates (..., 2) as (col, row) -> page coordinates (..., 2) [px]."""
        A = self.affine()
        return np.asarray(points, float) @ A[:, :2].T + A[:, 2]


@dataclass
class PageSet:
    """Pages and where each figure went.

    Attributes:
        dpi: dots per inch of the pages [px per inch].
        paper: "A4" or "A5".
        pages: (H, W) uint8 grey page images.
        placements: figure key -> its Placement.
        drawings: figure key -> the clean drawing that was laid out, (side, side) uint8.
    """

    dpi: int
    paper: str
    pages: list[np.ndarray] = field(default_factory=list)
    placements: dict[str, Placement] = field(default_factory=dict)
    drawings: dict[str, np.ndarray] = field(default_factory=dict)


def _text(ink: np.ndarray, text: str, org: tuple[int, int], height_px: float, thickness: int) -> None:
    """Draw `text` on the ink layer with its baseline's left end at `org` [px], capitals `height_px` tall."""
    font = cv2.FONT_HERSHEY_SIMPLEX
    (_, h), _ = cv2.getTextSize("8", font, 1.0, thickness)
    cv2.putText(ink, text, org, font, height_px / h, 255, max(1, thickness), cv2.LINE_AA)


def _fit_caption(text: str, width_px: int, height_px: float, thickness: int) -> str:
    """The caption shortened (with an ellipsis) to fit `width_px`."""
    font = cv2.FONT_HERSHEY_SIMPLEX
    (_, h), _ = cv2.getTextSize("8", font, 1.0, thickness)
    scale = height_px / h
    while len(text) > 4 and cv2.getTextSize(text, font, scale, thickness)[0][0] > width_px:
        text = text[:-4].rstrip() + "..."
    return text


def _slots(paper: str, n: int, dpi: int, side: int, rng: np.random.Generator) -> list[dict]:
    """Where the number, drawing and caption of each of `n` steps go on one page [px]."""
    W_mm, H_mm = PAPERS[paper]
    margin = 15.0 if paper == "A4" else 12.0
    px = lambda mm: mm_to_px(mm, dpi)  # noqa: E731
    jitter = lambda: float(rng.uniform(-3.0, 3.0))  # noqa: E731
    slots = []
    if n == 1:
        # One drawing: the number above it at the left, the caption under it.
        x = (W_mm - side * MM_PER_INCH / dpi) / 2 + jitter()
        y = margin + 30.0 + jitter()
        slots.append({"drawing": (px(x), px(y)), "number": (px(margin), px(margin + 14.0))})
        slots[-1]["caption"] = (px(margin), px(y) + side + px(12.0))
        slots[-1]["caption_width"] = px(W_mm - 2 * margin)
        return slots
    slot_h = (H_mm - 2 * margin) / n
    for i in range(n):
        top = margin + i * slot_h
        x = margin + 20.0 + jitter()
        y = top + (slot_h - side * MM_PER_INCH / dpi) / 2 + jitter()
        caption_x = px(x) + side + px(10.0)
        slots.append(
            {
                "drawing": (px(x), px(y)),
                "number": (px(margin), px(y) + px(14.0)),
                "caption": (caption_x, px(y) + side // 2),
                "caption_width": px(W_mm - margin) - caption_x,
            }
        )
    return slots


def _paper(shape: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Grey to off-white paper with a slow shading, (H, W) float32 in [0, 1]."""
    h, w = shape
    level = rng.uniform(0.84, 0.95)
    coarse = rng.normal(0.0, 0.02, size=(6, 4)).astype(np.float32)
    shading = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
    return (level + shading).astype(np.float32)


def _finish(ink: np.ndarray, angle_deg: float, dpi: int, rng: np.random.Generator) -> np.ndarray:
    """Turn the ink layer about the page centre, blur it like a scan, print it on noisy paper."""
    h, w = ink.shape
    # cv2 works in pixel-centre (index) coordinates: the continuous pivot (w/2, h/2) is index (w-1)/2.
    M = cv2.getRotationMatrix2D(((w - 1) / 2.0, (h - 1) / 2.0), angle_deg, 1.0)
    turned = cv2.warpAffine(ink.astype(np.float32) / 255.0, M, (w, h), flags=cv2.INTER_LINEAR, borderValue=0.0)
    sigma = rng.uniform(0.08, 0.14) * dpi / MM_PER_INCH  # a scanner's blur, 0.08-0.14 mm
    turned = cv2.GaussianBlur(turned, (0, 0), sigma)
    ink_level = rng.uniform(0.08, 0.25)
    page = _paper((h, w), rng) * (1.0 - turned) + ink_level * turned
    page += rng.normal(0.0, 0.025, size=page.shape).astype(np.float32)
    # Dust: a few dark specks of a pixel or two.
    n = int(rng.integers(20, 60))
    ys, xs = rng.integers(0, h, n), rng.integers(0, w, n)
    page[ys, xs] = np.minimum(page[ys, xs], rng.uniform(0.2, 0.6, n).astype(np.float32))
    return np.clip(np.round(page * 255.0), 0, 255).astype(np.uint8)


def _crop_box(p: Placement, shape: tuple[int, int], margin_px: int) -> tuple[int, int, int, int]:
    """The turned drawing's bounding box on the page plus `margin_px`, within the page [px]."""
    s = p.side
    corners = p.to_page(np.array([[0.0, 0.0], [s, 0.0], [0.0, s], [s, s]]))
    lo, hi = np.floor(corners.min(0)) - margin_px, np.ceil(corners.max(0)) + margin_px
    h, w = shape
    return (int(max(lo[0], 0)), int(max(lo[1], 0)), int(min(hi[0], w)), int(min(hi[1], h)))


def lay_out(
    figures: Sequence[Figure],
    dpi: int,
    *,
    paper: str = "A4",
    per_page: tuple[int, int] = (2, 3),
    side_mm: float = 65.0,
    crop_margin_mm: float = 4.0,
    angle_deg: tuple[float, float] = (0.3, 1.5),
    seed: int = 0,
) -> PageSet:
    """Lay `figures` out in order on pages of `per_page[0]` to `per_page[1]` steps (seeded; only
    with fewer figures than per_page[0] does a page hold fewer).

    Args:
        figures: the drawings, in manual order.
        dpi: the pages' resolution [px per inch]; each drawing is drawn at side_mm at this dpi.
        paper: "A4" or "A5", portrait.
        per_page: the fewest and most steps on one page.
        side_mm: the side of each (square) drawing on paper [mm].
        crop_margin_mm: the margin of each crop box around its turned drawing [mm].
        angle_deg: the range of the page's turn [deg]; its sign is seeded too.
        seed: the seed of the layout, the turns and the noise.
    """
    if paper not in PAPERS:
        raise ValueError(f"paper {paper!r}: expected one of {sorted(PAPERS)}")
    rng = np.random.default_rng(seed)
    W, H = (mm_to_px(x, dpi) for x in PAPERS[paper])
    side = mm_to_px(side_mm, dpi)
    out = PageSet(dpi=dpi, paper=paper)
    drawn: dict[str, np.ndarray] = {}
    i = 0
    while i < len(figures):
        n, left = int(rng.integers(per_page[0], per_page[1] + 1)), len(figures) - i
        if left <= per_page[1]:
            n = left  # the last page: all that is left
        elif left - n < per_page[0]:
            n = left - per_page[0]  # leave enough for a full last page
        group = figures[i : i + n]
        i += len(group)
        ink = np.zeros((H, W), np.uint8)
        angle = float(rng.uniform(*angle_deg)) * float(rng.choice([-1.0, 1.0]))
        number_h, caption_h = mm_to_px(11.0, dpi), mm_to_px(3.2, dpi)
        thick_number, thick_caption = max(1, mm_to_px(1.2, dpi)), max(1, mm_to_px(0.3, dpi))
        for fig, slot in zip(group, _slots(paper, len(group), dpi, side, rng)):
            image = drawn.get(fig.key)
            if image is None:
                image = np.asarray(fig.draw(side), np.uint8)
                if image.shape != (side, side):
                    raise ValueError(f"figure {fig.key} drew {image.shape}, expected ({side}, {side})")
                drawn[fig.key] = image
            x, y = slot["drawing"]
            region = ink[y : y + side, x : x + side]
            np.maximum(region, 255 - image, out=region)
            _text(ink, str(fig.number), slot["number"], number_h, thick_number)
            caption = _fit_caption(fig.caption, slot["caption_width"], caption_h, thick_caption)
            _text(ink, caption, slot["caption"], caption_h, thick_caption)
            p = Placement(len(out.pages), (x, y), side, angle, (W / 2.0, H / 2.0), (0, 0, 0, 0))
            crop = _crop_box(p, (H, W), mm_to_px(crop_margin_mm, dpi))
            out.placements[fig.key] = Placement(p.page, p.origin, side, angle, p.pivot, crop)
            out.drawings[fig.key] = image
        out.pages.append(_finish(ink, angle, dpi, rng))
    return out


def deskewed(page: np.ndarray, p: Placement) -> np.ndarray:
    """The drawing's square cut back out of its page through the placement's map: (side, side)
    uint8, registered to the drawing's own pixels (bilinear)."""
    A = p.affine()
    # Index coordinates (pixel centres): page_idx = A2 drawing_idx + (A2 0.5 + t - 0.5).
    M = np.hstack([A[:, :2], (A[:, :2] @ [0.5, 0.5] + A[:, 2] - 0.5)[:, None]])
    paper = int(np.median(page))
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    return cv2.warpAffine(page, M, (p.side, p.side), flags=flags, borderMode=cv2.BORDER_CONSTANT, borderValue=paper)


def crop(page: np.ndarray, p: Placement) -> np.ndarray:
    """The page's pixels inside the placement's crop box."""
    x0, y0, x1, y1 = p.crop
    return page[y0:y1, x0:x1]
