import numpy as np
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.mirrors import Mirror, mirror_planes, surface_axes
from sketch2pose.geometry.symmetry import Symmetry


def _in_random_frame(mesh: trimesh.Trimesh, seed: int) -> tuple[trimesh.Trimesh, np.ndarray]:
    R = Rotation.random(random_state=seed).as_matrix()
    out = mesh.copy()
    out.vertices = mesh.vertices @ R.T + np.array([3.0, -7.0, 11.0])
    return out, R


def _maps_vertices(m: Mirror, mesh: trimesh.Trimesh) -> bool:
    d, _ = cKDTree(mesh.vertices).query(m.apply(np.asarray(mesh.vertices)))
    return bool(d.max() < 1e-4 * mesh.scale)  # a plane found by a scan is polished to 1e-4 rad


def test_a_hexagonal_prism_in_a_random_frame_has_its_mirror_planes_found():
    """Square to its axis, and through it at both kinds of angle (through corners, through
    flats), though none of them is square to the frame: each maps the vertices onto vertices."""
    prism = trimesh.creation.cylinder(radius=10.0, height=6.0, sections=6)
    mesh, R = _in_random_frame(prism, seed=3)
    axis, origin = R @ [0.0, 0.0, 1.0], np.array([3.0, -7.0, 11.0])
    found = mirror_planes(mesh, Symmetry("nfold", tuple(axis), tuple(origin), 6), mesh.bounds.mean(axis=0))
    assert all(_maps_vertices(m, mesh) for m in found)
    through = [m for m in found if abs(m.normal @ axis) < 1e-3]
    square = [m for m in found if abs(abs(m.normal @ axis) - 1.0) < 1e-6]
    assert len(square) == 1
    # Two kinds of axial plane, 30 deg apart (the six-fold turn maps each kind onto itself).
    e1 = np.cross(axis, through[0].normal)
    angles = sorted({round(float(np.degrees(np.arctan2(m.normal @ e1, m.normal @ through[0].normal))) % 60) for m in through})
    assert angles == [0, 30], angles


def test_a_part_without_mirror_planes_has_none():
    """The hull of scattered points: no reflection maps it onto itself."""
    lump = trimesh.convex.convex_hull(np.random.default_rng(0).normal(size=(40, 3)) * [20.0, 12.0, 7.0])
    assert lump.is_watertight and mirror_planes(lump, Symmetry(), lump.bounds.mean(axis=0)) == []


def test_surface_axes_of_a_box_are_its_edges():
    box, R = _in_random_frame(trimesh.creation.box(extents=[20.0, 12.0, 7.0]), seed=1)
    centroid, axes = surface_axes(box)
    assert np.allclose(centroid, [3.0, -7.0, 11.0])
    assert np.allclose(np.abs(axes @ R), np.eye(3)[[2, 1, 0]], atol=1e-9)  # ascending moments


def test_principal_frame_is_right_handed_and_follows_the_mesh():
    import trimesh
    from scipy.spatial.transform import Rotation

    from sketch2pose.geometry.mirrors import principal_frame

    R = Rotation.from_rotvec([0.3, 1.1, -0.4]).as_matrix()
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    box.vertices = box.vertices @ R.T
    P = principal_frame(box)
    assert np.isclose(np.linalg.det(P), 1.0) and np.allclose(P.T @ P, np.eye(3))
    assert np.allclose(np.abs(P.T @ R), np.eye(3), atol=1e-9)  # smallest second moment first: the 1-unit side


def test_principal_frame_lies_along_the_faces_where_a_boss_tilts_the_moments():
    """A 4 x 2 x 1 box with a boss off centre: the second moment's axes tilt from the faces' normals,
    the frame does not (each axis pulled onto the normals of the faces near it)."""
    import trimesh

    from sketch2pose.geometry.mirrors import principal_frame, surface_axes

    box = trimesh.creation.box((4.0, 2.0, 1.0))
    boss = trimesh.creation.box((0.5, 0.5, 0.5))
    boss.apply_translation([1.5, 0.7, 0.75])
    body = trimesh.util.concatenate([box, boss])
    tilt = np.degrees(np.arccos(np.abs(surface_axes(body)[1]).max(axis=1).min()))
    assert tilt > 0.5  # the moments alone are off the faces
    P = principal_frame(body)
    assert np.allclose(np.abs(P), np.abs(P).round(), atol=1e-9)  # every axis along a face normal
    assert np.isclose(np.linalg.det(P), 1.0)
