import numpy as np
import pytest

from sketch2pose.drawing.distance import distance_to_lines, moved_part_distance
from sketch2pose.drawing.shift_search import ShiftSearch, shifted_moved_distance
from sketch2pose.errors import Sketch2PoseError


def _square(shape, r0, c0, size):
    img = np.zeros(shape, bool)
    img[r0, c0 : c0 + size] = img[r0 + size, c0 : c0 + size + 1] = True
    img[r0 : r0 + size, c0] = img[r0 : r0 + size, c0 + size] = True
    return img


def test_shifted_moved_distance_finds_the_shift_and_matches_the_formula():
    shape = (64, 64)
    placed = _square(shape, 5, 5, 10)
    part_goal = _square(shape, 30, 40, 12)
    goal = placed | part_goal
    residual = goal & (distance_to_lines(placed) > 3)
    moved = _square(shape, 10, 30, 12)  # the part drawn 20 rows up, 10 cols left of the goal
    best = shifted_moved_distance(distance_to_lines(goal), residual, moved, distance_to_lines(placed))
    d, (dr, dc) = best[0]
    assert (dr, dc) == (20, 10) and d == pytest.approx(0.0)
    # The exact rescoring is moved_part_distance of the drawing with the part shifted.
    for d, (dr, dc) in best[1:]:
        shifted = np.roll(moved, (dr, dc), axis=(0, 1))
        want = moved_part_distance(distance_to_lines(goal), residual, placed | shifted, shifted)
        assert d == pytest.approx(want, abs=1e-4) and d > 0


def _case(rng, shape=(224, 224)):
    placed = _square(shape, *rng.integers(5, 100, 2), int(rng.integers(10, 60)))
    size = int(rng.integers(10, 80))
    goal = placed | _square(shape, *rng.integers(0, shape[0] - size - 1, 2), size)
    moved = _square(shape, *rng.integers(0, shape[0] - size - 1, 2), size)
    return distance_to_lines(goal), goal & (distance_to_lines(placed) > 3), moved, distance_to_lines(placed), placed


def test_every_other_shift_walked_downhill_finds_what_every_shift_finds():
    rng = np.random.default_rng(0)
    for _ in range(40):
        goal_dt, residual, moved, placed_dt, placed = _case(rng)
        full = ShiftSearch(goal_dt, residual, placed_dt).search(moved, top=3)
        coarse = ShiftSearch(goal_dt, residual, placed_dt, step=2).search(moved, top=3)
        assert coarse[0][0] == pytest.approx(full[0][0], abs=1e-9)
        # each find is d(s) exactly (moved_part_distance of the part drawn there)
        for d, (dr, dc) in coarse:
            shifted = np.roll(moved, (dr, dc), axis=(0, 1))
            assert d == pytest.approx(moved_part_distance(goal_dt, residual, placed | shifted, shifted), abs=1e-6)


def test_one_search_serves_many_drawings_and_refuses_bad_input():
    rng = np.random.default_rng(1)
    goal_dt, residual, moved, placed_dt, _ = _case(rng)
    search = ShiftSearch(goal_dt, residual, placed_dt, step=2)
    assert search.search(moved) == search.search(moved)
    assert search.search(moved, top=3) == shifted_moved_distance(goal_dt, residual, moved, placed_dt, top=3, step=2)
    with pytest.raises(Sketch2PoseError, match="draws no line"):
        search.search(np.zeros_like(moved))
    with pytest.raises(Sketch2PoseError, match="moved lines are"):
        search.search(moved[:10])
    with pytest.raises(Sketch2PoseError, match="step must be"):
        ShiftSearch(goal_dt, residual, step=0)


def test_subpixel_shifts_find_the_bottom_of_a_v_between_pixels():
    # A goal whose distance map is the V |col - 20.3| + |row - 15.8| (two lines crossing between
    # pixels): a one-pixel drawing at (10, 10) fits best shifted by (5.8, 10.3).
    rows, cols = np.mgrid[0:40, 0:40].astype(float)
    goal_dt = np.abs(cols + 0.5 - 20.8) + np.abs(rows + 0.5 - 16.3)
    moved = np.zeros((40, 40), bool)
    moved[10, 10] = True
    whole = ShiftSearch(goal_dt, np.zeros_like(moved)).search(moved, top=1)
    ((d, (dr, dc)),) = ShiftSearch(goal_dt, np.zeros_like(moved)).search(moved, top=1, subpixel=True)
    assert whole[0][1] == (6, 10) and d == pytest.approx(whole[0][0])
    assert (dr, dc) == (pytest.approx(5.8, abs=1e-9), pytest.approx(10.3, abs=1e-9))


def test_at_many_shifts_is_the_exact_distance_at_each(rng):
    g_dt, residual, moved, p_dt, placed = _case(rng)
    search = ShiftSearch(g_dt, residual, p_dt)
    shifts = [(int(a), int(b)) for a, b in rng.integers(-40, 40, (50, 2))] + [(500, -500)]  # the last: clipped
    got = search.at(moved, shifts)
    for (dr, dc), d in zip(shifts[:-1], got):
        shifted = np.zeros_like(moved)
        src = moved[max(0, -dr) : moved.shape[0] - max(0, dr), max(0, -dc) : moved.shape[1] - max(0, dc)]
        shifted[max(0, dr) : max(0, dr) + src.shape[0], max(0, dc) : max(0, dc) + src.shape[1]] = src
        if shifted.sum() == moved.sum():  # lines that leave the image count as `far`: compared only where none do
            want = moved_part_distance(g_dt, residual, placed | shifted, shifted)
            assert d == pytest.approx(want, abs=1e-4)
    assert got[-1] == pytest.approx(search.at(moved, [(224, -224)])[0])
    assert search.at(moved, []) == []
