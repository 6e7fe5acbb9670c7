"""Manual pages: every format read, drawings found on a page of several steps, crops, vector pages
at their own scale, and each bad input refused with its one-line error."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from PIL import Image

from sketch2pose.drawing.layout import find_drawings
from sketch2pose.drawing.page import WORK_MAX_SIDE, load_page_sketch, page_dark, read_page, step_image
from sketch2pose.errors import PageError, SketchError
from tests.datasets import FREECAD

SKETCHES = FREECAD / "sketches"


def _drawing(name: str = "goal_00") -> np.ndarray:
    return cv2.imread(str(SKETCHES / f"{name}.png"), cv2.IMREAD_GRAYSCALE)


def _lines_box(img: np.ndarray, x: int, y: int) -> tuple[int, int, int, int]:
    """The box of a drawing's dark pixels once pasted at (x, y) [px]."""
    r, c = np.nonzero(img < 128)
    return (c.min() + x, r.min() + y, c.max() + 1 + x, r.max() + 1 + y)


def _paste(page: np.ndarray, img: np.ndarray, x: int, y: int) -> tuple[int, int, int, int]:
    h, w = img.shape
    page[y : y + h, x : x + w] = np.minimum(page[y : y + h, x : x + w], img)
    return _lines_box(img, x, y)


def _contains(outer, inner) -> bool:
    return outer[0] <= inner[0] and outer[1] <= inner[1] and outer[2] >= inner[2] and outer[3] >= inner[3]


def encrypted_pdf() -> bytes:
    """A one-page PDF behind the standard security handler with an unknown user password."""
    objs = [
        b"<< /Type /Catalog /Pages 2 0 R >>",
        b"<< /Type /Pages /Kids [3 0 R] /Count 1 >>",
        b"<< /Type /Page /Parent 2 0 R /MediaBox [0 0 200 200] >>",
        b"<< /Filter /Standard /V 1 /R 2 /O <" + b"11" * 32 + b"> /U <" + b"22" * 32 + b"> /P -4 >>",
    ]
    out, offsets = bytearray(b"%PDF-1.4\n"), []
    for i, o in enumerate(objs, 1):
        offsets.append(len(out))
        out += b"%d 0 obj\n" % i + o + b"\nendobj\n"
    xref = len(out)
    out += b"xref\n0 %d\n0000000000 65535 f \n" % (len(objs) + 1) + b"".join(b"%010d 00000 n \n" % o for o in offsets)
    ids = b"ab" * 16
    out += b"trailer\n<< /Size %d /Root 1 0 R /Encrypt 4 0 R /ID [<%s> <%s>] >>\n" % (len(objs) + 1, ids, ids)
    out += b"startxref\n%d\n%%%%EOF\n" % xref
    return bytes(out)


def two_step_page(stacked: bool = False) -> tuple[np.ndarray, list[tuple[int, int, int, int]]]:
    """Grey paper, a border, two drawings (side by side or stacked), step numbers, captions, an arrow."""
    shape = (900, 520) if stacked else (520, 900)
    page = np.full(shape, 232, np.uint8)
    spots = [(60, 120), (200, 520)] if stacked else [(60, 120), (520, 140)]
    boxes = [_paste(page, _drawing(n), x, y) for n, (x, y) in zip(("goal_00", "goal_01"), spots)]
    cv2.rectangle(page, (10, 10), (shape[1] - 11, shape[0] - 11), 0, 2)
    font = cv2.FONT_HERSHEY_SIMPLEX
    for k, (x, y) in enumerate(spots):
        cv2.putText(page, str(k + 1), (x - 20, y - 20), font, 1.6, 0, 3)
        cv2.putText(page, f"Step {k + 1}: insert the peg into the plate", (x, y + 290), font, 0.55, 30, 1)
    cv2.arrowedLine(page, (380, 60), (440, 60), 0, 2)
    return page, boxes


def test_each_page_format_loads(tmp_path):
    page, _ = two_step_page()
    for ext in ("png", "jpg", "bmp", "tif"):
        f = tmp_path / f"page.{ext}"
        Image.fromarray(page).save(f)
        grey = read_page(f)
        assert grey.shape == page.shape and abs(grey.mean() - page.mean() / 255) < 0.01, ext
    # multi-page TIFF and PDF: page 2 is the second image; a PDF page is rendered at the dpi
    other = np.full((300, 400), 255, np.uint8)
    frames = [Image.fromarray(page), Image.fromarray(other)]
    frames[0].save(tmp_path / "pages.tif", save_all=True, append_images=frames[1:])
    assert read_page(tmp_path / "pages.tif", page=2).shape == (300, 400)
    frames[0].save(tmp_path / "pages.pdf", "PDF", resolution=100, save_all=True, append_images=frames[1:])
    assert read_page(tmp_path / "pages.pdf", page=1, dpi=100).shape == page.shape
    assert read_page(tmp_path / "pages.pdf", page=2, dpi=200).shape == (600, 800)


@pytest.mark.parametrize("stacked", [False, True])
def test_a_page_of_two_steps_is_split_in_reading_order(stacked):
    page, truth = two_step_page(stacked)
    regions = find_drawings(page_dark(page / 255.0, "page"))
    assert len(regions) == 2
    for r, box in zip(regions, truth):
        assert _contains(r.box, box) and _contains(box, r.lines_box)  # the drawing, nothing of the captions
        assert r.mask.shape == (r.box[3] - r.box[1], r.box[2] - r.box[0])
    # at another resolution (a 2x scan) the same drawings are found
    big = cv2.resize(page, None, fx=2, fy=2, interpolation=cv2.INTER_LINEAR)
    regions = find_drawings(page_dark(big / 255.0, "page"))
    assert [_contains(r.box, tuple(2 * v for v in b)) for r, b in zip(regions, truth)] == [True, True]


def test_a_page_of_one_drawing_gives_it_and_a_large_crop_is_read_down(tmp_path):
    page = np.full((600, 540), 230, np.uint8)
    box = _paste(page, _drawing(), 170, 150)
    cv2.putText(page, "3", (40, 80), cv2.FONT_HERSHEY_SIMPLEX, 1.5, 0, 3)
    cv2.imwrite(str(tmp_path / "one.png"), page)
    got = step_image(tmp_path / "one.png")
    assert _contains(got.box, box) and got.scale == 1.0
    sk = load_page_sketch(tmp_path / "one.png")
    assert sk.box == got.box and sk.size == (got.box[2] - got.box[0], got.box[3] - got.box[1])
    # the same page scanned at 4x: the crop is read down to the working size, the scale kept
    big = cv2.resize(page, None, fx=4, fy=4, interpolation=cv2.INTER_NEAREST)
    cv2.imwrite(str(tmp_path / "big.png"), big)
    crop = [4 * v for v in got.box]
    sk = load_page_sketch(tmp_path / "big.png", crop=crop)
    assert max(sk.size) == WORK_MAX_SIDE and sk.scale == pytest.approx(
        WORK_MAX_SIDE / max(crop[2] - crop[0], crop[3] - crop[1]), rel=0.01
    )
    assert sk.lines.any()


def test_vector_drawings_are_read_at_their_own_scale(tmp_path):
    import cairosvg

    svg = (SKETCHES / "goal_00.svg").read_text()
    mm = svg.replace('width="224" height="224"', 'width="59.27mm" height="59.27mm"', 1)  # 224 px at 96 dpi
    (tmp_path / "mm.svg").write_text(mm)
    assert read_page(tmp_path / "mm.svg", dpi=96).shape == (224, 224)
    assert read_page(tmp_path / "mm.svg", dpi=192).shape == (448, 448)
    cairosvg.svg2pdf(url=str(SKETCHES / "goal_00.svg"), write_to=str(tmp_path / "vector.pdf"))  # 168 x 168 pt
    grey = read_page(tmp_path / "vector.pdf", dpi=150)
    assert grey.shape == (350, 350) and (grey < 0.5).any()
    # the PDF's lines where the PNG's are, at the scale 150 / 96
    png = cv2.resize(_drawing(), (350, 350), interpolation=cv2.INTER_NEAREST) < 128
    r, c = np.nonzero(grey < 0.5)
    assert np.mean(cv2.distanceTransform((~png).astype(np.uint8), cv2.DIST_L2, 3)[r, c]) < 2.0


def test_bad_pages_and_crops_are_one_line_errors(tmp_path):
    page, _ = two_step_page()
    Image.fromarray(page).save(tmp_path / "p.pdf", "PDF", resolution=150, save_all=True, append_images=[Image.fromarray(page)])
    Image.fromarray(page).save(tmp_path / "p.png")
    (tmp_path / "junk.pdf").write_bytes(b"%PDF-1.4 not really")
    (tmp_path / "locked.pdf").write_bytes(encrypted_pdf())
    Image.fromarray(np.full((400, 400), 240, np.uint8)).save(tmp_path / "blank.png")
    text = np.full((400, 600), 255, np.uint8)
    cv2.putText(text, "Keep this manual", (40, 200), cv2.FONT_HERSHEY_SIMPLEX, 1.0, 0, 2)
    cv2.imwrite(str(tmp_path / "text.png"), text)
    cases = [
        (lambda: read_page(tmp_path / "p.pdf", page=3), "has 2 page"),
        (lambda: read_page(tmp_path / "p.png", page=2), "has 1 page"),
        (lambda: read_page(tmp_path / "junk.pdf"), "not a readable PDF"),
        (lambda: read_page(tmp_path / "locked.pdf"), "password"),
        (lambda: read_page(tmp_path / "p.pdf", dpi=20), "from 50 to 1200"),
        (lambda: read_page(tmp_path / "p.pdf", dpi=5000), "from 50 to 1200"),
        (lambda: step_image(tmp_path / "p.png", crop=[0, 0, 2000, 100]), "outside the page"),
        (lambda: step_image(tmp_path / "p.png", crop=[10, 10, 20, 300]), "at least 16 px"),
        (lambda: step_image(tmp_path / "p.png", crop=[10, 10, 300]), "4 integers"),
        (lambda: step_image(tmp_path / "p.png", crop=[10, 10.5, 300, 300]), "4 integers"),
        (lambda: step_image(tmp_path / "p.png", crop=[300, 10, 10, 300]), "x0 < x1"),
        (lambda: step_image(tmp_path / "p.png"), r"holds 2 drawings .*\[.*\].*give each step a 'crop'"),
        (lambda: step_image(tmp_path / "text.png"), "holds 0 drawings"),
    ]
    for call, message in cases:
        with pytest.raises(PageError, match=message) as info:
            call()
        assert "\n" not in str(info.value)
    with pytest.raises(SketchError, match="blank"):
        step_image(tmp_path / "blank.png")


def test_a_page_of_three_steps_is_read_in_order():
    """Two steps in the top row, one below: boxes in reading order (row by row, left to right)."""
    page = np.full((760, 900), 245, np.uint8)
    spots = [(520, 60), (60, 80), (300, 420)]  # pasted out of order
    boxes = [_paste(page, _drawing(f"goal_0{k}"), x, y) for k, (x, y) in enumerate(spots)]
    for k, (x, y) in enumerate(spots):
        cv2.putText(page, f"{k + 1}.", (x - 40, y + 20), cv2.FONT_HERSHEY_SIMPLEX, 1.2, 0, 2)
    regions = find_drawings(page_dark(page / 255.0, "page"))
    assert len(regions) == 3
    for r, k in zip(regions, (1, 0, 2)):
        assert _contains(r.box, boxes[k]) and _contains(boxes[k], r.lines_box)


def test_a_noisy_askew_scan_is_split_too():
    """The two-step page scanned at 2.5x, 1.5 deg askew (its border too), with noise and JPEG."""
    page, truth = two_step_page()
    big = cv2.resize(page, None, fx=2.5, fy=2.5, interpolation=cv2.INTER_CUBIC)
    m = cv2.getRotationMatrix2D((big.shape[1] / 2, big.shape[0] / 2), 1.5, 1.0)
    big = cv2.warpAffine(big, m, big.shape[::-1], borderValue=232)
    big = np.clip(big + np.random.default_rng(0).normal(0, 8, big.shape), 0, 255).astype(np.uint8)
    big = cv2.imdecode(cv2.imencode(".jpg", big, [cv2.IMWRITE_JPEG_QUALITY, 70])[1], cv2.IMREAD_GRAYSCALE)
    regions = find_drawings(page_dark(big / 255.0, "scan"))
    assert len(regions) == 2
    for r, box in zip(regions, truth):
        # the drawing turned about the page centre moves by up to ~30 px at 2.5x: its lines box
        # stays within 40 px of the pasted box's
        assert max(abs(a - 2.5 * b) for a, b in zip(r.lines_box, box)) < 40


@pytest.mark.parametrize(
    "template", ["A4_Landscape_ISO7200TD.svg", "A4_Portrait_ISO7200TD.svg", "A4_LandscapeTD.svg", "A4_IRAM4504.svg"]
)
def test_freecad_drawing_sheets_give_their_drawing_not_the_sheet(template):
    from tests.sheets import FREECAD_TEMPLATES, freecad_sheet

    sample = cv2.imread(str(FREECAD / "sketches" / "goal_00.png"), cv2.IMREAD_GRAYSCALE)
    sheet = freecad_sheet(template, sample, (400, 300))
    if sheet is None:
        pytest.skip(f"FreeCAD's TechDraw templates are not installed ({FREECAD_TEMPLATES}; apt-get install freecad)")
    (region,) = find_drawings(page_dark(sheet / 255.0, template))
    x0, y0, x1, y1 = region.box
    assert x0 >= 370 and y0 >= 270 and x1 <= 400 + 224 + 30 and y1 <= 300 + 224 + 30, region.box
