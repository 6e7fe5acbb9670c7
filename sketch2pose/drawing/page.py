"""Reading a step's drawing from a manual page: a raster page (PNG, JPEG, TIFF (multi-page),
BMP), a PDF page rendered by pdfium, or an SVG, at the page's own scale; cropped to a box or to
the one drawing found on it (`sketch2pose.drawing.layout`), and read down to a working size.

Pixel units: "page px" are pixels of the page as read (a PDF or SVG at the step's dpi);
"working px" are the pixels the solver draws at, `scale` working px per page px.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from sketch2pose.drawing.layout import Box, find_drawings
from sketch2pose.drawing.sketch import MAX_PIXELS, Sketch, binarise, despeckle, load_sketch
from sketch2pose.errors import PageError, SketchError, choices_message

RASTER = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
PAGE_FORMATS = (*RASTER, ".pdf", ".svg")
MIN_DPI, MAX_DPI, DEFAULT_DPI = 50, 1200, 150
# The solver's cost grows with the drawing's pixels (every render, distance map and shift
# search): 512 px on the longer side keeps a step within ~2x the project's 224 px drawings per
# side while a pixel stays under 0.5 % of the drawing (the fitted scale's 1 % needs ~2 px).
WORK_MAX_SIDE = 512
MIN_CROP_PX = 16  # a crop narrower than this holds no drawing the solver can fit [page px]


@dataclass(frozen=True, eq=False)
class StepImage:
    """A step's drawing cut from its page.

    Attributes:
        image: (H, W) uint8 at the working size, 0 = line, 255 = paper (other ink dropped).
        box: (x0, y0, x1, y1) [page px], the part of the page it shows.
        scale: working px per page px (<= 1).
        page_size: (width, height) of the page as read [page px].
    """

    image: np.ndarray
    box: Box
    scale: float
    page_size: tuple[int, int]


def check_dpi(dpi: object, where: str) -> float:
    """A dpi (a number from MIN_DPI to MAX_DPI) [px per inch]."""
    if isinstance(dpi, bool) or not isinstance(dpi, (int, float)) or not MIN_DPI <= dpi <= MAX_DPI:
        raise PageError(f"{where} must be a number from {MIN_DPI} to {MAX_DPI} (pixels per inch), got {dpi!r}")
    return float(dpi)


def _pil_grey(im) -> np.ndarray:
    """A PIL frame -> float grey in [0, 1], transparent = white, any bit depth."""
    if im.mode in ("I", "I;16", "I;16B", "I;16L", "F"):
        a = np.asarray(im, np.float64)
        return np.clip(a / (65535.0 if a.max() > 255 else 255.0), 0.0, 1.0)
    rgba = np.asarray(im.convert("RGBA"), np.float64) / 255.0
    return rgba[..., :3].mean(axis=2) * rgba[..., 3] + (1.0 - rgba[..., 3])


def _raster(path: Path, page: int) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            count = getattr(im, "n_frames", 1)
            if page > count:
                raise PageError(f"{path} has {count} page(s); page {page} is out of range (pages are 1 to {count})")
            im.seek(page - 1)
            if im.size[0] * im.size[1] > MAX_PIXELS:
                raise PageError(f"page {page} of {path} is {im.size[0]}x{im.size[1]} px, over {MAX_PIXELS // 10**6} Mpx")
            return _pil_grey(im)
    except PageError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError, Image.DecompressionBombError):
        raise PageError(f"{path} is not a readable image; expected one of {', '.join(PAGE_FORMATS)}") from None


def _pdf(path: Path, page: int, dpi: float) -> np.ndarray:
    import pypdfium2 as pdfium

    try:
        pdf = pdfium.PdfDocument(str(path))
    except pdfium.PdfiumError as exc:
        raise PageError(f"{path} is not a readable PDF ({exc}); an encrypted PDF must be saved without a password") from None
    try:
        count = len(pdf)
        if not 1 <= page <= count:
            raise PageError(f"{path} has {count} page(s); page {page} is out of range (pages are 1 to {count})")
        pg = pdf[page - 1]
        w_pt, h_pt = pg.get_size()  # [pt], 72 per inch
        if w_pt * h_pt * (dpi / 72.0) ** 2 > MAX_PIXELS:
            raise PageError(f"page {page} of {path} at {dpi:g} dpi would be over {MAX_PIXELS // 10**6} Mpx; give a lower dpi")
        rgb = pg.render(scale=dpi / 72.0).to_numpy()
        return rgb[..., :3].mean(axis=2) / 255.0
    except pdfium.PdfiumError as exc:
        raise PageError(f"page {page} of {path} could not be rendered: {exc}") from None
    finally:
        pdf.close()


def _svg(path: Path, page: int, dpi: float) -> np.ndarray:
    import cairosvg

    if page != 1:
        raise PageError(f"{path} has 1 page; page {page} is out of range")
    try:
        # The SVG's own width/height/viewBox; physical units (mm, in, pt) converted at dpi.
        png = cairosvg.svg2png(url=str(path), background_color="white", dpi=dpi)
    except Exception as exc:
        raise PageError(f"could not rasterise SVG {path}: {exc}; expected a valid SVG drawing") from None
    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE)
    if img is None or img.size > MAX_PIXELS:
        raise PageError(f"SVG {path} at {dpi:g} dpi is empty or over {MAX_PIXELS // 10**6} Mpx")
    return img / 255.0


@functools.lru_cache(maxsize=4)
def _cached(path: str, stamp: tuple[int, int], page: int, dpi: float) -> np.ndarray:
    p = Path(path)
    suffix = p.suffix.lower()
    grey = _pdf(p, page, dpi) if suffix == ".pdf" else _svg(p, page, dpi) if suffix == ".svg" else _raster(p, page)
    grey.setflags(write=False)  # shared by the cache
    return grey


def read_page(path: str | Path, page: int = 1, dpi: float = DEFAULT_DPI) -> np.ndarray:
    """A manual page as (H, W) float grey in [0, 1] (1 = paper) [page px].

    Args:
        path: PNG, JPEG, TIFF, BMP, PDF or SVG file.
        page: 1-based page number (PDF and multi-page TIFF; others have one page).
        dpi: resolution a PDF page or an SVG's physical units are rendered at [px per inch];
            a raster page is read at its own pixels.
    """
    path = Path(path)
    if not path.is_file():
        raise SketchError(f"sketch file not found: {path}")
    if path.suffix.lower() not in PAGE_FORMATS:
        raise SketchError(choices_message("sketch format", path.suffix, PAGE_FORMATS) + f" ({path})")
    if isinstance(page, bool) or not isinstance(page, int) or page < 1:
        raise PageError(f"page must be a page number from 1, got {page!r}")
    st = path.stat()
    return _cached(str(path.resolve()), (st.st_mtime_ns, st.st_size), page, check_dpi(dpi, "dpi"))


def check_crop(crop: object, page_size: tuple[int, int], where: str) -> Box:
    """A crop box [x0, y0, x1, y1] of 4 integers within the page, at least MIN_CROP_PX a side."""
    w, h = page_size
    ok = isinstance(crop, (list, tuple)) and len(crop) == 4
    ok = ok and all((isinstance(v, int) and not isinstance(v, bool)) or (isinstance(v, float) and v.is_integer()) for v in crop)
    if not ok:
        raise PageError(f"{where} must be 4 integers [x0, y0, x1, y1] in px of the page, got {crop!r}"[:300])
    x0, y0, x1, y1 = (int(v) for v in crop)
    if x0 >= x1 or y0 >= y1:
        raise PageError(f"{where} {[x0, y0, x1, y1]} must have x0 < x1 and y0 < y1")
    if x0 < 0 or y0 < 0 or x1 > w or y1 > h:
        raise PageError(f"{where} {[x0, y0, x1, y1]} lies outside the page ({w}x{h} px; 0 <= x <= {w}, 0 <= y <= {h})")
    if min(x1 - x0, y1 - y0) < MIN_CROP_PX:
        raise PageError(f"{where} {[x0, y0, x1, y1]} is {x1 - x0}x{y1 - y0} px; a crop must be at least {MIN_CROP_PX} px a side")
    return (x0, y0, x1, y1)


def page_dark(grey: np.ndarray, label: str) -> np.ndarray:
    """The ink of a page: Otsu's threshold, specks dropped (2 px at 1000 px, with the square)."""
    dark = binarise(grey, label)
    return despeckle(dark, max(2, round(2 * (max(dark.shape) / 1000.0) ** 2)))


def to_working_size(dark: np.ndarray, max_side: int = WORK_MAX_SIDE) -> tuple[np.ndarray, float]:
    """(ink at the working size, scale [working px per page px]); ink is read down by its
    coverage (a line thinner than the new pixel keeps a line), not resampled as grey."""
    h, w = dark.shape
    s = min(1.0, max_side / max(h, w))
    if s >= 1.0:
        return dark, 1.0
    size = (max(8, round(w * s)), max(8, round(h * s)))
    cover = cv2.resize(dark.astype(np.float32), size, interpolation=cv2.INTER_AREA)
    return cover >= min(0.5, 0.6 * s), size[1] / h


def step_image(
    path: str | Path,
    page: int = 1,
    crop: object = None,
    dpi: float = DEFAULT_DPI,
    max_side: int | None = WORK_MAX_SIDE,
    find: bool = True,
    where: str = "crop",
    nth: int = 0,
    of: int = 1,
) -> StepImage:
    """A step's drawing from its page: the `crop` box, else (with `find`) the drawing on the
    page (the `nth` of `of` in reading order, where `of` steps name the page without a crop),
    else the whole page; read down to `max_side` (None: as read)."""
    grey = read_page(path, page, dpi)
    h, w = grey.shape
    label = f"page {page} of {path}"
    if crop is not None:
        box = check_crop(crop, (w, h), where)
        dark = page_dark(grey[box[1] : box[3], box[0] : box[2]], f"{label}, {where} {list(box)},")
    elif find:
        regions = find_drawings(page_dark(grey, label))
        if len(regions) != of:
            found = "; ".join(f"{list(r.box)}" for r in regions) or "none"
            steps = "one step names it" if of == 1 else f"{of} steps name it without a crop"
            raise PageError(
                f"{label} ({w}x{h} px) holds {len(regions)} drawings (boxes [x0, y0, x1, y1]: {found}) and {steps}; "
                "give each step a 'crop' box [x0, y0, x1, y1] in px of the page"
            )
        box, dark = regions[nth].box, regions[nth].mask
    else:
        box, dark = (0, 0, w, h), page_dark(grey, label)
    scale = 1.0
    if max_side is not None:
        dark, scale = to_working_size(dark, max_side)
    return StepImage(np.where(dark, 0, 255).astype(np.uint8), box, scale, (w, h))


def load_page_sketch(
    path: str | Path,
    page: int | None = None,
    crop: object = None,
    dpi: float | None = None,
    image_size: tuple[int, int] | None = None,
    nth: int = 0,
    of: int = 1,
) -> Sketch:
    """A step's sketch from a page. With `image_size` (a camera that names it) the page (or its
    crop) is the drawing as read and must have that size; without, the crop or the drawing found
    on the page (the `nth` of `of`, in reading order: a page of several steps), at the working
    size (`Sketch.box`, `Sketch.scale` say where and how)."""
    got = step_image(path, page or 1, crop, dpi or DEFAULT_DPI, None if image_size else WORK_MAX_SIDE, image_size is None,
                     nth=nth, of=of)  # fmt: skip
    sh, sw = got.image.shape
    if image_size is not None and (sw, sh) != tuple(image_size):
        what = f"crop {list(got.box)}" if crop is not None else "page"
        raise SketchError(
            f"sketch {path}: the {what} is {sw}x{sh} px but the camera spec says image_size {list(image_size)}; "
            "give a crop of that size or leave image_size out of the camera"
        )
    sketch = load_sketch(got.image)
    return replace(sketch, source=str(path), box=got.box, scale=got.scale)
