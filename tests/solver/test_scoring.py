import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.manual import write_manual
from sketch2pose.drawing.scene import Scene
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.scoring import Scorer, unexplained_px


def test_unexplained_px_follows_the_line_width_with_a_floor():
    assert unexplained_px(1.0) == 1.5 and unexplained_px(4.0) == 3.0


def test_the_distance_does_not_see_where_the_dashes_fall(tmp_path):
    """The T-nut turned half a turn by its own symmetry is the same solid in the same place; its
    hidden edges' dashes start at the other ends. Drawn dashed, that put it 0.27 px away from
    its sketch; with hidden lines unbroken it scores as the truth does."""
    paths = write_manual(load_assembly("rail_tnut"), tmp_path)
    problem, truth = load_problem(paths["problem"]), load_poses(paths["truth"])
    part = problem.part("tnut")
    T_true = truth["tnut"]
    T_turned = T_true @ part.symmetry.transforms()[1]
    with Scene(list(problem.parts), problem.camera, problem.units) as scene:
        scene.set_poses(problem.known)
        sketch = problem.load_sketch(0)
        scorer = Scorer(scene, list(problem.known), "tnut", sketch.lines, sketch.raw)
        d_true, d_turned = scorer(T_true), scorer(T_turned)
        assert abs(d_turned - d_true) < 0.02
        dashed = [scorer.score(scorer.renderer.draw({"tnut": T}, parts=scorer.names, owners=True)) for T in (T_true, T_turned)]
        assert dashed[0] < 0.01 and dashed[1] > 0.2  # drawn dashed, the turned T-nut's dashes missed the sketch's
        T_off = T_true.copy()
        T_off[:3, 3] += 2.0 * problem.camera.units_per_px * np.asarray(problem.camera.screen_right)
        assert scorer(T_off) > d_true + 0.3  # two pixels off is still far
        assert scorer.line_type_mismatch(T_true) < 0.01  # the line types are compared dashed
