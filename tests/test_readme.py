"""The README's commands and code blocks run as written: every `sketch2pose` command parses with
the real command line and names files and configs that exist, the make targets exist, the problem
file it shows loads, and the cheap commands run."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sketch2pose.cli import build_parser
from sketch2pose.training.config import bundled_config
from tests.datasets import FREECAD

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def commands() -> list[list[str]]:
    """The shell commands of the README's bash blocks, continuation lines joined, comments cut."""
    out = []
    for block in blocks("bash"):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("#")[0].strip()
            if line:
                out.append(shlex.split(line))
    return out


def sketch2pose_commands() -> list[list[str]]:
    return [c[1:] for c in commands() if Path(c[0]).name == "sketch2pose"]


def test_the_readme_has_the_two_commands_and_is_a_guide():
    assert ["make", "demo"] in commands() and ["make", "test"] in commands()
    assert 200 <= len(README.splitlines()) <= 300


@pytest.mark.parametrize("argv", sketch2pose_commands(), ids=lambda a: " ".join(a[:2]))
def test_every_sketch2pose_command_parses_and_names_what_exists(argv):
    args = build_parser().parse_args(argv)
    for name in ("problem", "truth", "fine", "model"):
        value = getattr(args, name, None)
        if value:
            assert (ROOT / value).is_file(), f"{name}: {value}"
    if args.command == "train":
        bundled_config(args.config)
        if args.ship:
            assert (ROOT / args.ship / "model.zip").is_file(), args.ship


def test_make_targets_and_scripts_exist():
    makefile = (ROOT / "Makefile").read_text()
    for c in commands():
        if c[0] == "make":
            assert re.search(rf"^{c[1]}:", makefile, flags=re.M), c
        if c[0] == "bash":
            assert (ROOT / c[1]).is_file(), c


def test_paths_the_readme_names_exist():
    for path in re.findall(r"`((?:assets|results|docs|tests|scripts|benchmarks|sketch2pose|robot_sim)/[\w./{},-]*)`", README):
        if re.search(r"-v\d+$", path):  # a gymnasium id, not a file
            continue
        for p in re.sub(r"\{([^}]*)\}", lambda m: m.group(1).split(",")[0], path).split():
            assert (ROOT / p.rstrip("/")).exists() or "NN" in p or "kK" in p, path
    for image in re.findall(r"\]\((docs/images/[^)]+)\)", README):
        assert (ROOT / image).is_file(), image


def test_the_problem_file_it_shows_loads(tmp_path):
    from sketch2pose.problem import load_problem

    (example,) = [b for b in blocks("json") if '"steps"' in b]
    (tmp_path / "problem.json").write_text(example)
    shutil.copy(FREECAD / "parts" / "plate.stl", tmp_path / "plate.stl")
    shutil.copy(FREECAD / "parts" / "peg.stl", tmp_path / "peg.stl")
    shutil.copy(FREECAD / "sketches" / "goal_00.png", tmp_path / "step_1.png")
    problem = load_problem(tmp_path / "problem.json")
    assert [s.adds for s in problem.steps] == ["peg"] and set(problem.known) == {"plate"}
    assert set(problem.camera_unknown) == {"units_per_px", "center_world"}  # fitted at solve time
    json.loads(example)


def test_list_runs():
    r = subprocess.run([sys.executable, "-m", "sketch2pose", "list"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and "table" in r.stdout
