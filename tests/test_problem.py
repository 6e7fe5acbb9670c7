import json
import shutil

import cv2
import numpy as np
import pytest

from sketch2pose.errors import CameraError, MeshError, ProblemError, SketchError, UnitsError
from sketch2pose.problem import load_poses, load_problem
from tests.datasets import FREECAD


@pytest.fixture
def problem_dir(tmp_path):
    src = FREECAD
    for sub in ("parts", "sketches", "problems"):
        shutil.copytree(src / sub, tmp_path / sub)
    return tmp_path


def _write(problem_dir, change):
    data = json.loads((problem_dir / "problems" / "goal_00.json").read_text())
    change(data)
    path = problem_dir / "problems" / "edited.json"
    path.write_text(json.dumps(data))
    return path


def test_reads_the_freecad_problems():
    for k in range(5):
        p = load_problem(FREECAD / "problems" / f"goal_{k:02d}.json")
        assert [s.adds for s in p.steps] == ["peg"] and list(p.known) == ["plate"]
        assert p.load_sketch(0).lines.any()
        assert set(load_poses(FREECAD / "problems" / f"goal_{k:02d}.truth.json")) == {"peg"}


@pytest.mark.parametrize(
    ("change", "error", "message"),
    [
        (lambda d: d.pop("units"), ProblemError, "lacks units"),
        (lambda d: d.update(units="cm"), UnitsError, "valid choices"),
        (lambda d: d.pop("steps"), ProblemError, "lacks steps"),
        (
            lambda d: d["steps"].append({"sketch": "../sketches/goal_01.png", "adds": "bolt"}),
            ProblemError,
            "not listed in 'parts'",
        ),
        (lambda d: d["steps"][0].update(sketch="../sketches/nope.png"), SketchError, "not found"),
        (lambda d: d["camera"].update(image_size=[200, 200]), SketchError, "image_size"),
        (lambda d: d["camera"].pop("view_dir"), CameraError, "view_dir"),
        (lambda d: d["parts"][1].update(mesh="../parts/missing.stl"), MeshError, "part 'peg'.*not found"),
        (lambda d: d["parts"][0].pop("pose"), ProblemError, "base part must be placed"),
        (lambda d: d["parts"][1].pop("mesh"), ProblemError, r"parts\[1\] lacks mesh"),
        # types the reader checks (each once failed deeper, or was taken silently)
        (lambda d: d["parts"][1].update(mesh=3), ProblemError, r"parts\[1\].mesh must be a non-empty string"),
        (lambda d: d["steps"][0].update(sketch=["a.png"]), ProblemError, r"steps\[0\].sketch must be"),
        (lambda d: d.update(units=["mm"]), UnitsError, "valid choices"),
        (lambda d: d["camera"].update(image_size=[None, 224]), CameraError, "an integer"),
        (lambda d: d["camera"].update(image_size=[224.5, 224]), CameraError, "an integer"),
        (lambda d: d["camera"].update(units_per_px="0.5"), CameraError, "units_per_px must be a finite number"),
        (lambda d: d["camera"].update(units_per_px=True), CameraError, "units_per_px must be a finite number"),
        (lambda d: d["camera"].update(units_per_px=1e-12), CameraError, "drawn .* px across"),
        (lambda d: d["camera"].update(center_world=[1e308, 0, 0]), CameraError, "center_world.* <= 1e"),
        (lambda d: d["parts"][1].update(symmetry={"kind": "nfold", "axis": "z", "n": 4}), ProblemError, "symmetry.axis"),
        (lambda d: d["parts"][1].update(symmetry={"kind": "nfold", "n": 4.5}), ProblemError, "symmetry.n must be an integer"),
        (lambda d: d.update(unit="mm"), ProblemError, r"unknown keys \['unit'\]"),
        (lambda d: d["parts"][1].update(colour="red"), ProblemError, r"parts\[1\]: unknown keys \['colour'\]"),
        (lambda d: d["camera"].update(fov=30), CameraError, r"unknown keys \['fov'\]"),
        (lambda d: d["steps"].append(dict(d["steps"][0])), ProblemError, "which step 0 already adds"),
        (lambda d: d.update(style={"hidden_lines": "no"}), ProblemError, "style.hidden_lines must be true or false"),
        (lambda d: d.update(style={"lines": 2}), ProblemError, r"style: unknown keys \['lines'\]"),
        # a step adding several parts: each listed, unplaced, once
        (lambda d: d["steps"][0].update(adds=["peg", "bolt"]), ProblemError, r"adds part 'bolt', which is not listed"),
        (lambda d: d["steps"][0].update(adds=["peg", "plate"]), ProblemError, "'plate', which already has a pose"),
        (lambda d: d["steps"][0].update(adds=["peg", "peg"]), ProblemError, "adds part 'peg' twice"),
        (lambda d: d["steps"][0].update(adds=[]), ProblemError, r"adds must be a part name or a non-empty list"),
        (lambda d: d["steps"][0].update(adds=[3]), ProblemError, "adds part 3, which is not listed"),
        (
            lambda d: d["parts"][0].update(pose=[["1", 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
            ProblemError,
            "numbers only",
        ),
        (lambda d: d["parts"][1].update(mesh="x" * 300 + ".stl"), ProblemError, "too long for a file name"),
    ],
)
def test_bad_problem_files(problem_dir, change, error, message):
    with pytest.raises(error, match=message):
        load_problem(_write(problem_dir, change))


def test_a_step_adding_several_parts_is_read_as_one_step_a_part(problem_dir):
    def two(d):
        d["parts"].append({"name": "peg2", "mesh": "../parts/peg.stl"})
        d["steps"][0]["adds"] = ["peg", "peg2"]

    p = load_problem(_write(problem_dir, two))
    assert [(s.adds, s.group, s.pending) for s in p.steps] == [("peg", 0, ("peg2",)), ("peg2", 0, ())]
    assert p.steps[0].sketch == p.steps[1].sketch


def test_not_a_problem_text(problem_dir):
    bad = problem_dir / "problems" / "bad.json"
    bad.write_bytes(b'{"units": "mm\xff"}')
    with pytest.raises(ProblemError, match="not UTF-8"):
        load_problem(bad)
    bad.write_text("[" * 1000 + "]" * 1000)
    with pytest.raises(ProblemError, match="nests too deeply|must hold a mapping"):
        load_problem(bad)
    with pytest.raises(ProblemError, match="cannot be opened|not found"):
        load_problem(problem_dir / ("y" * 300 + ".json"))


def test_not_json(problem_dir):
    bad = problem_dir / "problems" / "bad.json"
    bad.write_text("{units: mm")
    with pytest.raises(ProblemError, match="not valid JSON"):
        load_problem(bad)


def test_yaml_problem(problem_dir):
    import yaml

    data = json.loads((problem_dir / "problems" / "goal_00.json").read_text())
    path = problem_dir / "problems" / "goal_00.yaml"
    path.write_text(yaml.safe_dump(data))
    assert load_problem(path).steps[0].adds == "peg"


def test_wrong_size_sketch_is_reported(problem_dir):
    cv2.imwrite(str(problem_dir / "sketches" / "goal_00.png"), np.full((100, 100), 0, np.uint8))
    with pytest.raises(SketchError):
        load_problem(problem_dir / "problems" / "goal_00.json")


def _page_problem(problem_dir, step: dict, camera_keys=("units_per_px", "center_world", "image_size")):
    """goal_00 without the camera keys named, its one step as given (paths in sketches/)."""

    def change(d):
        for key in camera_keys:
            d["camera"].pop(key)
        d["steps"][0] = {"adds": "peg", **step}

    return _write(problem_dir, change)


def _two_drawings(problem_dir):
    """A PDF of 2 pages (each two drawings side by side at 150 dpi) and the first as a PNG."""
    from PIL import Image

    a = cv2.imread(str(problem_dir / "sketches" / "goal_00.png"), cv2.IMREAD_GRAYSCALE)
    page = np.full((400, 800), 240, np.uint8)
    page[80:304, 40:264] = np.minimum(page[80:304, 40:264], a)
    page[80:304, 500:724] = np.minimum(page[80:304, 500:724], a)
    cv2.imwrite(str(problem_dir / "sketches" / "two.png"), page)
    im = Image.fromarray(page)
    im.save(problem_dir / "sketches" / "two.pdf", "PDF", resolution=150, save_all=True, append_images=[im])


def test_steps_on_pages_with_crops(problem_dir):
    """page, crop and dpi keys; the camera gives only the view: each sketch at its own size."""
    _two_drawings(problem_dir)
    step = {"sketch": "../sketches/two.pdf", "page": 2, "crop": [20, 60, 300, 330], "dpi": 150}
    p = load_problem(_page_problem(problem_dir, step))
    step = p.steps[0]
    assert (step.page, step.crop, step.dpi) == (2, (20, 60, 300, 330), 150.0)
    assert set(p.camera_unknown) == {"units_per_px", "center_world", "image_size"}
    sk = p.load_sketch(0)
    assert sk.size == (280, 270) and sk.box == (20, 60, 300, 330) and sk.scale == 1.0
    assert p.step_camera(sk).image_size == (280, 270)
    # a given image_size: the crop must be that size, read as it is
    sized = {"sketch": "../sketches/two.png", "crop": [0, 0, 224, 224]}
    path = _page_problem(problem_dir, sized, ("units_per_px", "center_world"))
    assert load_problem(path).load_sketch(0).size == (224, 224)
    with pytest.raises(SketchError, match="crop .* is 200x224 px but the camera spec says image_size"):
        load_problem(_page_problem(problem_dir, {"sketch": "../sketches/two.png", "crop": [0, 0, 200, 224]}, ()))


@pytest.mark.parametrize(
    ("step", "message"),
    [
        ({"sketch": "../sketches/two.pdf", "page": 3}, r"steps\[0\]: .*has 2 page\(s\); page 3 is out of range"),
        ({"sketch": "../sketches/two.pdf", "page": 0}, r"steps\[0\].page must be an integer from 1"),
        ({"sketch": "../sketches/two.png", "crop": [0, 0, 900, 100]}, "lies outside the page"),
        ({"sketch": "../sketches/two.png", "crop": [0, 0, 10, 100]}, "at least 16 px a side"),
        ({"sketch": "../sketches/two.png", "crop": "0 0 10 10"}, "must be 4 integers"),
        ({"sketch": "../sketches/two.png", "crop": [0, 0, 10.5, 100]}, "must be 4 integers"),
        ({"sketch": "../sketches/two.png", "crop": [100, 0, 10, 100]}, "x0 < x1 and y0 < y1"),
        ({"sketch": "../sketches/two.png", "dpi": 20}, r"steps\[0\].dpi must be a number from 50 to 1200"),
        ({"sketch": "../sketches/two.pdf", "dpi": 1e5}, "from 50 to 1200"),
        ({"sketch": "../sketches/two.png"}, r"holds 2 drawings \(boxes .*\]\) and one step names it; give each step a 'crop'"),
        ({"sketch": "../sketches/two.png", "frame": 1}, r"unknown keys \['frame'\]"),
    ],
)
def test_bad_page_steps(problem_dir, step, message):
    _two_drawings(problem_dir)
    with pytest.raises((ProblemError, SketchError), match=message) as info:
        load_problem(_page_problem(problem_dir, step))
    assert "\n" not in str(info.value)
