import numpy as np

from sketch2pose.drawing.centres import centre_lines
from sketch2pose.drawing.render import stamp
from sketch2pose.drawing.sketch import canonical_lines


def _line(angle_deg: float, offset: float, width: int, size: int = 96):
    """A straight line through (48 + offset, 48) at angle_deg, drawn as the renderer does."""
    d = np.array([np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))])
    t = np.arange(-40, 40, 0.25)
    p = np.array([48.0 + offset, 48.0]) + t[:, None] * d
    return stamp((size, size), p[:, 0], p[:, 1], width), p, d


def _normal_errors(angle_deg, offset, width):
    lines, _, d = _line(angle_deg, offset, width)
    _, skeleton = canonical_lines(lines, width)
    c = centre_lines(skeleton, lines, width)
    n_true = np.array([-d[1], d[0]])
    away = np.abs((c.points - [48.0 + offset, 48.0]) @ d) < 30  # not the ends
    signed = (c.points[away] - [48.0 + offset, 48.0]) @ n_true
    return signed, np.abs(c.normals[away] @ d)


def test_centres_lie_on_the_line_where_the_skeleton_is_off_by_half_a_pixel():
    for angle in (0.0, 30.0, 90.0, 150.0):
        for offset in (0.0, 0.3, 0.5):
            signed, along = _normal_errors(angle, offset, 2)
            # The skeleton of a 2 px line sits on one of its two pixels (0.5 px off); the centres
            # are within the rasterisation's own rounding, and unbiased on a slanted line.
            assert np.abs(signed).max() <= 0.51, (angle, offset)
            if angle in (30.0, 150.0):
                assert abs(signed.mean()) < 0.1, (angle, offset, signed.mean())
            assert np.median(along) < 0.1, (angle, offset)  # normals across the line


def test_centres_of_a_one_pixel_line_are_its_pixels():
    lines = np.zeros((40, 40), bool)
    lines[20, 5:35] = True
    c = centre_lines(lines, lines, 1)
    assert np.allclose(c.points[:, 1], 20.5)
    mid = (c.pixels[:, 1] > 7) & (c.pixels[:, 1] < 32)
    assert np.allclose(np.abs(c.normals[mid, 1]), 1.0)
