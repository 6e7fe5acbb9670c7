import json

import numpy as np
import pytest

from sketch2pose.agents.models import DEFAULT_MODEL
from sketch2pose.cad.library import load_assembly
from sketch2pose.cli import main
from sketch2pose.drawing.manual import write_manual
from sketch2pose.drawing.resample import resample_lines
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.solve import SolverConfig, StepResult, inherit_open_depth, solve
from tests.datasets import FREECAD


def _freecad_problems():
    return sorted(p for p in (FREECAD / "problems").glob("goal_*.json") if not p.name.endswith(".truth.json"))


def _adds_ok(problem, name, T, truth, within=0.1):
    part = problem.part(name)
    e = pose_errors(T, truth[name], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh)
    return e.within(within)


@pytest.mark.slow  # 12 s with torch loaded; benchmarks/solve.py measures the same in make bench
def test_freecad_problems_with_the_shipped_agent():
    """Every FreeCAD-drawn problem within ADD-S 0.02 d (as measured by benchmarks/solve.py), and ok."""
    assert DEFAULT_MODEL.is_file(), "the shipped agent is missing: see README (train agent_stage1, then agent_stage2 --ship)"
    ok = 0
    for path in _freecad_problems():
        problem = load_problem(path)
        result = solve(problem, SolverConfig(method="agent+refine"), progress=False)
        (step,) = result.steps
        assert step.status == "ok" and step.agent_steps > 0 and step.renders > 0
        ok += _adds_ok(problem, step.part, result.poses[step.part], load_poses(path.with_suffix(".truth.json")), 0.02)
    assert ok == 5


def test_agent_with_lookahead_solves_a_freecad_problem():
    path = _freecad_problems()[1]
    problem = load_problem(path)
    result = solve(problem, SolverConfig(method="agent", agent_lookahead=8), progress=False)
    assert result.steps[0].agent_steps > 0
    assert _adds_ok(problem, "peg", result.poses["peg"], load_poses(path.with_suffix(".truth.json")))


def test_training_free_baseline_solves_a_freecad_problem():
    path = _freecad_problems()[0]
    problem = load_problem(path)
    result = solve(problem, SolverConfig(method="refine"), progress=False)
    assert result.steps[0].agent_steps == 0
    assert _adds_ok(problem, "peg", result.poses["peg"], load_poses(path.with_suffix(".truth.json")), 0.02)
    step = result.steps[0]
    # Measured: a clean seat, explained (the peg's lines 0.02 / 0.04 of their length off the sketch).
    assert step.depth_rule.startswith("seat (clearance") and step.status == "ok" and step.rung == "refine"
    assert [d["rule"] for d in step.decisions][:2] == ["depth", "polish at depth"]  # a clean seat: no seat rule
    assert step.evidence.explained and step.evidence.missing < 0.05 and step.evidence.unexplained < 0.06


def test_cli_writes_poses_overlays_and_errors(tmp_path, capsys):
    path = _freecad_problems()[1]
    out = tmp_path / "result.json"
    rc = main(["solve", str(path), "--out", str(out), "--truth", str(path.with_suffix(".truth.json")), "--method", "refine"])
    assert rc == 0
    res = json.loads(out.read_text())
    peg = res["parts"]["peg"]
    assert set(peg) >= {"pose", "position", "euler_xyz_deg", "quaternion_wxyz"}
    assert np.asarray(peg["pose"]).shape == (4, 4)
    step = res["steps"][0]
    assert {"agent_steps", "renders", "distance_px", "seconds", "depth_rule"} <= set(step)
    assert (tmp_path / "result_overlay_step_00.png").is_file()
    printed = capsys.readouterr().out
    assert "ADD-S" in printed and "along view_dir" in printed and "MSPD" in printed


def test_a_failing_step_keeps_the_steps_before(tmp_path):
    asm = load_assembly("table")
    paths = write_manual(asm, tmp_path)
    data = json.loads(paths["problem"].read_text())
    data["steps"] = data["steps"][:2]
    # Step 1's sketch exists at load time, then is corrupted: the solve reports step 1 and keeps step 0.
    paths["problem"].write_text(json.dumps(data))
    problem = load_problem(paths["problem"])
    (tmp_path / data["steps"][1]["sketch"]).write_bytes(b"not an image")
    result = solve(problem, SolverConfig(method="refine", refine_renders=40), progress=False)
    assert [s.status for s in result.steps] == ["ok", "failed"]
    assert data["steps"][0]["adds"] in result.poses and data["steps"][1]["adds"] not in result.poses
    assert "step 1" in result.notes[0]


def test_bad_solver_settings_are_explained():
    with pytest.raises(Sketch2PoseError, match="valid choices"):
        SolverConfig(method="guess")
    with pytest.raises(Sketch2PoseError, match="refine_renders must be >= 4"):
        SolverConfig(refine_renders=2)
    with pytest.raises(Sketch2PoseError, match="polish must be >= 1"):
        SolverConfig(polish=0)
    with pytest.raises(Sketch2PoseError, match="agent_lookahead must be >= 1"):
        SolverConfig(agent_lookahead=0)
    path = _freecad_problems()[0]
    with pytest.raises(Sketch2PoseError, match="agent model not found"):
        solve(load_problem(path), SolverConfig(method="agent+refine", model=DEFAULT_MODEL.parent / "nope.zip"), progress=False)
    with pytest.raises(Sketch2PoseError, match="valid choices: 'edges', 'nelder-mead'"):
        SolverConfig(refiner="gauss")
    with pytest.raises(Sketch2PoseError, match="track_renders must be >= 2"):
        SolverConfig(track_renders=1)


def test_resampled_sketch_lands_where_the_renderer_draws(tmp_path):
    from dataclasses import replace

    from skimage.morphology import skeletonize

    from sketch2pose.drawing.render import LineRenderer
    from sketch2pose.drawing.scene import Scene

    asm = load_assembly("plate_peg")
    big = asm.camera(224)
    small = replace(big.resized(64), units_per_px=big.units_per_px * 224 / 64 * 0.5)
    with Scene(list(asm.parts), big) as s1, Scene(list(asm.parts), small) as s2:
        a = LineRenderer(s1).draw(asm.assembled).lines
        b = LineRenderer(s2).draw(asm.assembled).lines
    r = resample_lines(skeletonize(a), big, small, 1)
    from sketch2pose.drawing.distance import chamfer_distance

    assert chamfer_distance(r, b) < 1.0


def test_camera_without_scale_or_centre_is_fitted(tmp_path):
    """The base part fixes the 2-D similarity: the fitted scale is within 1 % and the peg is found."""
    path = _freecad_problems()[2]
    data = json.loads(path.read_text())
    true_upp = data["camera"].pop("units_per_px")
    data["camera"].pop("center_world")
    for part in data["parts"]:
        part["mesh"] = str((path.parent / part["mesh"]).resolve())
    for st in data["steps"]:
        st["sketch"] = str((path.parent / st["sketch"]).resolve())
    f = tmp_path / "unscaled.json"
    f.write_text(json.dumps(data))
    problem = load_problem(f)
    assert problem.camera_unknown == ("units_per_px", "center_world")
    result = solve(problem, SolverConfig(method="refine"), progress=False)
    assert abs(result.camera.units_per_px / true_upp - 1) < 0.01
    assert any("fitted from the drawing of the placed parts" in n for n in result.notes)
    assert _adds_ok(problem, "peg", result.poses["peg"], load_poses(path.with_suffix(".truth.json")))


def test_negative_solver_margin_is_refused():
    import pytest

    from sketch2pose.errors import Sketch2PoseError
    from sketch2pose.solver.solve import SolverConfig

    with pytest.raises(Sketch2PoseError, match="seat_margin_px must be >= 0"):
        SolverConfig(seat_margin_px=-0.1)
    with pytest.raises(Sketch2PoseError, match="mate_reach must be >= 0"):
        SolverConfig(mate_reach=-0.5)


def test_coarse_start_finds_a_shaft_hidden_in_its_bore(tmp_path):
    """The gearbox's shaft shows little more than its ends (the rest runs inside the housing's
    bore); sliding each orientation's lines over the sketch still puts the best coarse start at
    the true orientation and within a few mm, where the centroid of the unexplained lines did not
    (90 deg and 12 mm off)."""
    from sketch2pose.drawing.scene import Scene
    from sketch2pose.solver.coarse import coarse_starts
    from sketch2pose.solver.scoring import Scorer

    paths = write_manual(load_assembly("gearbox"), tmp_path)
    problem, truth = load_problem(paths["problem"]), load_poses(paths["truth"])
    k = [s.adds for s in problem.steps].index("shaft")
    poses = {**problem.known, **{s.adds: truth[s.adds] for s in problem.steps[:k]}}
    with Scene(list(problem.parts), problem.camera, problem.units) as scene:
        scene.set_poses(poses)
        scorer = Scorer(scene, list(poses), "shaft", problem.load_sketch(k).lines)
        pts = np.concatenate([problem.part(n).mesh.vertices @ T[:3, :3].T + T[:3, 3] for n, T in poses.items()])
        (_, T), *_ = coarse_starts(scorer, problem.part("shaft"), problem.camera, pts.mean(0), 3)
        assert scorer(truth["shaft"]) < 0.05  # canonical lines: the true pose draws the sketch
    part = problem.part("shaft")
    e = pose_errors(T, truth["shaft"], part.mesh.vertices, symmetry=part.symmetry, units_per_px=problem.camera.units_per_px)
    assert e.rotation_deg < 1.0 and e.translation_in_plane < 3.0


def test_coarse_orientations_cover_the_base_frame():
    from scipy.spatial.transform import Rotation

    from sketch2pose.solver.coarse import coarse_orientations

    quarter, tilted = (Rotation.from_euler("z", a, degrees=True).as_matrix() for a in (90, 30))
    assert len(coarse_orientations([np.eye(3)])) == 24
    assert len(coarse_orientations([np.eye(3), quarter])) == 24  # the same set
    both = coarse_orientations([np.eye(3), tilted])
    assert len(both) == 48 and any(np.allclose(R, tilted) for R in both)


def test_hidden_lines_seat_the_turned_shaft_in_its_gear(tmp_path):
    """gear_shaft turned 30 deg: the drawing at the true pose has the sketch's line types (the
    render takes the sketch's path: specks dropped, redrawn at one width) and the depth settles
    in the seat; compared raw, the true depth scored 0.018 and lost to a contact 40 mm off."""
    from sketch2pose.cad.library import list_assemblies, turned
    from sketch2pose.drawing.scene import Scene
    from sketch2pose.solver.depth import settle_depth
    from sketch2pose.solver.scoring import Scorer

    asm = turned(load_assembly("gear_shaft"), 30.0, seed=list_assemblies("seen").index("gear_shaft"))
    paths = write_manual(asm, tmp_path)
    problem, truth = load_problem(paths["problem"]), load_poses(paths["truth"])
    placed = list(problem.known)
    with Scene(list(problem.parts), problem.camera, problem.units) as scene:
        scene.set_poses(problem.known)
        scorer = Scorer(scene, placed, "shaft", problem.load_sketch(0).lines)
        T_true = truth["shaft"]
        assert scorer.line_type_mismatch(T_true) < 0.002
        parts = [(problem.part(n), problem.known[n]) for n in placed]
        depth = settle_depth(scorer, T_true, problem.part("shaft"), parts, problem.camera, SolverConfig())
    assert depth.seated and depth.text.startswith("seat")
    assert np.linalg.norm(depth.T[:3, 3] - T_true[:3, 3]) < 1.0


def test_a_step_is_flagged_when_depths_far_apart_explain_its_drawing():
    from sketch2pose.solver.step import UNDETERMINED_DEPTH, undetermined

    assert undetermined(0.0, 40.0, "mm") == ""
    assert undetermined(float("inf"), 40.0, "mm") == ""  # the first part: nothing to rest on
    assert undetermined(UNDETERMINED_DEPTH * 40.0, 40.0, "mm") == ""
    reason = undetermined(126.6, 36.5, "mm")
    assert reason.startswith("depth along the view") and "126.6 mm" in reason


def test_cli_ladder_takes_its_rungs_and_refuses_unknown_ones(tmp_path, capsys):
    path = _freecad_problems()[1]
    out = tmp_path / "result.json"
    assert main(["solve", str(path), "--out", str(out), "--ladder"]) == 0
    step = json.loads(out.read_text())["steps"][0]
    assert step["status"] == "ok" and [r["rung"] for r in step["rungs"]] == ["refine"]
    assert step["evidence"]["explained"] and step["decisions"][0]["rule"] == "depth"
    capsys.readouterr()
    assert main(["solve", str(path), "--out", str(tmp_path / "r2.json"), "--ladder", "wider"]) == 2
    err = capsys.readouterr().err.strip()
    assert "valid choices: 'wide', 'agent'" in err and len(err.splitlines()) == 1


def test_a_part_on_the_axis_of_a_part_its_step_left_open_is_open_too():
    """A collar slid onto an exploded shaft follows the shaft wherever the exploded-view rule put
    it (the FreeCAD triple, its sketch with 2-px gaps: the shaft 0.42 d off and flagged, the
    collar 2.4 d off on its axis and `ok` before)."""
    shaft = StepResult(index=0, part="shaft", undetermined="depth along the view: poses 69.5 mm apart ...")
    collar = StepResult(index=1, part="collar", depth_from="shaft")
    inherit_open_depth(collar, [shaft])
    assert collar.undetermined == "depth from shaft's axis, whose own depth step 0 left open"
    on_base = StepResult(index=1, part="collar", depth_from="base")
    inherit_open_depth(on_base, [shaft])  # the base was given: its depth is the problem's
    assert on_base.undetermined == ""
    settled = StepResult(index=0, part="shaft")
    inherit_open_depth(collar := StepResult(index=1, part="collar", depth_from="shaft"), [settled])
    assert collar.undetermined == ""
