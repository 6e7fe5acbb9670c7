import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.distance import chamfer_distance
from sketch2pose.drawing.render import LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_from_euler
from sketch2pose.solver.depth import mirror_symmetries, mirror_twins


def test_a_round_part_has_one_mirror_twin_and_it_draws_the_same_wireframe():
    peg = load_assembly("plate_peg").parts[-1]
    assert peg.symmetry.kind == "continuous" and len(mirror_symmetries(peg)) >= 2
    T = pose_from_euler(np.zeros(3), [20.0, -35.0, 50.0])
    c = T[:3, :3] @ peg.centre + T[:3, 3]
    cam = CameraSpec(units_per_px=peg.size / 80.0, image_size=(128, 128), center_world=tuple(c))
    (twin,) = mirror_twins(T, peg, np.asarray(cam.view_dir))  # the mirror planes through its axis give one
    assert np.allclose(twin[:3, :3] @ peg.centre + twin[:3, 3], c) and np.isclose(np.linalg.det(twin[:3, :3]), 1.0)
    with Scene([peg], cam) as scene:
        renderer = LineRenderer(scene)
        a, b = (renderer.draw({peg.name: pose}) for pose in (T, twin))
    assert chamfer_distance(a.lines, b.lines) < 0.5  # the same lines, visible and hidden together
    assert not np.allclose(twin[:3, :3], T[:3, :3], atol=1e-3)  # at another orientation


def test_a_twin_replaces_the_pose_by_its_hidden_lines_or_where_they_tie_by_its_fit():
    from sketch2pose.solver.depth import CLEAN_SEAT, choose_twin

    pose, twin = np.eye(4), np.diag([-1.0, -1.0, 1.0, 1.0])
    seat, contact = f"{CLEAN_SEAT}1.00 mm)", "contact"

    def pick(ltm_pose, rule_pose, ltm_twin, rule_twin):
        out = choose_twin([(ltm_pose, pose, rule_pose, 1, 0.0, False), (ltm_twin, twin, rule_twin, 1, 0.0, True)], 0.03)
        return ("twin" if out[5] else "pose"), out[-1]

    assert pick(0.10, contact, 0.05, contact) == ("twin", "hidden lines")  # clearly better drawn
    assert pick(0.10, contact, 0.09, contact) == ("pose", "hidden lines")  # within the margin: kept
    assert pick(0.00, contact, 0.01, seat)[0] == "twin"  # tied, and only the twin seats
    assert pick(0.00, contact, 0.05, seat) == ("pose", "hidden lines")  # it seats, but draws worse
    assert pick(0.01, seat, 0.00, contact) == ("pose", "hidden lines")  # the pose seats: kept


def test_nearest_alignment_turns_a_pose_some_degrees_off_square_to_the_placed_part():
    from scipy.spatial.transform import Rotation

    from sketch2pose.geometry.poses import rotation_error_deg
    from sketch2pose.solver.depth import nearest_alignment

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
    from sketch2pose.solver.depth import squared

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
