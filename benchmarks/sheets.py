"""Drawing sheets of other programs: is each drawing on a CAD sheet found, and only it?

    python benchmarks/sheets.py [--drawings 1 2 3] [--seed 0] [--out results/sheets.json]

Every FreeCAD TechDraw template installed (`apt-get install freecad`: ISO 7200, EN/FR/IT, IRAM,
ANSI, Arch and US Letter sheets, A0 to A4, landscape and portrait: their borders, zone marks,
title blocks and parts lists) rendered with its longer side at 1754 px (A4 at 150 dpi), and 1 to
3 step drawings of the FreeCAD sample (its own TechDraw drawings, 224 px, drawn at 1 to 2 times
that) pasted at seeded places in the sheet's drawing area (`drawing.layout.drawing_area`, else
the middle of the sheet), apart from each other. A page is split right when exactly the pasted
drawings are found, in reading order, each found box holding its drawing's ink and at most 25 %
larger than it. Target (issue 36): >= 95 % of pages split right.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import cv2
import numpy as np

from sketch2pose import progress
from sketch2pose.drawing.layout import drawing_area, find_drawings, reading_order
from sketch2pose.drawing.page import page_dark
from sketch2pose.errors import SketchError
from sketch2pose.progress import Bar

ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = Path("/usr/share/freecad/Mod/TechDraw/Templates")
SKETCHES = ROOT / "tests" / "data" / "freecad_sample" / "sketches"
LONG_SIDE = 1754  # px: A4 at 150 dpi


def render_template(path: Path) -> np.ndarray:
    import cairosvg

    png = cairosvg.svg2png(url=str(path), background_color="white")
    probe = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE)
    h, w = probe.shape
    size = {"output_width": LONG_SIDE} if w >= h else {"output_height": LONG_SIDE}
    png = cairosvg.svg2png(url=str(path), background_color="white", **size)
    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE)


def place(sheet: np.ndarray, drawings: list[np.ndarray], rng: np.random.Generator) -> list[tuple[int, int, int, int]] | None:
    """Paste the drawings at seeded free places of the drawing area; their ink boxes (x0, y0, x1, y1)."""
    h, w = sheet.shape
    try:
        area = drawing_area(page_dark(sheet / 255.0, "sheet"))
    except SketchError:  # a blank template renders as white paper: no sheet to find
        area = None
    if area is None:
        area = np.zeros((h, w), bool)
        area[h // 8 : 7 * h // 8, w // 8 : 7 * w // 8] = True
    taken = np.zeros((h, w), bool)
    boxes = []
    for d in drawings:
        dh, dw = d.shape
        for _ in range(200):
            x, y = int(rng.integers(0, w - dw)), int(rng.integers(0, h - dh))
            gap = 40
            window = (slice(max(0, y - gap), y + dh + gap), slice(max(0, x - gap), x + dw + gap))
            if area[y : y + dh, x : x + dw].all() and not taken[window].any():
                break
        else:
            return None
        taken[y : y + dh, x : x + dw] = True
        sheet[y : y + dh, x : x + dw] = np.minimum(sheet[y : y + dh, x : x + dw], d)
        ys, xs = np.nonzero(d < 128)
        boxes.append((x + int(xs.min()), y + int(ys.min()), x + int(xs.max()) + 1, y + int(ys.max()) + 1))
    return boxes


def judged(found: list, placed: list) -> tuple[bool, str]:
    if len(found) != len(placed):
        return False, f"{len(found)} drawings found, {len(placed)} placed"
    order = reading_order(placed)  # the steps take the drawings in this order
    for region, i in zip(found, order):
        x0, y0, x1, y1 = region.box
        a0, b0, a1, b1 = placed[i]
        if not (x0 <= a0 and y0 <= b0 and x1 >= a1 and y1 >= b1):
            return False, f"box {list(region.box)} misses drawing {list(placed[i])}"
        if (x1 - x0) * (y1 - y0) > 1.25 * 1.44 * (a1 - a0) * (b1 - b0):  # its 10 % margin each way, then 25 %
            return False, f"box {list(region.box)} far larger than drawing {list(placed[i])}"
    return True, ""


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--drawings", nargs="+", type=int, default=[1, 2, 3], help="drawings a sheet")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "sheets.json")
    progress.add_arguments(ap)
    args = ap.parse_args(argv)
    progress.start("benchmarks/sheets.py", args, argv, at_exit=True)
    if not TEMPLATES.is_dir():
        print(
            f"benchmarks/sheets.py: FreeCAD's templates are not installed ({TEMPLATES}; apt-get install freecad)", file=sys.stderr
        )
        return {}
    templates = sorted(p for p in TEMPLATES.glob("*.svg") if p.name != "HowToExample.svg")
    samples = [cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in sorted(SKETCHES.glob("goal_0*.png")) if ".visible" not in p.name]
    rng = np.random.default_rng(args.seed)
    rows = []
    for path, n in (bar := Bar([(t, n) for t in templates for n in args.drawings], desc="sheets", unit="sheet")):
        bar.note(f"{path.name} x{n}")
        sheet = render_template(path)
        drawings = []
        for _ in range(n):
            d = samples[int(rng.integers(len(samples)))]
            s = float(rng.uniform(1.0, 2.0))
            drawings.append(cv2.resize(d, None, fx=s, fy=s, interpolation=cv2.INTER_AREA))
        placed = place(sheet, drawings, rng)
        if placed is None:
            rows.append({"template": path.name, "drawings": n, "ok": None, "why": "no room for the drawings"})
            continue
        found = find_drawings(page_dark(sheet / 255.0, path.name))
        ok, why = judged(found, placed)
        rows.append({"template": path.name, "drawings": n, "ok": ok, "why": why, "size": list(sheet.shape[::-1])})
    tried = [r for r in rows if r["ok"] is not None]
    rate = sum(r["ok"] for r in tried) / max(1, len(tried))
    for n in args.drawings:
        sub = [r for r in tried if r["drawings"] == n]
        print(f"{n} drawing(s) a sheet: {sum(r['ok'] for r in sub)}/{len(sub)} split right")
    for r in tried:
        if not r["ok"]:
            print(f"  {r['template']} x{r['drawings']}: {r['why']}")
    print(f"all: {100 * rate:.1f} % of {len(tried)} sheets split right ({len(rows) - len(tried)} without room); target 95 %")
    out = {"command": "python " + " ".join([f"benchmarks/{Path(__file__).name}", *(argv if argv is not None else sys.argv[1:])]),
           "templates": len(templates), "split_right": rate, "rows": rows}  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1))
    print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
