import numpy as np

from sketch2pose.solver.coarse import coarse_orientations, shift_mask


def test_shift_mask_moves_and_drops_what_leaves():
    m = np.zeros((5, 6), bool)
    m[0, 0] = m[4, 5] = m[2, 3] = True
    out = shift_mask(m, 1, -2)
    assert out[3, 1]  # (2, 3) -> (3, 1)
    assert out.sum() == 1  # (0, 0) -> (1, -2) and (4, 5) -> (5, 3) leave the image
    assert np.array_equal(shift_mask(m, 0, 0), m)
    assert not shift_mask(m, 10, 0).any()


def test_coarse_orientations_are_the_24_quarter_turns_once():
    Rs = coarse_orientations([np.eye(3), np.eye(3)])
    assert len(Rs) == 24
    assert all(np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0) for R in Rs)
