import json
import subprocess
import sys

import cv2
import numpy as np

from sketch2pose.cli import main
from tests.datasets import FREECAD


def test_render_problem_with_poses_and_overlay(tmp_path):
    problem = FREECAD / "problems" / "goal_02.json"
    truth = FREECAD / "problems" / "goal_02.truth.json"
    rc = main(
        [
            "render",
            str(problem),
            "--poses",
            str(truth),
            "--out",
            str(tmp_path),
            "--overlay",
            str(FREECAD / "sketches" / "goal_02.png"),
        ]
    )
    assert rc == 0
    img = cv2.imread(str(tmp_path / "step_00.png"), cv2.IMREAD_GRAYSCALE)
    assert img.shape == (224, 224) and (img == 0).any()
    ov = cv2.imread(str(tmp_path / "overlay.png"))
    assert ov.shape == (224, 224, 3) and (ov.sum(-1) == 0).sum() > 500  # mostly shared lines
    assert (tmp_path / "step_00_overlay.png").is_file()


def test_render_assembly_manual(tmp_path):
    assert main(["render", "table", "--out", str(tmp_path), "--size", "128"]) == 0
    steps = sorted((tmp_path / "sketches").glob("step_*.png"))
    assert len(steps) == 5
    counts = [(cv2.imread(str(s), cv2.IMREAD_GRAYSCALE) == 0).sum() for s in steps]
    assert all(np.diff(counts) > 0)  # every step adds lines
    assert (tmp_path / "problem.json").is_file() and (tmp_path / "problem.truth.json").is_file()
    # the written manual is itself a valid problem, drawn back identically from its truth
    out2 = tmp_path / "again"
    assert (
        main(["render", str(tmp_path / "problem.json"), "--poses", str(tmp_path / "problem.truth.json"), "--out", str(out2)]) == 0
    )
    a = cv2.imread(str(out2 / "step_03.png"), cv2.IMREAD_GRAYSCALE)
    b = cv2.imread(str(steps[4]), cv2.IMREAD_GRAYSCALE)
    assert (a == b).all()


def test_errors_are_messages_not_tracebacks(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "sketch2pose.cli", "render", "nonexistent_assembly", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert "valid choices" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "sketch2pose.cli",
            "render",
            str(FREECAD / "problems" / "goal_00.json"),
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--poses" in r.stderr


def test_help_answers_without_the_heavy_imports():
    """`sketch2pose --help` and every subcommand's --help import neither numpy, torch nor mujoco
    (those take seconds on a loaded machine); `python -m sketch2pose` is the same command."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from sketch2pose.cli import build_parser\n"
        "p = build_parser()\n"
        "for cmd in ([], ['render'], ['list'], ['train'], ['solve'], ['evaluate'], ['demo']):\n"
        "    try:\n"
        "        p.parse_args([*cmd, '--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "print(sorted(m for m in ('numpy', 'torch', 'mujoco', 'cv2', 'gymnasium') if m in sys.modules))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip().splitlines()[-1] == "[]"
    r = subprocess.run([sys.executable, "-m", "sketch2pose", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "solve" in r.stdout


def test_the_file_system_refusing_a_path_is_one_line_and_a_cut_short_png_leaves_no_file_open(tmp_path, capsys):
    import gc
    import warnings

    from tests.datasets import FREECAD

    assert main(["solve", str(tmp_path / ("a" * 300 + ".json")), "--out", str(tmp_path / "r.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "File name too long" in err and "..." in err
    png = (FREECAD / "sketches" / "goal_00.png").read_bytes()
    (tmp_path / "cut.png").write_bytes(png[: len(png) // 2])
    data = json.loads((FREECAD / "problems" / "goal_00.json").read_text())
    for p in data["parts"]:
        p["mesh"] = str((FREECAD / "problems" / p["mesh"]).resolve())
    data["steps"][0]["sketch"] = str(tmp_path / "cut.png")
    (tmp_path / "cut.json").write_text(json.dumps(data))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["solve", str(tmp_path / "cut.json"), "--out", str(tmp_path / "out" / "r.json")]) == 2
        gc.collect()
    assert not [w for w in caught if issubclass(w.category, ResourceWarning)]
    assert "not a readable image" in capsys.readouterr().err
