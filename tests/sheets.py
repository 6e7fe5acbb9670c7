"""Drawing sheets for the page tests: a border with zone marks and a title block joined to it,
in the manner of ISO 5457 / ISO 7200 (drawn here), or FreeCAD TechDraw's own A4 templates
(rendered from the system's FreeCAD where it is installed)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

FREECAD_TEMPLATES = Path("/usr/share/freecad/Mod/TechDraw/Templates")


def iso_sheet(drawing: np.ndarray, at: tuple[int, int], size: tuple[int, int] = (1169, 827), zones: int = 8) -> np.ndarray:
    """An A4 landscape sheet at 100 dpi (grey, white paper) with `drawing` pasted at `at` (x, y):
    a 2 px border 10 mm in, zone ticks and letters in the margin, and a title block of cells
    with text in the bottom right corner, its lines joined to the border."""
    w, h = size
    page = np.full((h, w), 255, np.uint8)
    m = 40  # 10 mm at 100 dpi
    cv2.rectangle(page, (m, m), (w - m, h - m), 0, 2)
    for k in range(1, zones):
        x, y = m + k * (w - 2 * m) // zones, m + k * (h - 2 * m) // 6
        cv2.line(page, (x, m - 12), (x, m), 0, 1)
        cv2.line(page, (x, h - m), (x, h - m + 12), 0, 1)
        if k < 6:
            cv2.line(page, (m - 12, y), (m, y), 0, 1)
            cv2.putText(page, "ABCDEF"[k - 1], (10, y - 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, 0, 1)
        cv2.putText(page, str(k), (x - 30, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.5, 0, 1)
    x0, y0 = w - m - 720, h - m - 130  # the title block: 180 x 32 mm
    cv2.rectangle(page, (x0, y0), (w - m, h - m), 0, 2)
    for y in (y0 + 40, y0 + 85):
        cv2.line(page, (x0, y), (w - m, y), 0, 1)
    for x in (x0 + 240, x0 + 480, x0 + 600):
        cv2.line(page, (x, y0), (x, h - m), 0, 1)
    labels = ("Created by", "Title", "Size A4", "Sheet 1/1", "Part number 0001", "Drawing no. 42", "Date 2026-12-24", "Rev A")
    for k, text in enumerate(labels):
        cv2.putText(page, text, (x0 + 8 + 240 * (k % 3), y0 + 28 + 45 * (k // 3)), cv2.FONT_HERSHEY_SIMPLEX, 0.6, 0, 1)
    dh, dw = drawing.shape
    x, y = at
    page[y : y + dh, x : x + dw] = np.minimum(page[y : y + dh, x : x + dw], drawing)
    return page


def freecad_sheet(template: str, drawing: np.ndarray, at: tuple[int, int], dpi: float = 100.0) -> np.ndarray | None:
    """FreeCAD's TechDraw template `template` (e.g. A4_Landscape_ISO7200TD.svg) rendered at `dpi`
    with `drawing` pasted at `at`; None where FreeCAD's templates are not installed."""
    path = FREECAD_TEMPLATES / template
    if not path.is_file():
        return None
    import cairosvg

    png = cairosvg.svg2png(url=str(path), dpi=dpi, background_color="white")
    page = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE)
    dh, dw = drawing.shape
    x, y = at
    page[y : y + dh, x : x + dw] = np.minimum(page[y : y + dh, x : x + dw], drawing)
    return page
