"""The fuzz families by name (`FAMILIES`) and the minimal case of every root cause found so far
(`KNOWN`), for the short profile (tests/fuzz/test_fuzz.py) and the long one (benchmarks/fuzz.py).

Each family mutates one kind of input around a valid one: problem files (tests/fuzz/problems.py),
sketches (images.py), meshes (meshes.py), --poses files (poses.py), training configs and model
files (configs.py), and command lines (argv.py). Every strategy takes `slow`: with `slow=True` (the
long profile) a few cases also run `solve`.
"""

from __future__ import annotations

from collections.abc import Callable

from hypothesis import strategies as st

from tests.fuzz.argv import argv_cases
from tests.fuzz.case import Case, FileSpec, make_case
from tests.fuzz.configs import EVAL_ARGV, config_cases, model_cases
from tests.fuzz.images import png_claiming, sketch_case, sketch_cases
from tests.fuzz.inputs import MODEL_CONFIG, MODEL_ZIP
from tests.fuzz.meshes import TETRA_F, TETRA_V, mesh_case, mesh_cases, ply_ascii, stl_ascii
from tests.fuzz.poses import poses_cases
from tests.fuzz.problems import problem_cases

FAMILIES: dict[str, Callable[..., st.SearchStrategy[Case]]] = {
    "problem": problem_cases,
    "sketch": sketch_cases,
    "mesh": mesh_cases,
    "poses": poses_cases,
    "config": config_cases,
    "model": model_cases,
    "argv": argv_cases,
}


def known_cases() -> dict[str, tuple[Case, ...]]:
    """One minimal case for every root cause the fuzzing found (benchmarks/fuzz.py, results/fuzz.json),
    by family: the short profile runs them first as explicit examples, so a fix stays fixed.
    Fixed ones stay listed; the comment says what they raised when found."""
    model_files: dict[str, FileSpec] = {"m/model.zip": ("copy", MODEL_ZIP), "m/config.yaml": ("copy", MODEL_CONFIG)}
    slanted = [[0.0, 0.0, 0.0], [10.0, 1.0, 2.0], [3.0, 10.0, 5.0]]
    return {
        "sketch": (
            # PIL.Image.DecompressionBombError out of load_sketch (sketch.py, the PIL fallback)
            sketch_case("a 20000x20000 px PNG header (depth 1, colour 0) on a tiny file", ".png",
                        ("bytes", png_claiming(20000, 20000, 1, 0)), True),
            # cv2.error (imread's pixel-count assertion) out of load_sketch
            sketch_case("a 65535x65535 px PNG header (depth 1, colour 0) on a tiny file", ".png",
                        ("bytes", png_claiming(65535, 65535, 1, 0)), True),
        ),
        "mesh": (
            # IndexError in make_part: trimesh.Trimesh(process=True) on faces past the vertices
            mesh_case("PLY: header claims 2 vertices", ".ply", ("bytes", ply_ascii(TETRA_V, TETRA_F, 2)), True),
            mesh_case("PLY: face index out of range", ".ply", ("bytes", ply_ascii(TETRA_V, [(0, 1, 99), *TETRA_F[1:]])), True),
            # ValueError "at least 4 vertices required" from MuJoCo's mesh compiler (drawing/scene.py)
            mesh_case(f"one slanted triangle {slanted}", ".stl", ("bytes", stl_ascii([slanted])), True),
        ),
        "model": (
            # A multi-line message: yaml's error text printed as it was (agents/models.py read_config); main
            # now joins every message onto one line
            make_case("model", "config.yaml not YAML", (*EVAL_ARGV, "--model", "{d}/m/model.zip"),
                      {"m/model.zip": ("bytes", b"xx"), "m/config.yaml": ("bytes", b"algo: [x\n: :")}, True),
            # IsADirectoryError in sha256 (agents/models.py): evaluate hashes the folder it was given
            make_case("model", "--model names the folder (the shipped model and config inside)",
                      (*EVAL_ARGV, "--model", "{d}/m"), model_files, False),
        ),
    }  # fmt: skip


KNOWN = known_cases()
