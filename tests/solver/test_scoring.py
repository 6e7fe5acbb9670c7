"""solver.scoring: the Scorer's drawings of a step and their distance to its sketch."""

import numpy as np
import pytest

from sketch2pose.drawing.scene import Scene
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.scoring import Scorer, unexplained_px
from tests.datasets import FREECAD

PAIRS = FREECAD.parent / "freecad_pairs"


def _scorer(path, truth_path, moved):
    problem, truth = load_problem(path), load_poses(truth_path)
    sketch = problem.load_sketch(0)
    scene = Scene(list(problem.parts), problem.camera, problem.units)
    scene.set_poses(problem.known)
    return problem, truth[moved], scene, Scorer(scene, list(problem.known), moved, sketch.lines, sketch.raw)


def test_unexplained_px_is_three_quarters_of_a_line_width_at_least_one_and_a_half():
    assert unexplained_px(2) == 1.5 and unexplained_px(4) == 3.0 and unexplained_px(1) == 1.5


def test_the_truth_scores_near_zero_and_a_shift_scores_more():
    path = FREECAD / "problems" / "goal_00.json"
    problem, T, scene, scorer = _scorer(path, path.with_suffix(".truth.json"), "peg")
    with scene:
        d_true = scorer(T)
        off = T.copy()
        off[:3, 3] += 3 * problem.camera.units_per_px * np.asarray(problem.camera.screen_up)
        assert d_true < 0.3 and scorer(off) > d_true + 0.5  # measured 0.25 and 1.0 px
        n = scorer.renders
        assert scorer(T) == d_true and scorer.renders == n  # a pose scored before costs no drawing
        assert scorer.line_type_mismatch(T) < 0.06  # measured 0.049 (TechDraw dashes its hidden lines its own way)
        ev = scorer.evidence(T)
        assert ev.explained and scorer.evidence_hidden and ev.floor.placed_px > 0
        assert not scorer.evidence(off).explained


@pytest.mark.parametrize(("style", "hidden"), [("hidden", True), ("visible", False)])
def test_the_evidence_draws_hidden_lines_only_where_the_sketch_has_them(style, hidden):
    """FreeCAD's drawings of the same seated pulley with and without hidden lines: the evidence
    draws like the sketch, and the truth is explained either way."""
    path = PAIRS / "motor_pulley" / "problems" / f"seated_448_{style}_stl.json"
    _, T, scene, scorer = _scorer(path, PAIRS / "motor_pulley" / "problems" / "seated.truth.json", "pulley")
    with scene:
        assert scorer.evidence_hidden is hidden
        assert scorer.evidence(T).explained


@pytest.mark.parametrize("declared", [None, False])
def test_a_manual_without_hidden_lines_is_matched_without_them(tmp_path, declared):
    """plate_peg drawn with visible lines only: before, its drawings with hidden lines put the peg
    0.34 d off and upside down (doubtful); told or found, it is matched by drawings without them."""
    import json

    import cv2

    from sketch2pose.cad.library import load_assembly
    from sketch2pose.drawing.manual import draw_manual, write_manual
    from sketch2pose.geometry.poses import pose_errors
    from sketch2pose.solver.solve import SolverConfig, solve

    a = load_assembly("plate_peg")
    paths = write_manual(a, tmp_path)
    for k, d in enumerate(draw_manual(a, a.camera(), hidden=False)):
        cv2.imwrite(str(paths[f"step_{k:02d}"]), d.image)
    if declared is not None:
        data = json.loads(paths["problem"].read_text())
        paths["problem"].write_text(json.dumps({**data, "style": {"hidden_lines": declared}}))
    problem = load_problem(paths["problem"])
    assert problem.hidden_lines is declared
    result = solve(problem, SolverConfig(), progress=False)
    step = result.steps[0]
    peg = problem.part("peg")
    e = pose_errors(step.pose, load_poses(paths["truth"])["peg"], peg.mesh.vertices, symmetry=peg.symmetry, surface=peg.mesh)
    assert step.status == "ok" and e.adds < 0.02 * e.diameter and step.evidence.hidden_lines is False
