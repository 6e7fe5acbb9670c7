import numpy as np
import pytest

from sketch2pose.drawing.distance import (
    chamfer_distance,
    line_iou,
    skeleton_chamfer,
    thesis_distance,
)


def _img(points, shape=(20, 20)):
    a = np.zeros(shape, bool)
    for r, c in points:
        a[r, c] = True
    return a


def test_thesis_distance_hand_cases():
    assert thesis_distance(_img([(0, 0)]), _img([(0, 0)])) == 0.0
    assert thesis_distance(_img([(0, 0)]), _img([(3, 4)])) == pytest.approx(5.0)
    # P = {(0,0), (0,2)}, N = {(0,1)}: mean of 1 and 1
    assert thesis_distance(_img([(0, 0), (0, 2)]), _img([(0, 1)])) == pytest.approx(1.0)
    # shared pixels do not count: G = {(5,5),(0,0)}, C = {(5,5),(0,6)} -> |(0,0)-(0,6)| = 6
    assert thesis_distance(_img([(5, 5), (0, 0)]), _img([(5, 5), (0, 6)])) == pytest.approx(6.0)
    # P = {(0,0),(0,3)}, N = {(4,0),(4,3)}: pairs 4, 5, 5, 4
    assert thesis_distance(_img([(0, 0), (0, 3)]), _img([(4, 0), (4, 3)])) == pytest.approx(4.5)


def test_thesis_distance_fft_is_exact(rng):
    g, c = rng.random((224, 224)) < 0.04, rng.random((224, 224)) < 0.04
    assert thesis_distance(g, c) == pytest.approx(thesis_distance(g, c, method="direct"), rel=1e-12)


def test_thesis_distance_when_one_set_is_empty():
    g = _img([(0, 0), (0, 4)])
    c = _img([(0, 0)])  # C lacks (0,4): N is empty and replaced by C's lines
    assert thesis_distance(g, c) == pytest.approx(4.0)
    assert thesis_distance(g, np.zeros_like(g)) == pytest.approx(np.hypot(20, 20))


def test_chamfer_hand_cases():
    a, b = _img([(0, 0)]), _img([(3, 4)])
    assert chamfer_distance(a, b) == pytest.approx(5.0)
    line = np.zeros((30, 30), bool)
    line[10, 5:25] = True
    shifted = np.roll(line, 1, axis=0)
    assert chamfer_distance(line, shifted) == pytest.approx(1.0)
    assert chamfer_distance(line, line) == 0.0
    # A = {(0,0),(0,1)}, B = {(0,0)}: A->B = (0+1)/2, B->A = 0 -> 0.25
    assert chamfer_distance(_img([(0, 0), (0, 1)]), _img([(0, 0)])) == pytest.approx(0.25)
    assert chamfer_distance(_img([(0, 0), (0, 1)]), _img([(0, 0)]), percentile=100) == pytest.approx(1.0)
    assert chamfer_distance(np.zeros((5, 5), bool), np.zeros((5, 5), bool)) == 0.0


def test_line_iou():
    line = np.zeros((30, 30), bool)
    line[10, 5:25] = True
    assert line_iou(line, line) == 1.0
    shifted = np.roll(line, 1, axis=0)
    assert line_iou(line, shifted, tolerance_px=0) == 0.0
    assert line_iou(line, shifted, tolerance_px=1.0) == 1.0
    far = np.roll(line, 10, axis=0)
    assert line_iou(line, far, tolerance_px=2) == 0.0
    half = line.copy()
    half[10, 15:25] = False  # m_A = 10, m_B = 10 of |A| = 20, |B| = 10 -> 10 / 20
    assert line_iou(line, half, tolerance_px=0) == pytest.approx(0.5)


def test_skeleton_chamfer_ignores_width():
    thin = np.zeros((40, 40), bool)
    thin[20, 5:35] = True
    thick = thin | np.roll(thin, 1, 0) | np.roll(thin, -1, 0)
    assert skeleton_chamfer(thin, thick) < 0.1


def test_shape_mismatch_raises():
    from sketch2pose.errors import Sketch2PoseError

    with pytest.raises(Sketch2PoseError, match="equal shape"):
        chamfer_distance(np.zeros((4, 4), bool), np.zeros((5, 5), bool))
