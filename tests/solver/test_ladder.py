"""The escalation ladder and acceptance by evidence, through whole solves."""

import json

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.manual import write_manual
from sketch2pose.drawing.render import LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.ladder import LADDER, Rung, better
from sketch2pose.solver.solve import SolverConfig, solve, write_result
from tests.datasets import FREECAD


def _tilted_problem(tmp_path, name="flange_shaft", axis=(0.6894, -0.7244, 0.0), deg=10.17, lift=0.544):
    """The assembly's second part turned `deg` about a horizontal axis through its centre and
    lifted `lift` of its size off its seat, drawn by our renderer: (problem path, true pose)."""
    asm = load_assembly(name)
    paths = write_manual(asm, tmp_path)
    data = json.loads(paths["problem"].read_text())
    data["steps"] = data["steps"][:1]
    moved = data["steps"][0]["adds"]
    part = next(p for p in asm.parts if p.name == moved)
    T0 = np.asarray(asm.assembled[moved])
    R = Rotation.from_rotvec(np.deg2rad(deg) * np.asarray(axis) / np.linalg.norm(axis)).as_matrix()
    c = T0[:3, :3] @ part.centre + T0[:3, 3]
    T = np.eye(4)
    T[:3, :3] = R @ T0[:3, :3]
    T[:3, 3] = R @ (T0[:3, 3] - c) + c + np.array([0.0, 0.0, lift * part.size])
    with Scene(list(asm.parts), asm.camera()) as scene:
        scene.set_poses({**asm.assembled, moved: T})
        image = LineRenderer(scene).draw(parts=asm.steps[:2]).image
    cv2.imwrite(str(tmp_path / "sketches" / "tilted.png"), image)
    data["steps"][0]["sketch"] = "sketches/tilted.png"
    path = tmp_path / "tilted.json"
    path.write_text(json.dumps(data))
    return path, T


def test_a_tilted_lifted_part_that_refinement_misfits_is_solved_by_the_ladder(tmp_path):
    """The shaft drawn 10 deg tilted and 35 mm over its flange: refinement alone ends 6.1 deg off,
    seated, its drawing explaining the sketch only narrowly (6 % of its lines off the sketch: the
    evidence is marginal); the wide rung's starts over SO(3), free of the mate prior, end within
    1 deg and 1 mm in the drawing plane and explain it clearly better; the depth along the view
    is then flagged (it rests on nothing: the hidden lines allow a range)."""
    path, T_true = _tilted_problem(tmp_path)
    problem = load_problem(path)
    part = problem.part("shaft")
    cam = problem.camera
    kw = dict(view_dir=np.asarray(cam.view_dir), screen_right=np.asarray(cam.screen_right), screen_up=np.asarray(cam.screen_up))

    alone = solve(problem, SolverConfig(ladder=()), progress=False).steps[0]
    e = pose_errors(alone.pose, T_true, part.mesh.vertices, symmetry=part.symmetry, **kw)
    assert alone.rung == "refine" and e.rotation_deg > 4.0 and alone.evidence.marginal
    assert alone.evidence.missing > 0.04  # measured 0.06

    step = solve(problem, SolverConfig(), progress=False).steps[0]
    e = pose_errors(step.pose, T_true, part.mesh.vertices, symmetry=part.symmetry, **kw)
    assert step.status == "ok" and step.rung == "wide" and step.evidence.explained
    assert [r["rung"] for r in step.rungs] == ["refine", "wide"]
    assert step.evidence.left < alone.evidence.left - 0.02
    assert e.rotation_deg < 1.0 and e.translation_in_plane < 1.0  # measured 0.5 deg
    assert step.undetermined.startswith("depth along the view")
    assert step.renders == sum(r["drawings"] for r in step.rungs)


def test_a_line_no_pose_explains_ends_doubtful_with_its_region_marked(tmp_path):
    """The FreeCAD sample's first goal with a stray 40 px stroke drawn beside the peg: no rung's
    drawing explains it; the step is doubtful, the region is recorded and framed in the overlay."""
    src = FREECAD / "problems" / "goal_00.json"
    data = json.loads(src.read_text())
    image = cv2.imread(str(FREECAD / "sketches" / "goal_00.png"), cv2.IMREAD_GRAYSCALE)
    truth = load_poses(src.with_suffix(".truth.json"))
    problem = load_problem(src)
    with Scene(list(problem.parts), problem.camera) as scene:
        scene.set_poses({**problem.known, **truth})
        d = LineRenderer(scene).draw(parts=["peg"])
    rows, cols = np.nonzero(d.lines)
    x, y = int(cols.max()) + 6, int(rows.mean())
    cv2.line(image, (x, y - 20), (x + 8, y + 20), 0, 2)
    (tmp_path / "sketches").mkdir()
    cv2.imwrite(str(tmp_path / "sketches" / "stray.png"), image)
    data["steps"][0]["sketch"] = "sketches/stray.png"
    data["parts"] = [{**p, "mesh": str((src.parent / p["mesh"]).resolve())} for p in data["parts"]]
    path = tmp_path / "stray.json"
    path.write_text(json.dumps(data))
    problem = load_problem(path)
    result = solve(problem, SolverConfig(ladder=("wide",)), progress=False)
    (step,) = result.steps
    assert step.status == "doubtful"
    assert [r["rung"] for r in step.rungs] == ["refine", "wide"]
    assert any(g.kind == "unexplained" and g.box[0] <= x + 8 and g.box[2] >= x for g in step.evidence.regions)
    assert any("doubtful" in n for n in result.notes)
    out = write_result(result, problem, tmp_path / "out" / "result.json")
    saved = json.loads(out.read_text())["steps"][0]
    assert saved["status"] == "doubtful" and saved["evidence"]["regions"]
    overlay = cv2.imread(str(tmp_path / "out" / "result_overlay_step_00.png"))[..., ::-1]
    magenta = np.all(overlay == (240, 0, 200), axis=-1)
    assert magenta.sum() > 50


def test_rungs_widen_the_search_and_drop_the_mate_prior():
    cfg = SolverConfig()
    wide = LADDER["wide"].config(cfg)
    assert wide.grid == cfg.wide_grid and wide.mates == 0 and wide.method == "refine" and wide.starts >= cfg.starts
    agent = LADDER["agent"].config(cfg)
    assert agent.method == "agent+refine" and agent.mates == cfg.mates
    assert Rung("x").config(SolverConfig(grid=500)).grid == 500  # never narrower than the configured grid


def test_a_ladder_rung_that_is_not_known_is_refused_with_the_choices():
    from sketch2pose.errors import Sketch2PoseError

    with pytest.raises(Sketch2PoseError, match="valid choices: 'wide', 'agent'"):
        SolverConfig(ladder=("wider",))


def test_better_puts_explained_first_then_clearly_less_left_unexplained():
    from sketch2pose.solver.config import StepResult
    from sketch2pose.solver.evidence import Evidence, NoiseFloor

    floor = NoiseFloor(2.5, 2.0)

    def step(explained, missing, distance):
        s = StepResult(0, "p", distance_px=distance)
        s.evidence = Evidence(missing, 0.0, 0.3, 100, floor, (), explained, "" if explained else "x")
        return s

    assert better(step(True, 0.05, 0.5), step(False, 0.01, 0.1))
    assert better(step(False, 0.05, 0.9), step(False, 0.20, 0.1))
    assert better(step(True, 0.01, 0.1), step(True, 0.05, 0.1))
    assert not better(step(True, 0.04, 0.1), step(True, 0.05, 0.2))  # explained alike: the first stands


def test_the_ladder_is_anytime_no_rung_starts_past_the_budget(tmp_path):
    """With a budget the first rung spends, the wider rungs are skipped and say why; the first
    rung's pose stands."""
    path, _ = _tilted_problem(tmp_path)
    step = solve(load_problem(path), SolverConfig(ladder_seconds=1e-6), progress=False).steps[0]
    assert step.rung == "refine"
    assert [r["rung"] for r in step.rungs] == ["refine", "wide", "agent"]
    assert all("budget" in r["skipped"] for r in step.rungs[1:])
