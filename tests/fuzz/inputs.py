"""The valid inputs that the fuzz families mutate: the FreeCAD sample problem folder (its meshes,
sketch and truth poses), the shipped model and assembly, and the two commands a problem goes to.

The sample is tests/data/freecad_sample's goal_01: the plate placed and the peg added in one step.
The copy here declares "symmetry": "none" on both parts, since detecting a symmetry costs 2 s a
part, and points at files laid out as `sample_files` writes them. Every problem case renders (which
reads a problem as `solve` does, in about a second); only the long profile now and then solves.
"""

from __future__ import annotations

import json
from functools import cache

from tests.fuzz.case import ROOT, FileSpec
from tests.fuzz.documents import encode

SAMPLE = "tests/data/freecad_sample"
MODEL_ZIP = "assets/models/ppo_lstm/model.zip"
MODEL_CONFIG = "assets/models/ppo_lstm/config.yaml"
ASSEMBLY = "assets/parts/plate_peg"


@cache
def _base_problem_text() -> str:
    # Kept as text: each case parses its own copy, free to edit in place.
    doc = json.loads((ROOT / SAMPLE / "problems" / "goal_01.json").read_text())
    for part in doc["parts"]:
        part["mesh"] = f"../parts/{part['name']}.stl"
        part["symmetry"] = "none"
    doc["steps"][0]["sketch"] = "../sketches/s.png"
    return json.dumps(doc)


def base_problem() -> dict:
    """goal_01 of the FreeCAD sample: plate (placed) and peg (one step), symmetries declared."""
    return json.loads(_base_problem_text())


def sample_files(problem: bytes | None = None, name: str = "problems/p.json") -> dict[str, FileSpec]:
    """The sample's meshes, sketch and truth, and the problem (the base one unless given)."""
    return {
        "parts/plate.stl": ("copy", f"{SAMPLE}/parts/plate.stl"),
        "parts/peg.stl": ("copy", f"{SAMPLE}/parts/peg.stl"),
        "sketches/s.png": ("copy", f"{SAMPLE}/sketches/goal_01.png"),
        "problems/truth.json": ("copy", f"{SAMPLE}/problems/goal_01.truth.json"),
        name: ("bytes", problem if problem is not None else encode(base_problem())),
    }


def render_argv(problem: str = "{d}/problems/p.json", poses: str | None = "{d}/problems/truth.json") -> tuple[str, ...]:
    """`render` of a problem (with truth poses unless `poses` is None) into {d}/out."""
    return ("render", problem, *(("--poses", poses) if poses else ()), "--out", "{d}/out")


def solve_argv(problem: str = "{d}/problems/p.json") -> tuple[str, ...]:
    """`solve` of a problem by refinement alone (no agent), the answer in {d}/out/r.json."""
    return ("solve", problem, "--out", "{d}/out/r.json", "--method", "refine")
