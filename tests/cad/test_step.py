"""STEP parts: exact BREP edges, the file's units and placements, and the errors of bad files."""

import json

import cv2
import numpy as np
import pytest

from sketch2pose.cad.library import assembly_from_cad, load_assembly_file, write_assembly_from_cad
from sketch2pose.cad.parts import cad_parts, load_part
from sketch2pose.cli import main
from sketch2pose.drawing.distance import skeleton_chamfer
from sketch2pose.drawing.render import LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.errors import MeshError, ProblemError, UnitsError
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.solve import SolverConfig, solve
from tests.datasets import CAD_EXPORTS, FREECAD

PEG_STEP = FREECAD / "parts" / "peg.step"
MM_UNIT = "#259 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );"


def _feature_segments(part):
    e = part.edges
    return e.vertices[e.feature[:, 0]], e.vertices[e.feature[:, 1]]


def _point_to_segments(points, a, b):
    ab = b - a
    t = np.clip(((points[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12)[None], 0.0, 1.0)
    return np.linalg.norm(points[:, None] - (a[None] + t[..., None] * ab[None]), axis=-1).min(1)


def _step_problem(tmp_path, k):
    """The FreeCAD sample's goal k with the parts read from their STEP files."""
    data = json.loads((FREECAD / "problems" / f"goal_{k:02d}.json").read_text())
    for p in data["parts"]:
        p["mesh"] = str(FREECAD / "parts" / f"{p['name']}.step")
    data["steps"][0]["sketch"] = str(FREECAD / "sketches" / f"goal_{k:02d}.png")
    path = tmp_path / f"goal_{k:02d}.json"
    path.write_text(json.dumps(data))
    return path


def test_step_parts_draw_like_techdraw_at_least_as_well_as_their_stl(tmp_path):
    """The sample's five drawings by FreeCAD's TechDraw against ours of the same solids read from
    STEP and from STL (skeleton chamfer, full and visible-only): STEP at least as close on
    average, and within the raster's noise on each drawing (0.17-0.25 px full, 0.05-0.09 visible)."""
    scores = {"stl": [], "step": []}
    for k in range(5):
        stl = load_problem(FREECAD / "problems" / f"goal_{k:02d}.json")
        step = load_problem(_step_problem(tmp_path, k))
        poses = {**stl.known, **load_poses(FREECAD / "problems" / f"goal_{k:02d}.truth.json")}
        full = cv2.imread(str(FREECAD / "sketches" / f"goal_{k:02d}.png"), cv2.IMREAD_GRAYSCALE) < 128
        visible = cv2.imread(str(FREECAD / "sketches" / f"goal_{k:02d}.visible.png"), cv2.IMREAD_GRAYSCALE) < 128
        for name, problem in (("stl", stl), ("step", step)):
            assert all(p.source.suffix == f".{name}" for p in problem.parts)
            with Scene(list(problem.parts), problem.camera) as scene:
                d = LineRenderer(scene).draw(poses)
            scores[name].append((skeleton_chamfer(d.lines, full), skeleton_chamfer(d.visible, visible)))
    stl, step = np.asarray(scores["stl"]), np.asarray(scores["step"])
    assert (step[:, 0] <= 0.35).all() and (step[:, 1] <= 0.20).all()
    assert (step <= stl + 0.02).all()
    assert (step.mean(axis=0) <= stl.mean(axis=0) + 0.002).all(), (step.mean(axis=0), stl.mean(axis=0))


def test_step_edges_are_the_solids_sharp_edges_where_the_mesh_test_misses_one():
    """FreeCAD's own list of the wedge's sharp edges (faces meeting at an angle) against ours: a
    12 deg slope is below the mesh path's 30 deg test, a fillet's tangent edges are not drawn."""
    ref = np.asarray(json.loads((CAD_EXPORTS / "wedge_edges.json").read_text())["points"])
    step, stl = load_part(CAD_EXPORTS / "wedge.step", "mm"), load_part(CAD_EXPORTS / "wedge.stl", "mm")
    a, b = _feature_segments(step)
    assert _point_to_segments(ref, a, b).max() < 0.01  # every sharp edge drawn [mm]
    # ...and nothing else: our edges lie on FreeCAD's (sampled every 1 mm, so within half of it).
    mid = 0.5 * (a + b)
    assert np.linalg.norm(mid[:, None] - ref[None], axis=-1).min(1).max() < 0.75
    a, b = _feature_segments(stl)
    assert (_point_to_segments(ref, a, b) > 0.1).sum() >= 20  # the mesh path misses the slope's edge


def test_an_assembly_export_splits_into_parts_at_their_poses(tmp_path):
    found = cad_parts(CAD_EXPORTS / "plate_peg.step", "mm")
    assert [p.name for p, _ in found] == ["plate", "peg"]  # file order: the base first
    (_, T_plate), (peg, T_peg) = found
    truth = load_poses(FREECAD / "problems" / "goal_00.truth.json")["peg"]
    np.testing.assert_allclose(T_plate, np.eye(4), atol=1e-6)
    np.testing.assert_allclose(T_peg, truth, atol=1e-5)
    # Each solid in its own frame: the same coordinates as the single-part export.
    np.testing.assert_allclose(peg.bounds, load_part(PEG_STEP, "mm").bounds, atol=1e-5)
    out = write_assembly_from_cad(CAD_EXPORTS / "plate_peg.step", tmp_path / "asm" / "assembly.yaml", "mm")
    assembly = load_assembly_file(out)
    assert assembly.steps == ["plate", "peg"] and assembly.part("peg").cad_edges is not None
    np.testing.assert_allclose(assembly.assembled["peg"], truth, atol=1e-5)
    assert assembly_from_cad(CAD_EXPORTS / "plate_peg.step", "m")["parts"][1]["pose"][0][3] == pytest.approx(0.015)


@pytest.mark.parametrize(("unit", "scale"), [("( CONVERSION_BASED_UNIT('INCH',#9263) LENGTH_UNIT() NAMED_UNIT(#9264) );\n"
    "#9263 = LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE(25.4),#9265);\n#9264 = DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.);\n"
    "#9265 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );", 25.4),
    ("( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.CENTI.,.METRE.) );", 10.0)])  # fmt: skip
def test_the_files_length_unit_is_read_and_converted(tmp_path, unit, scale):
    text = PEG_STEP.read_text()
    assert MM_UNIT in text
    path = tmp_path / "peg.step"
    path.write_text(text.replace(MM_UNIT, f"#259 = {unit}"))
    mm = load_part(PEG_STEP, "mm")
    np.testing.assert_allclose(load_part(path, "mm").bounds, scale * mm.bounds, rtol=1e-5)
    np.testing.assert_allclose(load_part(path, "m").bounds, scale * mm.bounds / 1000, rtol=1e-5)


def test_a_problem_of_step_parts_solves(tmp_path):
    problem = load_problem(_step_problem(tmp_path, 0))
    result = solve(problem, SolverConfig(), progress=False)
    truth = load_poses(FREECAD / "problems" / "goal_00.truth.json")["peg"]
    peg = problem.part("peg")
    e = pose_errors(result.poses["peg"], truth, peg.mesh.vertices, symmetry=peg.symmetry)
    assert e.within() and e.rotation_deg < 3.0


def test_bad_step_files_are_refused_with_what_is_wrong(tmp_path):
    text = PEG_STEP.read_text()
    cases = {
        "no_unit.step": (
            text.replace(MM_UNIT, "#259 = ( NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );"),
            UnitsError,
            "no length unit",
        ),
        "notes.step": ("these are my notes, not a STEP file\n", MeshError, "not a STEP file"),
        "empty.step": ("", MeshError, "empty"),
    }
    for name, (body, error, words) in cases.items():
        (tmp_path / name).write_text(body)
        with pytest.raises(error, match=words):
            load_part(tmp_path / name, "mm")
    with pytest.raises(MeshError, match="no solid"):
        load_part(CAD_EXPORTS / "face.step", "mm")
    with pytest.raises(MeshError, match="holds 2 solids .*name the one"):
        load_part(CAD_EXPORTS / "plate_peg.step", "mm")
    with pytest.raises(MeshError, match="no solid named 'bolt'; its solids: plate, peg"):
        load_part(CAD_EXPORTS / "plate_peg.step", "mm", solid="bolt")
    (tmp_path / "plate.iges").write_text("IGES")
    with pytest.raises(MeshError, match=r"unknown part file format '\.iges'; valid choices: .*'\.step'"):
        load_part(tmp_path / "plate.iges", "mm")
    with pytest.raises(MeshError, match="'solid' is for STEP files"):
        load_part(FREECAD / "parts" / "peg.stl", "mm", solid="peg")


def test_cli_import_and_bad_cad_keys(tmp_path, capsys):
    out = tmp_path / "assembly.yaml"
    assert main(["import", str(CAD_EXPORTS / "plate_peg.step"), "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out and load_assembly_file(out).steps == ["plate", "peg"]
    data = json.loads((FREECAD / "problems" / "goal_00.json").read_text())
    data["parts"][0]["mesh"] = str(FREECAD / "parts" / "plate.stl")
    data["parts"][1].update(mesh=str(CAD_EXPORTS / "plate_peg.step"), solid="peg", tolerance=0)
    data["steps"][0]["sketch"] = str(FREECAD / "sketches" / "goal_00.png")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ProblemError, match=r"parts\[1\]\.tolerance \[mm\] must be >= 0\.001"):
        load_problem(bad)
    data["parts"][1]["tolerance"] = 0.01
    bad.write_text(json.dumps(data))
    assert load_problem(bad).part("peg").cad_edges is not None
    assert main(["import", str(CAD_EXPORTS / "face.step"), "--out", str(tmp_path / "face.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "holds no solid" in err


def test_bad_step_parts_end_solve_and_import_with_one_line_and_status_2(tmp_path, capsys):
    """Through the command line, as a user meets them: a STEP part with no length unit, a file
    that is not STEP, an empty one, one with no solid and one cut short each end `solve` and
    `import` with one line naming the file and what is wrong, exit status 2, and nothing written."""
    text = PEG_STEP.read_text()
    bad = {
        "no_unit.step": (text.replace(MM_UNIT, "#259 = ( NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) );"), "no length unit"),
        "notes.step": ("these are my notes, not a STEP file\n", "not a STEP file"),
        "empty.step": ("", "empty"),
        "face.step": ((CAD_EXPORTS / "face.step").read_text(), "holds no solid"),
        # cut short in the middle: OpenCASCADE would read part of a solid from what is left
        "cut.step": ("\n".join(text.splitlines()[:150] + text.splitlines()[289:]), "damaged"),
    }
    data = json.loads((FREECAD / "problems" / "goal_00.json").read_text())
    data["parts"][0]["mesh"] = str(FREECAD / "parts" / "plate.stl")
    data["steps"][0]["sketch"] = str(FREECAD / "sketches" / "goal_00.png")
    for name, (body, words) in bad.items():
        path = tmp_path / name
        path.write_text(body)
        data["parts"][1]["mesh"] = str(path)
        problem = tmp_path / f"{path.stem}.json"
        problem.write_text(json.dumps(data))
        out = tmp_path / f"{path.stem}_result.json"
        for argv in (["solve", str(problem), "--out", str(out)], ["import", str(path), "--out", str(tmp_path / "a.yaml")]):
            assert main(argv) == 2, (name, argv[0])
            err = capsys.readouterr().err.strip()
            assert err.count("\n") == 0 and words in err and name in err, (name, argv[0], err)
        assert not out.exists() and not (tmp_path / "a.yaml").exists()
