"""solver.square: square turns to the placed parts."""

import numpy as np

from sketch2pose.cad.library import load_assembly


def test_nearest_alignment_turns_a_pose_some_degrees_off_square_to_the_placed_part():
    from scipy.spatial.transform import Rotation

    from sketch2pose.geometry.poses import rotation_error_deg
    from sketch2pose.solver.square import nearest_alignment

    part = load_assembly("plate_peg").parts[0]  # the plate: no symmetry
    aligned = Rotation.from_rotvec([[0.3, -0.2, 0.9], [1.2, 0.4, -0.3]]).as_matrix()
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.radians(10.0) * np.array([0.6, 0.8, 0.0])).as_matrix() @ aligned[1]
    T[:3, 3] = [5.0, -2.0, 7.0]
    T_a = nearest_alignment(T, part, aligned)
    assert rotation_error_deg(T_a[:3, :3], aligned[1]) < 1e-6
    c = T[:3, :3] @ part.centre + T[:3, 3]
    assert np.allclose(T_a[:3, :3] @ part.centre + T_a[:3, 3], c)  # turned about its centre
    far = T.copy()
    far[:3, :3] = Rotation.from_rotvec(np.radians(40.0) * np.array([0.6, 0.8, 0.0])).as_matrix() @ aligned[1]
    assert nearest_alignment(far, part, aligned) is None  # beyond ALIGNED_NEAR_DEG of both
    T_a[:3, 3] += 1.0
    assert nearest_alignment(T_a, part, aligned) is None  # already square


def test_squared_turns_an_axis_onto_the_placed_parts_axes_and_keeps_its_spin():
    """A round peg tilted 5 deg off the world's z axis is turned back by those 5 deg about its
    centre (its spin about its own axis kept); one already square is left as it is."""
    from scipy.spatial.transform import Rotation

    from sketch2pose.geometry.poses import rotation_error_deg
    from sketch2pose.solver.square import squared

    peg = load_assembly("plate_peg").parts[1]
    a_part = np.asarray(peg.symmetry.axis, float)
    R0 = Rotation.align_vectors([[0.0, 0.0, 1.0]], [a_part])[0].as_matrix()  # its axis along z
    spin = Rotation.from_rotvec(np.radians(17.0) * np.array([0.0, 0.0, 1.0])).as_matrix()
    tilt = Rotation.from_rotvec(np.radians(5.0) * np.array([1.0, 0.0, 0.0])).as_matrix()
    T = np.eye(4)
    T[:3, :3] = tilt @ spin @ R0
    T_sq = squared(T, peg, [np.eye(3)])
    a = T_sq[:3, :3] @ a_part
    assert np.allclose(np.abs(a), [0.0, 0.0, 1.0], atol=1e-9)
    assert abs(rotation_error_deg(T_sq[:3, :3], T[:3, :3]) - 5.0) < 1e-6  # the least turn
    c = T[:3, :3] @ peg.centre + T[:3, 3]
    assert np.allclose(T_sq[:3, :3] @ peg.centre + T_sq[:3, 3], c)
    assert squared(T_sq, peg, [np.eye(3)]) is None
