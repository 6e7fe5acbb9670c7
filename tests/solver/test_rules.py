"""solver.rules: the rules after refinement, in their declared order."""

import json

import numpy as np

from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.coarse import principal_alignments, principal_axes
from sketch2pose.solver.config import SolverConfig
from sketch2pose.solver.decisions import Depth
from sketch2pose.solver.depth import settle_depth
from sketch2pose.solver.rules import RULES, DrawingFirst, StepContext
from sketch2pose.solver.scoring import Scorer
from sketch2pose.solver.solve import solve
from tests.datasets import FREECAD

PAIRS = FREECAD.parent / "freecad_pairs"


def test_the_rules_run_in_their_declared_order():
    assert [r.name for r in RULES] == [
        "depth", "seat before shape", "square to the placed parts' axes", "polish at depth", "depth with exploded views",
        "square turn", "exploded seat", "mirror twins", "rest", "drawing first",
    ]  # fmt: skip


def test_a_block_drawn_over_its_pocket_is_read_as_an_exploded_view_and_named():
    """FreeCAD's locating block drawn half its size over its pocket: the contact rule alone put it
    28 mm off along the view on the plate beside the pocket (0.2 d), silently; the exploded-seat
    rule takes the hover over the pocket (within 0.02 d) and names the convention."""
    path = PAIRS / "pocket_block" / "problems" / "exploded_near_224_hidden_stl.json"
    problem = load_problem(path)
    truth = load_poses(PAIRS / "pocket_block" / "problems" / "exploded_near.truth.json")
    (step,) = solve(problem, SolverConfig(), progress=False).steps
    part = problem.part("block")
    e = pose_errors(step.pose, truth["block"], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh)
    assert e.within(0.02)
    ran = {d["rule"]: d for d in step.decisions}
    assert ran["exploded seat"]["changed"] and ran["exploded seat"]["kind"] == "hovering"
    assert "exploded-view rule" in step.undetermined and step.status == "ok"
    json.dumps(step.decisions)


def test_drawing_first_keeps_the_best_drawn_pose_over_a_prior_that_does_not_explain_the_sketch():
    """The FreeCAD sample's goal_00 with a 'prior' pose 8 px beside the truth: it does not explain
    the sketch, the best-drawn pose (the truth, seated) does, and the rule takes that one."""
    path = FREECAD / "problems" / "goal_00.json"
    problem, truth = load_problem(path), load_poses(path.with_suffix(".truth.json"))
    sketch, cam, cfg = problem.load_sketch(0), problem.camera, SolverConfig()
    part = problem.part("peg")
    placed = [(problem.part(n), problem.known[n]) for n in problem.known]
    with Scene(list(problem.parts), cam, problem.units) as scene:
        scene.set_poses(problem.known)
        scorer = Scorer(scene, list(problem.known), "peg", sketch.lines, sketch.raw)
        R = [np.eye(3), *(T[:3, :3] @ principal_axes(p) for p, T in placed)]
        ctx = StepContext(scorer, part, placed, cam, cfg, principal_alignments(principal_axes(part), R), R, 0.0)
        ctx.reference = settle_depth(scorer, truth["peg"], part, placed, cam, cfg)
        off = truth["peg"].copy()
        off[:3, 3] += 8 * cam.units_per_px * np.asarray(cam.screen_right)
        assert not scorer.evidence(off).explained
        kept = DrawingFirst()(ctx, Depth(off, "clean seat", "seat (a prior's pick)"))
        assert scorer.evidence(kept.T).explained and "best-drawn pose kept" in kept.text
        assert np.linalg.norm(kept.T[:3, 3] - truth["peg"][:3, 3]) < 1.0
        same = Depth(truth["peg"], "clean seat", "seat")
        assert DrawingFirst()(ctx, same) is same  # a pose that explains the sketch stands
