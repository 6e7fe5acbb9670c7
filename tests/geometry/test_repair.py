"""Closing T-junction cracks: a box whose top was tessellated apart from its sides."""

import numpy as np
import trimesh

from sketch2pose.geometry.repair import close_cracks


def _cracked_box() -> trimesh.Trimesh:
    """A unit box whose top face has an extra vertex at the middle of one of its edges (the top
    split into three triangles there), while the side face below keeps the edge whole."""
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    v = np.asarray(box.vertices, float)
    top = [i for i, f in enumerate(box.faces) if np.allclose(box.face_normals[i], [0, 0, 1])]
    # the top's edge along y = -0.5 (z = 0.5): split at its middle, on the top's side only
    a = int(np.flatnonzero(np.all(np.isclose(v, [-0.5, -0.5, 0.5]), axis=1))[0])
    b = int(np.flatnonzero(np.all(np.isclose(v, [0.5, -0.5, 0.5]), axis=1))[0])
    m = len(v)
    v = np.vstack([v, [0.0, -0.5, 0.5]])
    faces = [f for i, f in enumerate(box.faces.tolist()) if i not in top]
    c = int(np.flatnonzero(np.all(np.isclose(v, [0.5, 0.5, 0.5]), axis=1))[0])
    d = int(np.flatnonzero(np.all(np.isclose(v, [-0.5, 0.5, 0.5]), axis=1))[0])
    faces += [[a, m, d], [m, c, d], [m, b, c]]  # counter-clockwise seen from above
    return trimesh.Trimesh(v, faces, process=False)


def test_a_t_junction_crack_is_closed_without_moving_a_vertex():
    cracked = _cracked_box()
    assert not cracked.is_watertight
    closed = close_cracks(cracked)
    assert closed.is_watertight and closed.is_volume
    assert np.isclose(closed.volume, 1.0)
    np.testing.assert_array_equal(closed.vertices, cracked.vertices)
    assert np.isclose(closed.area, cracked.area)


def test_a_real_hole_stays_open():
    box = trimesh.creation.box((1.0, 1.0, 1.0))
    holed = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    out = close_cracks(holed)
    assert not out.is_watertight
    assert len(out.faces) == len(holed.faces)


def test_a_closed_mesh_comes_back_as_it_is():
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    out = close_cracks(box)
    np.testing.assert_array_equal(out.faces, box.faces)
