import numpy as np

from sketch2pose.solver.coarse import coarse_orientations, distinct_rotations, shift_mask, uniform_rotations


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


def test_uniform_rotations_cover_so3_evenly_and_deterministically():
    from scipy.spatial.transform import Rotation

    R = uniform_rotations(288)
    assert R.shape == (288, 3, 3) and np.allclose(R @ R.transpose(0, 2, 1), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(R), 1.0) and np.array_equal(R, uniform_rotations(288))
    # Every one of 2000 random rotations lies within 34 deg of the grid (its covering radius, 33 deg).
    q_grid = Rotation.from_matrix(R).as_quat()
    q = Rotation.random(2000, random_state=0).as_quat()
    worst = np.degrees(2 * np.arccos(np.clip(np.abs(q @ q_grid.T).max(1), -1, 1))).max()
    assert 20.0 < worst < 34.0


def test_distinct_rotations_drop_repeats_up_to_the_symmetry():
    from scipy.spatial.transform import Rotation

    Rz = Rotation.from_euler("z", np.array([0, 0.5, 90, 45])[:, None], degrees=True).as_matrix()
    assert len(distinct_rotations(Rz, np.eye(3)[None], 1.0)) == 3  # 0.5 deg is a repeat
    four_fold = Rotation.from_euler("z", np.array([0, 90, 180, 270])[:, None], degrees=True).as_matrix()
    assert len(distinct_rotations(Rz, four_fold, 1.0)) == 2  # 90 deg is the identity for it
    assert len(distinct_rotations(Rz, np.eye(3)[None], 1.0, after=np.eye(3)[None])) == 2
    assert distinct_rotations(Rz[:1], np.eye(3)[None], 1.0, after=Rz[:1]).shape == (0, 3, 3)


def test_the_grid_adds_orientations_a_round_part_tells_apart():
    from sketch2pose.geometry.symmetry import Symmetry

    quarter = coarse_orientations([np.eye(3)])
    plain = coarse_orientations([np.eye(3)], grid=288)
    assert len(plain) > 288 and all(np.array_equal(a, b) for a, b in zip(quarter, plain[:24], strict=True))
    S = Symmetry.from_dict({"kind": "continuous", "axis": [0, 0, 1], "origin": [0, 0, 0]}).transforms(36)[:, :3, :3]
    round_part = coarse_orientations([np.eye(3)], grid=288, S=S)
    assert 6 < len(round_part) < len(plain) / 2  # turns about its axis are one orientation
    # Its quarter turns: the six directions its axis can point, each once.
    axes = np.array([R[:, 2] for R in coarse_orientations([np.eye(3)], S=S)])
    assert len(axes) == 6 and np.allclose(np.sort(np.round(axes, 9), axis=0), np.sort(np.vstack([np.eye(3), -np.eye(3)]), axis=0))
    two_fold = Symmetry.from_dict({"kind": "nfold", "n": 2, "axis": [0, 0, 1], "origin": [0, 0, 0]}).transforms()[:, :3, :3]
    assert len(coarse_orientations([np.eye(3)], S=two_fold)) == 12


def test_principal_alignments_hold_a_part_square_to_a_placed_one_whatever_its_files_frame():
    """A box (1 x 2 x 3) placed at R_q, and the same box meshed in a random frame M and placed square
    to it: one of the aligned orientations is its true one, while no quarter turn of either frame
    comes near it; an aligned orientation a quarter turn already holds is not tried twice."""
    import trimesh
    from scipy.spatial.transform import Rotation

    from sketch2pose.geometry.mirrors import principal_frame
    from sketch2pose.geometry.poses import rotation_error_deg
    from sketch2pose.solver.coarse import principal_alignments

    box = trimesh.creation.box((1.0, 2.0, 3.0))
    M = Rotation.from_rotvec([0.4, -0.9, 0.3]).as_matrix()
    part = box.copy()
    part.vertices = box.vertices @ M.T  # the file's frame: the box's axes are M's columns
    R_q = Rotation.from_rotvec([0.2, 0.5, -0.7]).as_matrix()
    R_true = R_q @ Rotation.from_rotvec([0, 0, np.pi / 2]).as_matrix() @ M.T  # a quarter turn in the placed box's axes
    aligned = principal_alignments(principal_frame(part), [np.eye(3), R_q @ principal_frame(box)])
    assert aligned.shape == (48, 3, 3)
    assert min(rotation_error_deg(R, R_true) for R in aligned) < 1e-6
    quarter = coarse_orientations([np.eye(3), R_q])
    assert min(rotation_error_deg(R, R_true) for R in quarter) > 10.0
    both = coarse_orientations([np.eye(3), R_q], aligned=principal_alignments(principal_frame(box), [R_q @ principal_frame(box)]))
    assert len(both) == len(quarter)  # the placed box's own frame: its alignments are its quarter turns
