import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.manual import write_manual
from sketch2pose.drawing.scene import Scene
from sketch2pose.problem import load_problem
from sketch2pose.solver.config import SolverConfig
from sketch2pose.solver.refine import fit_translation, refine
from sketch2pose.solver.scoring import Scorer


def _peg_step(tmp_path):
    asm = load_assembly("plate_peg")
    paths = write_manual(asm, tmp_path, asm.camera(160))
    problem = load_problem(paths["problem"])
    sketch = problem.load_sketch(0)
    scene = Scene(list(problem.parts), problem.camera, problem.units)
    placed = [n for n in problem.known if n != "peg"]
    scene.set_poses({n: problem.known[n] for n in placed})
    return asm, problem, scene, Scorer(scene, placed, "peg", sketch.lines, sketch.raw)


def test_fit_translation_moves_a_part_back_in_the_drawing_plane_and_keeps_its_rotation(tmp_path):
    asm, problem, scene, scorer = _peg_step(tmp_path)
    with scene:
        T_true = asm.assembled["peg"]
        cam = problem.camera
        off = T_true.copy()
        off[:3, 3] += cam.units_per_px * (1.5 * np.asarray(cam.screen_right) - 1.0 * np.asarray(cam.screen_up))
        d0 = scorer(off)
        d, T = fit_translation(scorer, off, problem.part("peg"), cam, renders=20)
    assert d < d0 and np.allclose(T[:3, :3], off[:3, :3])
    shift = T[:3, 3] - T_true[:3, 3]
    assert abs(shift @ np.asarray(cam.screen_right)) < 0.5 * cam.units_per_px
    assert abs(shift @ np.asarray(cam.screen_up)) < 0.5 * cam.units_per_px
    assert abs((T[:3, 3] - off[:3, 3]) @ np.asarray(cam.view_dir)) < 1e-9  # depth stays


def test_refine_draws_no_worse_than_its_start(tmp_path):
    asm, problem, scene, scorer = _peg_step(tmp_path)
    with scene:
        off = asm.assembled["peg"].copy()
        off[:3, 3] += 2.0 * problem.camera.units_per_px * np.asarray(problem.camera.screen_up)
        d0 = scorer(off)
        d, _ = refine(scorer, off, problem.part("peg"), problem.camera, SolverConfig(), 0.5)
    assert d <= d0
