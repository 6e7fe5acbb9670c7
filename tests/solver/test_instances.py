"""A step that adds several parts: the four legs of the table in one drawing, solved and scored
by the best assignment of identical parts."""

import json

import cv2
import numpy as np
import pytest

from sketch2pose.cad.library import load_assembly
from sketch2pose.cli import main
from sketch2pose.drawing.manual import draw_manual
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_problem
from sketch2pose.solver.instances import identical, interchangeable, match_truth


@pytest.fixture(scope="module")
def four_legs(tmp_path_factory):
    """The table's manual as one step: the top given, the drawing of all four legs in place."""
    a = load_assembly("table")
    cam = a.camera(224)
    folder = tmp_path_factory.mktemp("four_legs")
    cv2.imwrite(str(folder / "legs.png"), draw_manual(a, cam)[-1].image)
    parts = [{"name": p.name, "mesh": str(p.source), "symmetry": p.symmetry.to_dict()} for p in a.parts]
    parts[0]["pose"] = a.assembled["top"].tolist()
    problem = {"units": a.units, "camera": cam.to_dict(), "parts": parts, "steps": [{"sketch": "legs.png", "adds": a.steps[1:]}]}
    (folder / "problem.json").write_text(json.dumps(problem))
    (folder / "problem.truth.json").write_text(json.dumps({"poses": {n: a.assembled[n].tolist() for n in a.steps[1:]}}))
    return folder, a


def test_four_legs_in_one_step_each_go_where_a_leg_is_drawn(four_legs, capsys):
    folder, a = four_legs
    out = folder / "out" / "result.json"
    assert main(["solve", str(folder / "problem.json"), "--out", str(out), "--truth", str(folder / "problem.truth.json")]) == 0
    result = json.loads(out.read_text())
    assert [s["status"] for s in result["steps"]] == ["ok"] * 4 and {s["group"] for s in result["steps"]} == {0}
    assert result["interchangeable"] == [["leg1", "leg2", "leg3", "leg4"]]
    problem = load_problem(folder / "problem.json")
    found = {n: np.array(p["pose"]) for n, p in result["parts"].items()}
    match = match_truth(problem, found, a.assembled)
    assert sorted(match.values()) == ["leg1", "leg2", "leg3", "leg4"]  # one leg each
    mesh = problem.part("leg1").mesh
    for name, T in found.items():
        e = pose_errors(T, a.assembled[match[name]], mesh.vertices, surface=mesh)
        assert e.adds < 0.02 * e.diameter, name  # measured: <= 0.06 mm of a 55 mm leg
    assert capsys.readouterr().out.count("(< 0.1 d") == 4  # the printed errors use the assignment too


def test_identical_parts_and_their_groups(four_legs):
    folder, a = four_legs
    problem = load_problem(folder / "problem.json")
    assert identical(problem.part("leg1"), problem.part("leg4")) and not identical(problem.part("leg1"), problem.part("top"))
    assert interchangeable(problem) == [("leg1", "leg2", "leg3", "leg4")]
    # Swapped poses are matched back; a part outside any group stays itself.
    swapped = {"leg1": a.assembled["leg2"], "leg2": a.assembled["leg1"], "leg3": a.assembled["leg3"]}
    assert match_truth(problem, swapped, a.assembled) == {"leg1": "leg2", "leg2": "leg1", "leg3": "leg3"}
