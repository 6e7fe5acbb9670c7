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
    from sketch2pose.solver.decisions import Depth
    from sketch2pose.solver.depth import choose_twin

    pose, twin = np.eye(4), np.diag([-1.0, -1.0, 1.0, 1.0])
    seat, contact = "clean seat", "contact"

    def pick(ltm_pose, kind_pose, ltm_twin, kind_twin):
        options = [(ltm_pose, Depth(pose, kind_pose, kind_pose), False), (ltm_twin, Depth(twin, kind_twin, kind_twin), True)]
        depth, was_twin, why = choose_twin(options, 0.03)
        assert np.array_equal(depth.T, twin if was_twin else pose)
        return ("twin" if was_twin else "pose"), why

    assert pick(0.10, contact, 0.05, contact) == ("twin", "hidden lines")  # clearly better drawn
    assert pick(0.10, contact, 0.09, contact) == ("pose", "hidden lines")  # within the margin: kept
    assert pick(0.00, contact, 0.01, seat)[0] == "twin"  # tied, and only the twin seats
    assert pick(0.00, contact, 0.05, seat) == ("pose", "hidden lines")  # it seats, but draws worse
    assert pick(0.01, seat, 0.00, contact) == ("pose", "hidden lines")  # the pose seats: kept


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
        depth = settle_depth(scorer, start, part, placed, problem.camera, cfg, hover=True)
    assert depth.kind == "hovering" and depth.text.startswith("hovering")
    reason = undetermined(depth.spread, part.size, problem.units, depth)
    assert "depth along the view" in reason and "exploded-view rule" in reason  # the convention is named


def test_a_seat_in_a_sketch_drawn_three_times_as_thick_is_not_refuted_silently(tmp_path):
    """FreeCAD's rail and saddle, seated, its lines dilated to three times their width: the
    dashes merge into solid lines, and their line types put the saddle on a contact 0.34 d off,
    called ok; with line types as weak evidence in a thick sketch the step is right or flagged."""
    import json

    import cv2

    from sketch2pose.drawing.perturb import thicken
    from sketch2pose.geometry.poses import pose_errors
    from sketch2pose.problem import load_poses, load_problem
    from sketch2pose.solver.solve import SolverConfig, solve
    from tests.datasets import FREECAD

    pairs = FREECAD.parent / "freecad_pairs" / "rail_saddle"
    src = pairs / "problems" / "seated_224_hidden_stl.json"
    data = json.loads(src.read_text())
    lines = cv2.imread(str(pairs / "sketches" / "seated_224_hidden.png"), cv2.IMREAD_GRAYSCALE) < 128
    cv2.imwrite(str(tmp_path / "thick.png"), np.where(thicken(3)(lines, None), 0, 255).astype(np.uint8))
    data["steps"][0]["sketch"] = str(tmp_path / "thick.png")
    for p in data["parts"]:
        p["mesh"] = str((src.parent / p["mesh"]).resolve())
    (tmp_path / "p.json").write_text(json.dumps(data))
    problem = load_problem(tmp_path / "p.json")
    (step,) = solve(problem, SolverConfig(), progress=False).steps
    part = problem.part("saddle")
    truth = load_poses(pairs / "problems" / "seated.truth.json")["saddle"]
    e = pose_errors(step.pose, truth, part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh)
    assert e.within() or step.status != "ok" or step.undetermined


def test_a_shaft_drawn_tilted_over_its_bore_is_put_over_it_and_the_convention_named():
    """FreeCAD's base and shaft (a tuned pair), the shaft tilted 11 deg over its bore and lifted
    clear, no hidden lines: a rim seat 30 mm along the view drew as well and was taken; the axis
    through the bore it fits puts it within 0.02 d (measured 0.011 d), and says it was a convention."""
    from sketch2pose.geometry.poses import pose_errors
    from sketch2pose.problem import load_poses, load_problem
    from sketch2pose.solver.solve import SolverConfig, solve
    from tests.datasets import FREECAD

    folder = FREECAD.parent / "freecad_pairs" / "base_shaft_collar" / "problems"
    problem = load_problem(folder / "shaft_tilted_224_visible_stl.json")
    (step,) = solve(problem, SolverConfig(), progress=False).steps
    part = problem.part("shaft")
    truth = load_poses(folder / "shaft_tilted.truth.json")["shaft"]
    e = pose_errors(step.pose, truth, part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh)
    assert e.within(0.02), e
    assert step.status == "ok" and "its axis through the hole it fits" in step.undetermined


def test_a_part_sunk_level_into_a_plate_is_no_seat():
    """The gearbox's housing slid 14 mm along an isometric view into its base, its foot level with
    the plate: the overlap profile dips there (a V where the faces line up), but with a mean
    penetration of 0.005 part sizes left, above any pose a fraction of a degree off in a tight fit
    (LOOSE_SEAT_MAX); the contact on the plate's top is what remains."""
    from sketch2pose.solver.contact import depth_candidates, seats
    from sketch2pose.solver.depth import LOOSE_SEAT_MAX

    a = load_assembly("gearbox")
    base, housing = a.part("base"), a.part("housing")
    v = np.ones(3) / np.sqrt(3.0)
    T = a.assembled["housing"].copy()
    T[:3, 3] -= 8.0 * np.sqrt(3.0) * v  # the underside at the plate's bottom face
    cands = depth_candidates(housing, T, [(base, a.assembled["base"])], v, 40.0, seed=0)
    found = seats(cands, 0.05 * housing.size)
    sunk = [st for st in found if abs(st.t) < 1.0]
    assert sunk and all(st.overlap > 1.25 * LOOSE_SEAT_MAX * housing.size for st in sunk)
    assert any(abs(t - 8.0 * np.sqrt(3.0)) < 0.5 for t in cands.contacts)  # resting on the plate
