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
