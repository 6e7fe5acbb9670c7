import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sketch2pose.errors import ProblemError
from sketch2pose.geometry.poses import (
    as_pose,
    euler_from_pose,
    part_diameter,
    pose_errors,
    pose_from_euler,
    pose_from_quat,
    pose_to_dict,
    quat_wxyz_from_pose,
    rotation_error_deg,
    split_translation,
)
from sketch2pose.geometry.symmetry import Symmetry
from tests.datasets import FREECAD


def test_euler_convention_matches_freecad_records():
    for k in range(5):
        rec = json.loads((FREECAD / "sketches" / f"goal_{k:02d}.json").read_text())["pose"]
        T = pose_from_euler(rec["position_mm"], rec["euler_deg"])
        np.testing.assert_allclose(T, rec["matrix4x4_local_to_world"], atol=1e-9)
        np.testing.assert_allclose(pose_from_euler(T[:3, 3], euler_from_pose(T)), T, atol=1e-9)
        x, y, z, w = rec["quaternion_xyzw"]
        q = quat_wxyz_from_pose(T)
        assert np.allclose(q, [w, x, y, z], atol=1e-9) or np.allclose(q, [-w, -x, -y, -z], atol=1e-9)


def test_quaternion_round_trip(rng):
    for _ in range(20):
        T = pose_from_euler(rng.normal(size=3), rng.uniform(-180, 180, 3))
        np.testing.assert_allclose(pose_from_quat(T[:3, 3], quat_wxyz_from_pose(T)), T, atol=1e-12)
        d = pose_to_dict(T)
        assert set(d) == {"pose", "position", "euler_xyz_deg", "quaternion_wxyz"}


def test_rotation_error_is_the_geodesic_angle():
    R = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    assert rotation_error_deg(np.eye(3), R) == pytest.approx(30.0)
    assert rotation_error_deg(R, R) == pytest.approx(0.0, abs=1e-6)


def test_split_translation():
    v = np.ones(3) / np.sqrt(3)
    in_plane, along = split_translation(2 * v + np.array([1, -1, 0]), v)
    assert along == pytest.approx(2.0)
    assert in_plane == pytest.approx(np.sqrt(2))


def test_as_pose_rejects_non_rigid():
    with pytest.raises(ProblemError, match="rotation"):
        as_pose(np.diag([2.0, 1, 1, 1]))
    with pytest.raises(ProblemError, match="4x4"):
        as_pose([[1, 2], [3, 4]])


def _points():
    g = np.linspace(-1, 1, 5)
    return np.stack(np.meshgrid(g, g, np.linspace(0, 3, 7)), -1).reshape(-1, 3) * [10, 10, 1]


def test_errors_zero_at_truth_and_symmetry_aware():
    pts = _points()  # a square block, 4-fold about z through the origin
    T = pose_from_euler([5, 0, 2], [10, 20, 30])
    sym = Symmetry("nfold", (0, 0, 1), (0, 0, 0), 4)
    T_sym = T @ pose_from_euler([0, 0, 0], [0, 0, 90])
    e0 = pose_errors(T_sym, T, pts, symmetry=sym)
    assert e0.rotation_deg < 1e-4 and e0.mssd < 1e-9 and e0.mspd_px < 1e-9 and e0.add < 1e-9
    e1 = pose_errors(T_sym, T, pts)
    assert e1.rotation_deg == pytest.approx(90.0) and e1.mssd > 1.0


def test_errors_measure_a_known_shift():
    pts = _points()
    T = np.eye(4)
    v = np.ones(3) / np.sqrt(3)
    T_est = T.copy()
    T_est[:3, 3] = 3.0 * v
    e = pose_errors(T_est, T, pts, units_per_px=0.5)
    assert e.translation_along_view == pytest.approx(3.0)
    assert e.translation_in_plane == pytest.approx(0.0, abs=1e-9)
    assert e.mssd == pytest.approx(3.0) and e.add == pytest.approx(3.0)
    assert e.mspd_px == pytest.approx(0.0, abs=1e-9)  # a shift along view_dir is not drawn
    assert e.adds <= e.add


def test_part_diameter_exact_on_few_points_and_close_on_many(rng):
    from scipy.spatial import ConvexHull
    from scipy.spatial.distance import pdist

    few = rng.normal(size=(2000, 3)) * [3.0, 1.0, 0.5]
    assert part_diameter(few) == pytest.approx(pdist(few).max(), rel=1e-12)
    many = rng.normal(size=(50_000, 3)) * [3.0, 1.0, 0.5]
    exact = pdist(many[ConvexHull(many).vertices]).max()  # the diameter's ends are hull vertices
    assert exact * (1 - 1e-3) <= part_diameter(many) <= exact


def test_part_diameter_of_a_finely_turned_ring():
    """100k co-circular points (a fine tessellation turned about its axis): Qhull takes minutes."""
    t = np.linspace(0, 2 * np.pi, 50_000, endpoint=False)
    ring = np.concatenate([np.stack([np.cos(t), np.sin(t), np.full_like(t, z)], 1) for z in (0.0, 1.0)])
    assert part_diameter(ring) == pytest.approx(np.sqrt(5.0), rel=1e-3)


def _block_cut_unevenly():
    """A 20 x 20 x 5 block whose top face is cut into many triangles and its bottom into two,
    as CAD exporters do: turned end over end it fills the same space, its vertices do not."""
    import trimesh

    box = trimesh.creation.box((20.0, 20.0, 5.0))
    for _ in range(3):
        top = np.flatnonzero(box.triangles_center[:, 2] > 2.4)
        box = box.subdivide(face_index=top)
    return box


def test_adds_to_the_surface_ignores_how_the_faces_are_cut():
    box = _block_cut_unevenly()
    T = pose_from_euler([5, 0, 2], [10, 20, 30])
    flipped = T @ pose_from_euler([0, 0, 0], [180, 0, 0])  # end over end about x, through the centre
    e = pose_errors(flipped, T, box.vertices, surface=box)
    assert e.adds < 1e-9 < 0.5 < e.adds_vertices  # the top's inner vertices face the bottom's corners
    rng = np.random.default_rng(0)
    for _ in range(5):
        T_est = T @ pose_from_euler(rng.normal(size=3), rng.normal(size=3) * 5)
        e = pose_errors(T_est, T, box.vertices, surface=box)
        assert 0 < e.adds <= e.adds_vertices + 1e-12  # every vertex lies on the surface
    assert pose_errors(T_est, T, box.vertices).adds == e.adds_vertices
