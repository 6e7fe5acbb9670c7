"""A sub-assembly joined in one step: the gearbox's drive (the gear on its shaft) built on its
own in its own drawing, then joined to the housing as one body."""

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest

from sketch2pose.cad.library import load_assembly
from sketch2pose.cli import main
from sketch2pose.drawing.manual import draw_manual
from sketch2pose.drawing.render import LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.errors import ProblemError
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_problem


def _drive_problem(folder):
    a = load_assembly("gearbox")
    cam = a.camera(224)
    manual = draw_manual(a, cam)
    cv2.imwrite(str(folder / "housing.png"), manual[1].image)
    cv2.imwrite(str(folder / "joined.png"), manual[3].image)
    # The drive in its own frame (the shaft's file frame), drawn where it lies.
    T_shaft = a.assembled["shaft"]
    T_group = {"shaft": np.eye(4), "gear": np.linalg.inv(T_shaft) @ a.assembled["gear"]}
    parts = [a.part("shaft"), a.part("gear")]
    centre = np.mean([p.mesh.vertices.mean(0) + T_group[p.name][:3, 3] for p in parts], axis=0)
    with Scene(parts, replace(cam, center_world=tuple(centre))) as scene:
        scene.set_poses(T_group)
        cv2.imwrite(str(folder / "drive.png"), LineRenderer(scene).draw(parts=["shaft", "gear"]).image)
    spec = [{"name": p.name, "mesh": str(p.source), "symmetry": p.symmetry.to_dict()} for p in a.parts]
    spec[0]["pose"] = a.assembled["base"].tolist()
    data = {
        "units": "mm", "camera": cam.to_dict(), "parts": spec,
        "subassemblies": [{"name": "drive", "base": "shaft", "steps": [{"sketch": "drive.png", "adds": "gear"}]}],
        "steps": [{"sketch": "housing.png", "adds": "housing"}, {"sketch": "joined.png", "adds": "drive"}],
    }  # fmt: skip
    (folder / "problem.json").write_text(json.dumps(data))
    return folder / "problem.json", a, data


def test_a_subassembly_built_alone_is_joined_as_one_body(tmp_path):
    path, a, _ = _drive_problem(tmp_path)
    out = tmp_path / "out" / "result.json"
    assert main(["solve", str(path), "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert [(s["subassembly"], s["part"], s["status"]) for s in result["steps"]] == [
        ("drive", "gear", "ok"), ("", "housing", "ok"), ("", "drive", "ok"),
    ]  # fmt: skip
    problem = load_problem(path)
    for name in ("housing", "shaft", "gear"):
        part = problem.part(name)
        e = pose_errors(np.array(result["parts"][name]["pose"]), a.assembled[name], part.mesh.vertices, symmetry=part.symmetry,
                        surface=part.mesh)  # fmt: skip
        assert e.adds < 0.1 * e.diameter, (name, e.adds)
    assert (tmp_path / "out" / "result_overlay_drive_step_00.png").is_file()
    glb = (tmp_path / "out" / "assembly.glb").read_bytes()
    nodes = json.loads(glb[20 : 20 + int.from_bytes(glb[12:16], "little")])["nodes"][1:]
    # The drive's parts arrive with the main step that joins it (step 1), in the file and the report's view.
    assert {n["name"]: n["extras"]["step"] for n in nodes} == {"base": -1, "housing": 0, "shaft": 1, "gear": 1}
    assert (tmp_path / "out" / "result_overlay_step_01.png").is_file()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["subassemblies"][0].update(name="gear"), "the name 'gear' is taken"),
        (lambda d: d["subassemblies"][0].update(base="base"), "base 'base' already has a pose"),
        (lambda d: d["steps"].pop(), "subassembly 'drive' is never joined"),
        (lambda d: d["steps"].append({"sketch": "joined.png", "adds": "gear"}), "adds part 'gear', which step 0 already adds"),
    ],
)
def test_bad_subassemblies_are_one_line_errors(tmp_path, change, message):
    path, _, data = _drive_problem(tmp_path)
    change(data)
    path.write_text(json.dumps(data))
    with pytest.raises(ProblemError, match=message):
        load_problem(path)


def test_render_refuses_a_problem_with_subassemblies_in_one_line(tmp_path, capsys):
    path, _, _ = _drive_problem(tmp_path)
    assert main(["render", str(path), "--out", str(tmp_path / "drawn")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has subassemblies (drive)" in err
