"""Reading a drawing (PNG, JPEG, BMP, SVG, or an array) into the canonical form: binary line
pixels, black on white, centre lines redrawn at the canonical width, at the camera's size."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from skimage.morphology import skeletonize

from sketch2pose.drawing.render import LineStyle, stamp
from sketch2pose.errors import SketchError, choices_message
from sketch2pose.geometry.camera import CameraSpec

FORMATS = (".png", ".jpg", ".jpeg", ".bmp", ".svg")
# A scanned A4 page at 600 dpi is 35 Mpx; a drawing is read at the camera's size (<= 4096 px a side).
MAX_PIXELS = 64 * 10**6


@dataclass(frozen=True, eq=False)
class Sketch:
    """A drawing in canonical form.

    Attributes:
        lines: (H, W) bool, True on (canonical-width) line pixels.
        centre_lines: (H, W) bool, the one-pixel skeleton.
        source: where it came from (None for arrays).
        raw: (H, W) bool, the line pixels as read (specks dropped, before redrawing): where the
            lines really run, to sub-pixel precision (None when resampled).
        box: (x0, y0, x1, y1) [px of the page as read] the drawing was cut from (None: the whole
            file is the drawing).
        scale: px of `lines` per px of the page as read (< 1 when a large crop was read down).
    """

    lines: np.ndarray
    centre_lines: np.ndarray
    source: str | None = None
    raw: np.ndarray | None = None
    box: tuple[int, int, int, int] | None = None
    scale: float = 1.0

    @property
    def image(self) -> np.ndarray:
        """(H, W) uint8, 0 = line, 255 = paper."""
        return np.where(self.lines, 0, 255).astype(np.uint8)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) [px]."""
        return (self.lines.shape[1], self.lines.shape[0])

    def resized(self, image_size: tuple[int, int] | int, width_px: int | None = None) -> Sketch:
        """The same drawing on another pixel grid (consistent with CameraSpec.resized)."""
        if isinstance(image_size, int):
            image_size = (image_size, image_size)
        centre = resample_centre_lines(self.centre_lines, image_size)
        width = width_px or LineStyle.for_image(image_size[1]).visible_width_px
        return Sketch(redraw(centre, width), centre, self.source)


def _read_svg(path: Path, size: tuple[int, int] | None) -> np.ndarray:
    import cairosvg

    try:
        kw = {"output_width": size[0], "output_height": size[1]} if size else {}
        png = cairosvg.svg2png(url=str(path), background_color="white", **kw)
    except Exception as exc:
        raise SketchError(f"could not rasterise SVG {path}: {exc}; expected a valid SVG drawing") from None
    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_UNCHANGED)


def _check_header(path: Path, label: str, camera: CameraSpec | None) -> None:
    """Refuse an image by its header before decoding it: a size other than the camera's, or more
    than MAX_PIXELS (a few bytes of PNG can claim 20000 x 20000 px, 400 MB decoded)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            w, h = im.size
    except Image.DecompressionBombError:
        raise SketchError(f"{label} claims more pixels than PIL decodes; a sketch may have {MAX_PIXELS // 10**6} Mpx") from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError):
        return  # not an image PIL reads by its header: the decoder below reports what is wrong
    if camera is not None and (w, h) != tuple(camera.image_size):
        raise SketchError(
            f"{label} is {w}x{h} px but the camera spec says image_size {list(camera.image_size)}; "
            "give a sketch of that size or fix the camera's image_size and units_per_px"
        )
    if w * h > MAX_PIXELS:
        raise SketchError(f"{label} is {w}x{h} px, over the {MAX_PIXELS // 10**6} Mpx a sketch may have; scale it down")


def _to_grey(img: np.ndarray, label: str) -> np.ndarray:
    """Any bit depth, grey / colour / alpha -> float grey in [0, 1], transparent = white."""
    if img.dtype == np.bool_:
        img = img.astype(np.uint8) * 255
    if not np.issubdtype(img.dtype, np.number) or img.ndim not in (2, 3):
        raise SketchError(f"{label} is not an image array (got dtype {img.dtype}, shape {img.shape})")
    if np.issubdtype(img.dtype, np.integer):
        scale = float(np.iinfo(img.dtype).max) if img.max() > 1 else 1.0
        img = img.astype(np.float64) / scale
    else:
        img = img.astype(np.float64)
    if img.ndim == 3:
        channels = img.shape[2]
        if channels == 4:
            alpha = img[..., 3:4]
            img = img[..., :3] * alpha + (1.0 - alpha)
        elif channels == 2:
            img = img[..., :1] * img[..., 1:2] + (1.0 - img[..., 1:2])
        img = img.mean(axis=2) if img.shape[2] > 1 else img[..., 0]
    return np.clip(img, 0.0, 1.0)


def binarise(grey: np.ndarray, label: str = "sketch") -> np.ndarray:
    """Otsu threshold; lines are the minority class (inverted polarity is flipped)."""
    if float(grey.max() - grey.min()) < 1e-3:
        raise SketchError(f"{label} is blank (one uniform colour); expected a line drawing")
    u8 = np.round(grey * 255).astype(np.uint8)
    _, dark = cv2.threshold(u8, 0, 1, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
    dark = dark.astype(bool)
    if dark.mean() > 0.5:  # white lines on black paper
        dark = ~dark
    if not dark.any():
        raise SketchError(f"{label} has no line pixels; expected a line drawing")
    return dark


def despeckle(dark: np.ndarray, max_px: int | None = None) -> np.ndarray:
    """The line mask without specks: 8-connected components of at most `max_px` pixels (default
    2 (H / 224)^2, at least 1: lone pixels and pairs at 224 px) are noise (scan dust, salt). The
    shortest dashes (4 px on at 224 px, ours and FreeCAD's: components of 4-6 px) survive."""
    dark = np.asarray(dark, bool)
    limit = max(1, round(2 * (dark.shape[0] / 224.0) ** 2)) if max_px is None else max_px
    n, labels, stats, _ = cv2.connectedComponentsWithStats(dark.astype(np.uint8), connectivity=8)
    speck = np.zeros(n, bool)
    speck[1:] = stats[1:, cv2.CC_STAT_AREA] <= limit
    return dark & ~speck[labels]


def redraw(centre: np.ndarray, width_px: int) -> np.ndarray:
    """Redraw one-pixel centre lines at a width (same rule as the renderer)."""
    rows, cols = np.nonzero(centre)
    return stamp(centre.shape, cols + 0.5, rows + 0.5, width_px)


def resample_centre_lines(centre: np.ndarray, image_size: tuple[int, int]) -> np.ndarray:
    """Move skeleton pixels to another grid; 8-neighbour pairs are joined so nothing breaks."""
    h, w = centre.shape
    new_w, new_h = image_size
    if (new_w, new_h) == (w, h):
        return centre.copy()
    sx, sy = new_w / w, new_h / h
    rows, cols = np.nonzero(centre)
    pts = [np.stack([cols + 0.5, rows + 0.5], 1)]
    pad = np.pad(centre, 1)
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        nb = pad[1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w] & centre
        r, c = np.nonzero(nb)
        if len(r) == 0:
            continue
        steps = max(2, int(np.ceil(max(sx, sy) * np.hypot(dr, dc) * 2)) + 1)
        t = np.linspace(0.0, 1.0, steps)[None, :]
        pts.append(np.stack([(c[:, None] + 0.5 + t * dc).ravel(), (r[:, None] + 0.5 + t * dr).ravel()], 1))
    p = np.concatenate(pts)
    out = stamp((new_h, new_w), p[:, 0] * sx, p[:, 1] * sy, 1)
    return skeleton(out)


def skeleton(lines: np.ndarray) -> np.ndarray:
    """The 1-px skeleton (Zhang-Suen, as skimage's `skeletonize`) of a binary mask, thinned in the
    box around its pixels only: thinning is local (3x3), so a 1-px empty border keeps it exact,
    and a part's lines fill a fraction of the image."""
    lines = np.asarray(lines, bool)
    rows, cols = np.nonzero(lines.any(1))[0], np.nonzero(lines.any(0))[0]
    out = np.zeros_like(lines)
    if len(rows) == 0:
        return out
    r0, r1 = max(rows[0] - 1, 0), min(rows[-1] + 2, lines.shape[0])
    c0, c1 = max(cols[0] - 1, 0), min(cols[-1] + 2, lines.shape[1])
    out[r0:r1, c0:c1] = skeletonize(lines[r0:r1, c0:c1])
    return out


def canonical_lines(lines: np.ndarray, width_px: int) -> tuple[np.ndarray, np.ndarray]:
    """(redrawn lines, skeleton) of a binary line mask: widths normalised."""
    centre = skeleton(lines)
    return redraw(centre, width_px), centre


def load_sketch(
    source: str | Path | np.ndarray,
    camera: CameraSpec | None = None,
    width_px: int | None = None,
) -> Sketch:
    """Read a drawing into canonical form.

    Args:
        source: a PNG/JPEG/BMP/SVG file or an image array (grey, RGB or RGBA, any bit depth).
        camera: when given, the image must have the camera's image_size (an SVG is rasterised
            at it).
        width_px: canonical line width (default: the renderer's visible width for the size).
    """
    if isinstance(source, np.ndarray):
        label, img = "sketch array", source
    else:
        path = Path(source)
        label = f"sketch {path}"
        if not path.is_file():
            raise SketchError(f"sketch file not found: {path}")
        suffix = path.suffix.lower()
        if suffix not in FORMATS:
            raise SketchError(choices_message("sketch format", path.suffix, FORMATS) + f" ({path})")
        if suffix == ".svg":
            img = _read_svg(path, camera.image_size if camera else None)
        else:
            _check_header(path, label, camera)
            img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
            if img is None:
                from PIL import Image, UnidentifiedImageError

                try:
                    with Image.open(path) as opened:  # closed even when decoding a cut-short file fails
                        img = np.asarray(opened)
                except (UnidentifiedImageError, OSError, ValueError, SyntaxError, Image.DecompressionBombError):
                    raise SketchError(f"{label} is not a readable image; expected {', '.join(FORMATS)}") from None
            elif img.ndim == 3 and img.shape[2] >= 3:
                img = img[..., [2, 1, 0, *range(3, img.shape[2])]]  # BGR(A) -> RGB(A)
    if img is None or img.size == 0:
        raise SketchError(f"{label} is not a readable image; expected {', '.join(FORMATS)}")
    grey = _to_grey(np.asarray(img), label)
    h, w = grey.shape
    if camera is not None and (w, h) != tuple(camera.image_size):
        raise SketchError(
            f"{label} is {w}x{h} px but the camera spec says image_size {list(camera.image_size)}; "
            "give a sketch of that size or fix the camera's image_size and units_per_px"
        )
    dark = despeckle(binarise(grey, label))
    if not dark.any():
        raise SketchError(f"{label} holds only isolated dots (noise); expected a line drawing")
    width = width_px or LineStyle.for_image(h).visible_width_px
    lines, centre = canonical_lines(dark, width)
    return Sketch(lines, centre, None if isinstance(source, np.ndarray) else str(source), dark)


def split_dashed(centre_lines: np.ndarray, max_dash_px: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(solid, dashed) parts of a drawing's one-pixel centre lines.

    A dash is a short connected piece of centre line: a component (8-connected) of at most
    `max_dash_px` pixels (default 6 % of the image height) counts as dashed, the rest as solid.
    Dashes that touch a solid line join it; the split is evidence, not a parse.
    """
    lines = np.asarray(centre_lines, bool)
    limit = 0.06 * lines.shape[0] if max_dash_px is None else max_dash_px
    n, labels, stats, _ = cv2.connectedComponentsWithStats(lines.astype(np.uint8), connectivity=8)
    short = np.zeros(n, bool)
    short[1:] = stats[1:, cv2.CC_STAT_AREA] <= limit
    dashed = short[labels] & lines
    return lines & ~dashed, dashed
