"""solver.evidence: acceptance of a drawing by the sketch's own noise (pure functions on masks)."""

import cv2
import numpy as np

from sketch2pose.solver.evidence import (
    MISSING_MARGIN,
    explains,
    line_width,
    near_box,
    noise_floor,
    regions,
    tolerance_px,
)
from sketch2pose.solver.evidence import evidence as evidence_of


def _lines(shape=(224, 224), segments=(((40, 60), (180, 60)), ((40, 60), (40, 170)), ((40, 170), (180, 170)))):
    img = np.zeros(shape, np.uint8)
    for a, b in segments:
        cv2.line(img, a, b, 1, 1)
    return img.astype(bool)


def test_explains_is_the_floor_plus_the_margin():
    assert explains(0.10, 0.04, 0.06) and not explains(0.1001, 0.04, 0.06)
    assert explains(0.0, 0.0, 0.0)


def test_the_band_grows_with_the_sketch_line_width_and_its_dashes():
    assert tolerance_px(2.0, 3.0) == 2.5
    assert tolerance_px(6.0, 3.0) == 4.0  # lines three times as thick
    assert tolerance_px(1.0, 1.5) == 2.0  # never under 2 px


def test_line_width_of_a_stroke_is_its_area_over_its_length():
    img = np.zeros((100, 100), bool)
    img[48:52, 10:90] = True
    assert abs(line_width(img) - 4.0) < 0.3


def test_a_drawing_equal_to_the_sketch_is_explained():
    sketch = _lines()
    ev = evidence_of(sketch, sketch, sketch, noise_floor(sketch, None, 2.0, 3.0))
    assert ev.explained and ev.missing == 0.0 and ev.unexplained == 0.0 and ev.mean_px == 0.0 and not ev.regions


def test_a_drawing_moved_off_its_lines_is_not_explained_and_says_why():
    sketch = _lines()
    moved = np.roll(sketch, 6, axis=1)
    ev = evidence_of(sketch, moved, moved, noise_floor(sketch, None, 2.0, 3.0))
    assert not ev.explained and ev.missing > MISSING_MARGIN and "not in the sketch" in ev.why


def test_a_stray_line_beside_the_part_is_a_marked_unexplained_region():
    part = _lines()
    sketch = part | _lines(segments=(((190, 80), (196, 150)),))
    ev = evidence_of(sketch, part, part, noise_floor(sketch, None, 2.0, 3.0))
    assert not ev.explained and ev.missing == 0.0 and ev.unexplained > 0.1
    (g,) = [g for g in ev.regions if g.kind == "unexplained"]
    assert g.box[0] >= 188 and g.box[2] <= 198 and g.length_px >= 60


def test_the_floor_is_what_the_placed_parts_leave_of_their_own_lines():
    sketch = _lines()
    placed = _lines(segments=(((40, 60), (180, 60)), ((40, 100), (180, 100))))  # one line the sketch lacks
    floor = noise_floor(sketch, placed, 2.0, 3.0)
    assert 0.4 < floor.share < 0.6 and floor.placed_px == int(placed.sum())
    assert noise_floor(sketch, None, 2.0, 3.0).share == 0.0


def test_a_noisy_floor_widens_what_counts_as_explained():
    sketch = _lines()
    part = sketch.copy()
    part[100:140, 100:103] = True  # a short stretch the sketch lacks: 40 of the part's ~390 px
    clean = evidence_of(sketch, part, part, noise_floor(sketch, None, 2.0, 3.0))
    assert not clean.explained
    noisy_placed = _lines(segments=(((40, 60), (180, 60)), ((60, 90), (70, 130))))
    noisy = noise_floor(sketch, noisy_placed, 2.0, 3.0)
    assert noisy.share > 0.1
    assert evidence_of(sketch, part, part, noisy).missing == clean.missing


def test_regions_join_across_small_gaps_and_drop_short_ones():
    mask = np.zeros((50, 50), bool)
    mask[10, 5:15] = mask[10, 17:27] = True  # one dashed stretch, gaps of 2 px
    mask[40, 40:42] = True  # a speck
    (g,) = regions(mask, "missing", 2.5, 5)
    assert g.box == (5, 10, 27, 11) and g.length_px == 20


def test_near_box_grows_the_lines_box():
    lines = np.zeros((100, 100), bool)
    lines[40:60, 40:60] = True
    assert near_box(lines) == (32, 32, 68, 68)
    assert near_box(np.zeros((10, 10), bool)) is None


def test_a_part_drawing_only_the_placed_parts_lines_is_found_on_them():
    """An insert flush in a pocket draws the pocket's outline, which the placed part draws too:
    its drawing explains the sketch wherever a like pocket is (`on_placed` near 1); a part with
    lines of its own is not on them."""
    pocket = _lines(segments=(((60, 60), (120, 60)), ((60, 60), (60, 120)), ((60, 120), (120, 120)), ((120, 60), (120, 120))))
    placed = pocket | _lines(segments=(((20, 20), (200, 20)), ((20, 20), (20, 200))))
    floor = noise_floor(placed, placed, 2.0, 3.0)
    flush = evidence_of(placed, placed, pocket, floor, placed)
    assert flush.explained and flush.on_placed > 0.95
    peg = _lines(segments=(((140, 140), (190, 140)), ((140, 140), (140, 190))))
    own = evidence_of(placed | peg, placed | peg, peg, floor, placed)
    assert own.on_placed < 0.05
