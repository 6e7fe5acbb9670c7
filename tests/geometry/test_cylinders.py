import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.cylinders import Cylinder, find_cylinders


def _turned(mesh: trimesh.Trimesh, seed: int) -> tuple[trimesh.Trimesh, np.ndarray]:
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=seed).as_matrix()
    T[:3, 3] = np.random.default_rng(seed).normal(scale=20.0, size=3)
    return mesh.copy().apply_transform(T), T


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_ring_in_any_frame_has_its_bore_and_its_rim(seed):
    """A ring (bore 5, rim 11, 6 long) turned and moved at random: one bore and one shaft, on the
    turned axis through the moved centre, at their radii and length."""
    ring, T = _turned(trimesh.creation.annulus(r_min=5.0, r_max=11.0, height=6.0, sections=64), seed)
    found = find_cylinders(ring)
    assert sorted((c.hole, round(c.radius, 1)) for c in found) == [(False, 11.0), (True, 5.0)]
    for c in found:
        assert abs(abs(c.axis @ T[:3, 2]) - 1.0) < 1e-6
        assert np.linalg.norm(c.point - T[:3, 3]) < 1e-6
        assert abs(c.length - 6.0) < 1e-6 and c.coverage == 1.0


def test_two_bores_on_one_line_are_two_seats():
    """A wall pair with a hole through each (a housing's two bearing bores): two bores, not one
    spanning the gap between them."""
    wall = trimesh.creation.box(extents=(40.0, 40.0, 4.0))
    walls = trimesh.util.concatenate([wall.copy().apply_translation((0, 0, z)) for z in (-20.0, 20.0)])
    drill = trimesh.creation.cylinder(radius=6.0, height=80.0, sections=48)
    housing = walls.difference(drill)
    bores = [c for c in find_cylinders(housing) if c.hole]
    assert len(bores) == 2
    assert sorted(round(float(c.point[2])) for c in bores) == [-20, 20]
    assert all(abs(c.radius - 6.0) < 0.01 and abs(c.length - 4.0) < 1e-6 for c in bores)


@pytest.mark.parametrize("mesh", [trimesh.creation.box(extents=(3.0, 4.0, 5.0)), trimesh.creation.icosphere(3, 10.0)])
def test_a_box_and_a_ball_have_no_cylinder(mesh):
    assert find_cylinders(mesh) == []


def test_a_cylinder_moves_with_its_part_and_knows_its_partners():
    c = Cylinder(np.zeros(3), np.array([0.0, 0.0, 1.0]), 5.0, 10.0, True, 1.0)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec([np.pi / 2, 0, 0]).as_matrix()
    T[:3, 3] = (1.0, 2.0, 3.0)
    m = c.moved(T)
    assert np.allclose(m.point, (1, 2, 3)) and np.allclose(m.axis, (0, -1, 0))
    shaft = Cylinder(np.array([1.0, 8.0, 3.05]), np.array([0.0, 1.0, 0.0]), 4.9, 10.0, False, 1.0)
    assert m.coaxial(shaft, 0.1) and not m.coaxial(shaft, 0.01)
    assert m.overlap(shaft) == 4.0  # the bore runs from y = -3 to 7, the shaft from 3 to 13
    short = Cylinder(np.array([1.0, 6.0, 3.0]), shaft.axis, 4.9, 4.0, False, 1.0)  # y from 4 to 8
    assert m.overlap(short) == 3.0 and short.overlap(m) == 3.0
    assert m.overlap(Cylinder(np.array([1.0, 12.0, 3.0]), shaft.axis, 4.9, 2.0, False, 1.0)) == 0.0
