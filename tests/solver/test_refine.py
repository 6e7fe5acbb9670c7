from dataclasses import replace

import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.manual import write_manual
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.symmetry import Symmetry
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.config import SolverConfig
from sketch2pose.solver.refine import best_equivalent, fit_translation, refine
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


def test_refine_brings_a_shifted_start_back_onto_its_sketch(tmp_path):
    asm, problem, scene, scorer = _peg_step(tmp_path)
    with scene:
        off = asm.assembled["peg"].copy()
        off[:3, 3] += 2.0 * problem.camera.units_per_px * np.asarray(problem.camera.screen_up)
        d0 = scorer(off)
        d, T = refine(scorer, off, problem.part("peg"), problem.camera, SolverConfig(), 0.5)
    # Measured: 0.84 -> 0.10 px, the peg 0.11 px from its truth (tracking keeps its start, so d <= d0 alone holds always).
    assert d < 0.2 * d0
    assert np.linalg.norm(T[:3, 3] - asm.assembled["peg"][:3, 3]) < 0.5 * problem.camera.units_per_px


def test_best_equivalent_takes_the_turn_whose_dashes_match_the_sketch(tmp_path):
    """The T-nut half a turn from its truth is the same solid in the same place, but its hidden
    edges' dashes start at their other ends: 0.27 px from its sketch against the truth's 0.00.
    Of the two, the one that draws the sketch is taken; a part without an n-fold symmetry stays."""
    paths = write_manual(load_assembly("rail_tnut"), tmp_path)
    problem, truth = load_problem(paths["problem"]), load_poses(paths["truth"])
    part, T_true = problem.part("tnut"), truth["tnut"]
    T_turned = T_true @ part.symmetry.transforms()[1]
    sketch = problem.load_sketch(0)
    with Scene(list(problem.parts), problem.camera, problem.units) as scene:
        scene.set_poses(problem.known)
        scorer = Scorer(scene, list(problem.known), "tnut", sketch.lines, sketch.raw)
        assert scorer(T_turned) > 0.2 and scorer(T_true) < 0.01
        np.testing.assert_allclose(best_equivalent(scorer, T_turned, part), T_true, atol=1e-9)
        renders = scorer.renders
        plain = replace(part, symmetry=Symmetry())
        assert best_equivalent(scorer, T_turned, plain) is T_turned and scorer.renders == renders
