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


def test_a_part_put_off_its_seat_by_the_exploded_view_rule_is_flagged(tmp_path):
    """The peg drawn 20 mm out of its hole, with no placed axis to line it up on (coaxial off):
    the smallest hover that seats it (5.5 mm) is a convention, 44 mm off the truth along the
    view; the depths the hidden lines tie on are the step's doubt, so the step is flagged."""
    from dataclasses import replace

    from sketch2pose.drawing.manual import write_manual
    from sketch2pose.problem import load_poses, load_problem
    from sketch2pose.solver.config import SolverConfig
    from sketch2pose.solver.depth import settle_depth
    from sketch2pose.solver.scoring import Scorer
    from sketch2pose.solver.step import undetermined

    asm = load_assembly("plate_peg")
    peg = asm.parts[1]
    T = asm.assembled[peg.name].copy()
    T[:3, 3] += 20.0 * (T[:3, :3] @ np.asarray(peg.symmetry.axis, float))
    paths = write_manual(replace(asm, assembled={**asm.assembled, peg.name: T}), tmp_path)
    problem, truth = load_problem(paths["problem"]), load_poses(paths["truth"])
    v = np.asarray(problem.camera.view_dir, float)
    sketch = problem.load_sketch(0)
    part = problem.part(peg.name)
    with Scene(list(problem.parts), problem.camera, problem.units) as scene:
        scene.set_poses(problem.known)
        scorer = Scorer(scene, list(problem.known), peg.name, sketch.lines, sketch.raw)
        start = truth[peg.name].copy()
        start[:3, 3] += 7.0 * v
        placed = [(problem.part(n), problem.known[n]) for n in problem.known]
        cfg = SolverConfig(coaxial=False)
        _, rule, _, doubt = settle_depth(scorer, start, part, placed, problem.camera, cfg, hover=True)
    assert rule.startswith("hovering")
    assert "depth along the view" in undetermined(doubt, part.size, problem.units)
