"""A manual page in, no camera scale: the FreeCAD sample's goal_00 laid on a page with margins,
a step number, a caption and a border, its camera giving only the view directions."""

from __future__ import annotations

import json

import cv2
import numpy as np

from sketch2pose.cli import main
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.solve import SolverConfig, solve, write_result
from tests.datasets import FREECAD

TRUE_UPP = 0.7  # mm per px of the sample's drawings (and of this page)


def _page_problem(tmp_path, pages: int = 1) -> tuple:
    """problem.json beside page.png (540 x 600: goal_00 once, or goal_00 and goal_01 stacked)."""
    page = np.full((600, 540) if pages == 1 else (900, 540), 230, np.uint8)
    for k in range(pages):
        a = cv2.imread(str(FREECAD / "sketches" / f"goal_0{k}.png"), cv2.IMREAD_GRAYSCALE)
        y = 150 + 380 * k
        page[y : y + 224, 170:394] = np.minimum(page[y : y + 224, 170:394], a)
        cv2.putText(page, str(k + 1), (40, y - 70), cv2.FONT_HERSHEY_SIMPLEX, 1.5, 0, 3)
        cv2.putText(page, "Push the peg into the hole", (120, y + 300), cv2.FONT_HERSHEY_SIMPLEX, 0.55, 0, 1)
    cv2.rectangle(page, (8, 8), (page.shape[1] - 9, page.shape[0] - 9), 0, 2)
    return _directions_only(tmp_path, "page.png", page)


def _directions_only(tmp_path, name: str, page: np.ndarray) -> tuple:
    """(problem.json, truth) of goal_00 with `page` as its sketch and only the view directions."""
    cv2.imwrite(str(tmp_path / name), page)
    data = json.loads((FREECAD / "problems" / "goal_00.json").read_text())
    for key in ("units_per_px", "center_world", "image_size"):
        data["camera"].pop(key)
    for part in data["parts"]:
        part["mesh"] = str((FREECAD / "problems" / part["mesh"]).resolve())
    data["steps"][0]["sketch"] = name
    (tmp_path / "problem.json").write_text(json.dumps(data))
    return tmp_path / "problem.json", load_poses(FREECAD / "problems" / "goal_00.truth.json")


def test_a_page_without_camera_scale_is_solved(tmp_path):
    path, truth = _page_problem(tmp_path)
    problem = load_problem(path)
    result = solve(problem, SolverConfig(method="refine"), progress=False)
    (step,) = result.steps
    assert step.status == "ok"
    assert abs(step.camera.units_per_px / TRUE_UPP - 1) < 0.01
    assert step.camera_given == ["view_dir", "screen_right", "screen_up"]
    assert step.camera_fitted == ["units_per_px", "center_world", "roll_deg"] and step.camera_read == ["image_size"]
    part = problem.part("peg")
    e = pose_errors(result.poses["peg"], truth["peg"], part.mesh.vertices, symmetry=part.symmetry, units_per_px=TRUE_UPP)
    assert e.within() and e.rotation_deg < 3.0 and e.translation_in_plane < 1.5
    out = write_result(result, problem, tmp_path / "out" / "r.json")
    res = json.loads(out.read_text())["steps"][0]
    assert res["camera"]["image_size"] == list(step.camera.image_size) and res["sketch_box"] == list(step.sketch_box)
    assert "roll_deg" in res["camera_fit"] and (tmp_path / "out" / "r_overlay_step_00.png").is_file()
    overlay = cv2.imread(str(tmp_path / "out" / "r_overlay_step_00.png"))
    assert overlay.shape[:2] == step.camera.image_size[::-1]


def test_cli_refuses_a_page_of_two_drawings_without_crop(tmp_path, capsys):
    path, _ = _page_problem(tmp_path, pages=2)
    rc = main(["solve", str(path), "--out", str(tmp_path / "r.json")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "holds 2 drawings" in err and "'crop'" in err and len(err.splitlines()) == 1


def test_render_fits_the_camera_of_a_page_as_the_solver_does(tmp_path, capsys):
    """`render --poses` on a page problem draws at the found drawing's size with the fitted camera:
    the truth's drawing lies on the sketch (the overlay's lines mostly black: both)."""
    path, _ = _page_problem(tmp_path)
    truth = FREECAD / "problems" / "goal_00.truth.json"
    assert main(["render", str(path), "--poses", str(truth), "--out", str(tmp_path / "drawn")]) == 0
    assert "fitted from the drawing of the placed parts" in capsys.readouterr().out
    drawn = cv2.imread(str(tmp_path / "drawn" / "step_00.png"), cv2.IMREAD_GRAYSCALE) < 128
    sketch = load_problem(path).load_sketch(0)
    assert drawn.shape == sketch.lines.shape
    from sketch2pose.drawing.distance import chamfer_distance

    assert chamfer_distance(drawn, sketch.lines) < 1.0  # [px]


def test_a_small_base_part_is_fitted_again_with_the_added_part(tmp_path):
    """The same page with the peg as the base and the plate added: the peg alone fixes the scale
    loosely (the first fit is 11 % off, the plate then 13 deg off), so the camera is fitted again
    with the plate placed and the step solved again there: the plate within ADD-S 0.1 d and 2
    deg, the scale within 3 %."""
    path, truth = _page_problem(tmp_path)
    data = json.loads(path.read_text())
    plate, peg = data["parts"]
    T_plate = np.asarray(plate.pop("pose"))
    peg["pose"] = np.asarray(truth["peg"]).tolist()
    data["parts"], data["steps"][0]["adds"] = [peg, plate], "plate"
    path.write_text(json.dumps(data))
    problem = load_problem(path)
    result = solve(problem, SolverConfig(method="refine"), progress=False)
    (step,) = result.steps
    assert abs(step.camera.units_per_px / TRUE_UPP - 1) < 0.03
    assert any("fitted again with plate placed" in n for n in result.notes)
    part = problem.part("plate")
    e = pose_errors(result.poses["plate"], T_plate, part.mesh.vertices, symmetry=part.symmetry, units_per_px=TRUE_UPP)
    assert e.within() and e.rotation_deg < 2.0


def _drawing_sheet(tmp_path) -> tuple:
    """goal_00 on a CAD drawing sheet (A4 landscape at 3.5 px/mm: a frame with zone marks and a
    title block joined to it), the camera giving only the view directions, no crop."""
    h, w = 735, 1040
    page = np.full((h, w), 255, np.uint8)
    cv2.rectangle(page, (35, 35), (w - 36, h - 36), 0, 2)
    for x in np.linspace(35, w - 36, 9)[1:-1].astype(int):
        cv2.line(page, (x, 20), (x, 35), 0, 1)
        cv2.line(page, (x, h - 36), (x, h - 21), 0, 1)
    for y in np.linspace(35, h - 36, 7)[1:-1].astype(int):
        cv2.line(page, (20, y), (35, y), 0, 1)
        cv2.line(page, (w - 36, y), (w - 21, y), 0, 1)
    x0, y0 = w - 36 - 420, h - 36 - 140
    cv2.rectangle(page, (x0, y0), (w - 36, h - 36), 0, 2)
    for y in (y0 + 35, y0 + 70, y0 + 105):
        cv2.line(page, (x0, y), (w - 36, y), 0, 1)
    cv2.line(page, (x0 + 140, y0), (x0 + 140, h - 36), 0, 1)
    cv2.putText(page, "PLATE AND PEG  A4  1:1", (x0 + 150, y0 + 25), cv2.FONT_HERSHEY_SIMPLEX, 0.6, 0, 1)
    a = cv2.imread(str(FREECAD / "sketches" / "goal_00.png"), cv2.IMREAD_GRAYSCALE)
    page[200:424, 300:524] = np.minimum(page[200:424, 300:524], a)
    return _directions_only(tmp_path, "sheet.png", page)


def test_a_drawing_sheet_taken_whole_is_not_ok_unless_right(tmp_path):
    """Taken whole (sketch_box = the sheet), the camera fit leaves the plate's own lines 16 px
    off and the peg 0.7 d from its truth: the step is doubtful, and the note says the placed
    parts do not explain their own lines (measured: 84 % of them)."""
    path, truth = _drawing_sheet(tmp_path)
    problem = load_problem(path)
    result = solve(problem, SolverConfig(), progress=False)
    (step,) = result.steps
    part = problem.part("peg")
    e = pose_errors(result.poses["peg"], truth["peg"], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh)
    right = e.within()
    assert step.status == "ok" if right else step.status == "doubtful"
    if not right:
        assert step.evidence.floor.share > 0.4 and "own lines" in step.evidence.why
        assert any("doubtful" in n for n in result.notes)


def test_a_drawing_sheet_is_solved_as_its_crop(tmp_path):
    """A CAD drawing sheet (border, zone marks, a title block joined to the border) holding the
    sample's drawing, solved without a crop: before, the sheet was taken whole as the drawing and
    the peg ended diameters off; now its drawing area is found and solved like the crop."""
    from tests.sheets import iso_sheet

    sample = cv2.imread(str(FREECAD / "sketches" / "goal_00.png"), cv2.IMREAD_GRAYSCALE)
    path, truth = _directions_only(tmp_path, "sheet.png", iso_sheet(sample, (420, 230)))
    problem = load_problem(path)
    result = solve(problem, SolverConfig(method="refine"), progress=False)
    (step,) = result.steps
    x0, y0, x1, y1 = step.sketch_box
    # The drawing (pasted at 420, 230, 224 px square) and its margin, not the sheet.
    assert x0 >= 390 and y0 >= 200 and x1 <= 420 + 224 + 30 and y1 <= 230 + 224 + 30, step.sketch_box
    part = problem.part("peg")
    e = pose_errors(result.poses["peg"], truth["peg"], part.mesh.vertices, symmetry=part.symmetry, units_per_px=TRUE_UPP)
    assert step.status == "ok" and e.within() and e.rotation_deg < 3.0


def test_a_page_of_three_steps_is_split_in_reading_order(tmp_path):
    """The table's first three legs drawn as three numbered steps on one page; three steps name
    the page without a crop: each is given its own drawing, left to right, and solved."""
    from sketch2pose.cad.library import load_assembly
    from sketch2pose.drawing.manual import draw_manual

    a = load_assembly("table")
    drawings = draw_manual(a, a.camera(224))
    page = np.full((420, 900), 255, np.uint8)
    for k in range(3):
        x = 40 + 290 * k
        page[120:344, x : x + 224] = np.minimum(page[120:344, x : x + 224], drawings[k + 1].image)
        cv2.putText(page, str(k + 1), (x, 70), cv2.FONT_HERSHEY_SIMPLEX, 1.5, 0, 3)
    cv2.imwrite(str(tmp_path / "page.png"), page)
    camera = {k: v for k, v in a.camera(224).to_dict().items() if k in ("projection", "view_dir", "screen_right", "screen_up")}
    parts = [{"name": p.name, "mesh": str(p.source), "symmetry": p.symmetry.to_dict()} for p in a.parts]
    parts[0]["pose"] = a.assembled["top"].tolist()
    data = {
        "units": "mm",
        "camera": camera,
        "parts": parts,
        "steps": [{"sketch": "page.png", "adds": f"leg{k}"} for k in (1, 2, 3)],
    }
    (tmp_path / "problem.json").write_text(json.dumps(data))
    problem = load_problem(tmp_path / "problem.json")
    boxes = [problem.load_sketch(k).box for k in range(3)]
    assert [b[0] < 40 + 290 * k + 224 and b[2] > 40 + 290 * k for k, b in enumerate(boxes)] == [True] * 3  # left to right
    result = solve(problem, SolverConfig(method="refine"), progress=False)
    leg = problem.part("leg1")
    for k, s in enumerate(result.steps):
        e = pose_errors(s.pose, a.assembled[f"leg{k + 1}"], leg.mesh.vertices, symmetry=leg.symmetry, surface=leg.mesh)
        assert s.status == "ok" and e.within(), (s.part, s.status, e.adds)
