"""benchmarks/pages.py and benchmarks/real_inputs.py: pages hold the drawings where their boxes say,
the layout is deterministic under its seed, and the problem files say what each setting gives."""

import importlib
import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def _module(name: str):
    """benchmarks/NAME.py as the module NAME (real_inputs imports its helper `pages` from beside it)."""
    sys.path.insert(0, str(BENCH))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(BENCH))


@pytest.fixture(scope="module")
def pages():
    return _module("pages")


@pytest.fixture(scope="module")
def real_inputs():
    return _module("real_inputs")


def _figure(pages, i: int):
    """A seeded line drawing: boxes and strokes, black on white, drawn at any side."""

    def draw(side: int) -> np.ndarray:
        rng = np.random.default_rng(i)
        img = np.full((side, side), 255, np.uint8)
        width = max(1, round(side / 112))
        for _ in range(6):
            (x0, y0), (x1, y1) = (rng.uniform(0.15, 0.85, (2, 2)) * side).astype(int)
            if rng.random() < 0.5:
                cv2.rectangle(img, (x0, y0), (x1, y1), 0, width)
            else:
                cv2.line(img, (x0, y0), (x1, y1), 0, width)
        return img

    return pages.Figure(f"toy_{i}/0", i + 1, f"Fit part {i} to the base.", draw)


def _near(a: np.ndarray, b: np.ndarray, px: int) -> float:
    """The share of a's pixels within `px` [px] of one of b's."""
    grown = cv2.dilate(b.astype(np.uint8), np.ones((2 * px + 1, 2 * px + 1), np.uint8)).astype(bool)
    return float((a & grown).sum() / max(a.sum(), 1))


@pytest.mark.parametrize("dpi", [150, 300])
def test_crops_hold_their_drawings(pages, dpi):
    figs = [_figure(pages, i) for i in range(5)]
    ps = pages.lay_out(figs, dpi, seed=3)
    side = pages.mm_to_px(65.0, dpi)
    assert ps.pages[0].shape == (pages.mm_to_px(297.0, dpi), pages.mm_to_px(210.0, dpi))
    counts = np.bincount([p.page for p in ps.placements.values()])
    assert len(ps.pages) == len(counts) and all(2 <= c <= 3 for c in counts)
    for fig in figs:
        p, drawing = ps.placements[fig.key], ps.drawings[fig.key]
        page = ps.pages[p.page]
        assert drawing.shape == (side, side) and 0.3 <= abs(p.angle_deg) <= 1.5
        # Registered back through the placement's map, the page shows the drawing.
        lines, got = drawing < 128, pages.deskewed(page, p) < 128
        assert _near(got, lines, 1) > 0.99 and _near(lines, got, 1) > 0.99
        # Every line pixel of the drawing lands inside its crop box, with the margin to spare.
        rows, cols = np.nonzero(lines)
        xy = p.to_page(np.stack([cols + 0.5, rows + 0.5], 1))
        x0, y0, x1, y1 = p.crop
        margin = pages.mm_to_px(4.0, dpi) - 1
        assert (xy[:, 0] >= x0 + margin).all() and (xy[:, 0] <= x1 - margin).all()
        assert (xy[:, 1] >= y0 + margin).all() and (xy[:, 1] <= y1 - margin).all()
        # ... and the crop holds nothing else: no step number, no caption, no other drawing.
        box = pages.crop(page, p) < 128
        kept = cv2.morphologyEx(box.astype(np.uint8), cv2.MORPH_OPEN, np.ones((2, 2), np.uint8)).astype(bool)
        ink = np.zeros(page.shape, bool)
        ink[np.clip(xy[:, 1].astype(int), 0, page.shape[0] - 1), np.clip(xy[:, 0].astype(int), 0, page.shape[1] - 1)] = True
        assert _near(kept, ink[y0:y1, x0:x1], 3) > 0.99


def test_layout_is_deterministic_under_its_seed(pages):
    figs = [_figure(pages, i) for i in range(4)]
    a, b = pages.lay_out(figs, 150, seed=7), pages.lay_out(figs, 150, seed=7)
    assert len(a.pages) == len(b.pages) and all(np.array_equal(x, y) for x, y in zip(a.pages, b.pages))
    assert a.placements == b.placements
    c = pages.lay_out(figs, 150, seed=8)
    assert c.placements != a.placements or not np.array_equal(c.pages[0], a.pages[0])
    single = pages.lay_out(figs, 150, paper="A5", per_page=(1, 1), seed=7)
    assert len(single.pages) == 4 and single.pages[0].shape == (1240, 874)


def test_problem_files_give_what_each_setting_says(real_inputs, pages, tmp_path):
    from sketch2pose.drawing.distance import distance_to_lines
    from sketch2pose.drawing.render import LineRenderer
    from sketch2pose.drawing.scene import Scene
    from sketch2pose.problem import load_problem

    srcs = real_inputs.sources(["freecad/goal_00", "seen/plate_peg"])
    figs = real_inputs.figures(srcs)
    sets = {
        "multi": pages.lay_out(figs, 150, seed=[0, 150, 0]),
        "single": pages.lay_out(figs, 150, paper="A5", per_page=(1, 1), seed=[0, 150, 1]),
    }
    paths = real_inputs.write_problems(srcs, sets, 150, tmp_path, list(real_inputs.SETTINGS), pdf=True)
    assert len(paths) == 2 * len(real_inputs.SETTINGS)
    for src in srcs:
        p = sets["multi"].placements[f"{src.name}/0"]
        crop = json.loads(paths[("crop", src.name)].read_text())
        assert set(crop["camera"]) == set(real_inputs.DIRECTIONS) and crop["steps"][0]["crop"] == list(p.crop)
        pdf = json.loads(paths[("pdf", src.name)].read_text())["steps"][0]
        assert pdf["page"] == p.page + 1 and pdf["dpi"] == 150 and pdf["sketch"].endswith(".pdf")
        alone = json.loads(paths[("alone", src.name)].read_text())["steps"][0]
        assert "crop" not in alone and alone["sketch"].endswith(".png")
    # The baseline is the current format: its camera draws the parts onto the registered crop.
    problem = load_problem(paths[("full", "seen/plate_peg")])
    truth = srcs[1].truth
    assert problem.camera.image_size == (p.side, p.side)
    with Scene(list(problem.parts), problem.camera) as scene:
        drawn = LineRenderer(scene).draw({**problem.known, **truth}).lines
    sketch = problem.load_sketch(0).lines
    assert distance_to_lines(sketch)[drawn].mean() < 1.0 and distance_to_lines(drawn)[sketch].mean() < 1.0


@pytest.mark.slow  # solves 2 problems in 4 settings (about a minute); run by make test-slow
def test_quick_run_writes_its_report(tmp_path):
    out = tmp_path / "real_inputs.json"
    subprocess.run([sys.executable, str(BENCH / "real_inputs.py"), "--quick", "--out", str(out)], check=True)
    report = json.loads(out.read_text())
    full = report["summary"]["full | 150"]
    assert full["steps"] == 2 and full["success_adds"] == 1.0
    assert {r["setting"] for r in report["rows"]} == set(report["config"]["settings"])
