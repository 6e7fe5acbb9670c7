import numpy as np

from sketch2pose.cad.shapes import box, difference, lead_in, to_trimesh, union


def test_lead_in_chamfers_a_pockets_mouth_at_45_deg():
    # A 10 x 10 x 5 pocket in a 20 x 20 x 10 block, its rim at z = 10, chamfered 1: the chamfer
    # takes int_0^1 ((10 + 2h)^2 - 100) dh = 21 1/3 more, and the mouth is 12 wide at the face.
    block = box((20, 20, 10), (0, 0, 5))
    pocket = box((10, 10, 5.5), (0, 0, 7.75))
    cut = difference(block, union(pocket, lead_in((10, 10), 1.0, 10.0)))
    assert abs(cut.volume() - (4000 - 500 - 64 / 3)) < 0.05
    m = to_trimesh(cut)
    top = m.vertices[np.isclose(m.vertices[:, 2], 10.0)]
    inner = top[np.max(np.abs(top[:, :2]), axis=1) < 9.9]
    np.testing.assert_allclose(np.max(np.abs(inner[:, :2]), axis=1), 6.0, atol=2e-3)
    assert abs(difference(block, pocket).volume() - 3500) < 1e-6
