"""The README's CAD flow on one multi-solid STEP assembly exported by FreeCAD: import, render,
solve, demo, each reading what the one before wrote."""

import json
import shutil

import numpy as np
import trimesh

from sketch2pose.cli import main
from sketch2pose.export import read_step_placements
from sketch2pose.export.gltf import T_GLTF_WORLD
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from tests.datasets import CAD_EXPORTS


def test_import_render_solve_demo_on_a_multi_solid_step(tmp_path, capsys):
    product = tmp_path / "product"
    product.mkdir()
    shutil.copy(CAD_EXPORTS / "shaft_support.step", product)
    assembly = product / "assembly.yaml"
    assert main(["import", str(product / "shaft_support.step"), "--out", str(assembly)]) == 0
    assert main(["render", str(assembly), "--out", str(tmp_path / "manual")]) == 0
    problem = json.loads((tmp_path / "manual" / "problem.json").read_text())
    # Every part names its solid in the shared file: without it the solve cannot tell them apart.
    assert [(p["name"], p["solid"]) for p in problem["parts"]] == [("block", "block"), ("shaft", "shaft"), ("collar", "collar")]
    result = tmp_path / "solved" / "result.json"
    truth = tmp_path / "manual" / "problem.truth.json"
    assert main(["solve", str(tmp_path / "manual" / "problem.json"), "--out", str(result), "--truth", str(truth)]) == 0
    solved = {n: np.array(p["pose"]) for n, p in json.loads(result.read_text())["parts"].items()}
    true = load_poses(truth)
    parts = load_problem(tmp_path / "manual" / "problem.json")
    for name in ("shaft", "collar"):
        mesh = parts.part(name).mesh
        e = pose_errors(solved[name], true[name], mesh.vertices, surface=mesh)
        assert e.adds < 0.02 * e.diameter, (name, e)
    # The solved assembly back as CAD: every part where result.json puts it (the base where the problem does).
    placed = {"block": np.eye(4), **solved}
    step = read_step_placements(result.parent / "assembly.step")
    scene = trimesh.load(result.parent / "assembly.glb", force="scene")
    for name, T in placed.items():
        assert np.abs(step[name] - T).max() < 1e-6, name
        T_glb = np.linalg.inv(T_GLTF_WORLD) @ scene.graph.get(name)[0]
        T_glb[:3, 3] *= 1000.0
        assert np.abs(T_glb - T).max() < 1e-6, name
    assert main(["demo", str(assembly), "--out", str(tmp_path / "demo"), "--no-video"]) == 0
    assert (tmp_path / "demo" / "report.html").is_file() and (tmp_path / "demo" / "assembly.step").is_file()
    out = capsys.readouterr().out
    assert "| 0 | shaft | ok |" in out and "| 1 | collar | ok |" in out
