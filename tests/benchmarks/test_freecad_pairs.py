"""benchmarks/freecad_pairs.py and tests/data/freecad_pairs (scripts/make_freecad_pairs.py): the manifest
holds what it says, the summary counts silent misses and false flags right, and one held-out seated
problem solves within ADD-S 0.1 d through the benchmark's own row function."""

from __future__ import annotations

import importlib.util
import json
import sys
from collections import defaultdict
from pathlib import Path

import cv2
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "benchmarks" / "freecad_pairs.py"
DATA = ROOT / "tests" / "data" / "freecad_pairs"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_freecad_pairs", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_freecad_pairs"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def manifest():
    return json.loads((DATA / "manifest.json").read_text())


def test_manifest_files_exist_and_problems_point_at_them(manifest):
    assert (DATA / "README.md").is_file()
    for e in manifest["problems"]:
        path = DATA / e["problem"]
        problem = json.loads(path.read_text())
        assert (DATA / e["truth"]).is_file(), e["id"]
        truth = json.loads((DATA / e["truth"]).read_text())
        assert sorted(truth["poses"]) == sorted(e["moved"]) == sorted(s["adds"] for s in problem["steps"])
        assert [(path.parent / s["sketch"]).resolve() for s in problem["steps"]] == [(DATA / s).resolve() for s in e["sketches"]]
        for part in problem["parts"]:
            mesh = (path.parent / part["mesh"]).resolve()
            assert mesh.is_file() and mesh.suffix == f".{e['parts_format']}", (e["id"], part)
            assert ("pose" in part) == (part["name"] not in e["moved"])
        assert problem["camera"]["image_size"] == [e["size"], e["size"]]
    sketches = {s for e in manifest["problems"] for s in e["sketches"]}
    for s in sketches:
        img = cv2.imread(str(DATA / s), cv2.IMREAD_UNCHANGED)
        assert img is not None and img.shape[0] == img.shape[1] in (224, 448), s
        assert set(np.unique(img)) <= {0, 1, 255}, s  # 1-bit
    assert len(sketches) == len(list(DATA.glob("*/sketches/*.png")))


def test_manifest_splits_classes_and_goal_kinds(manifest):
    pairs = manifest["pairs"]
    assert len(pairs) >= 8
    for split in ("tuned", "held_out"):
        names = manifest["split"][split]
        assert {pairs[n]["class"] for n in names} == {"round", "prismatic"}, split
        assert all(pairs[n]["split"] == split for n in names)
    assert sorted(manifest["split"]["tuned"] + manifest["split"]["held_out"]) == sorted(pairs)
    kinds = defaultdict(set)
    for e in manifest["problems"]:
        assert e["split"] == pairs[e["pair"]]["split"] and e["class"] == pairs[e["pair"]]["class"]
        kinds[(e["pair"], e["stage"], e["size"], e["hidden"], e["parts_format"])].add(e["kind"])
    for pair in pairs:
        for size in (224, 448):
            for hidden in (True, False):
                for fmt in ("stl", "step"):
                    stages = [v for (p, _, s, h, f), v in kinds.items() if (p, s, h, f) == (pair, size, hidden, fmt)]
                    assert stages and all(len(v) >= 6 for v in stages), (pair, size, hidden, fmt)
    assert any(len(e["moved"]) == 2 for e in manifest["problems"])  # the triple's two-step problems


def test_a_stl_and_a_step_problem_load(manifest):
    from sketch2pose.problem import load_problem

    e = next(e for e in manifest["problems"] if e["kind"] == "seated" and e["size"] == 224)
    for fmt in ("stl", "step"):
        p = load_problem(DATA / e["problem"].replace(f"_{e['parts_format']}.json", f"_{fmt}.json"))
        assert [s.adds for s in p.steps] == e["moved"]


def _row(split="held_out", ok01=True, ok002=True, status="ok", undetermined="", seconds=2.0, renders=100, pert="clean"):
    flagged = status != "ok" or bool(undetermined)
    return {
        "split": split,
        "perturbation": pert,
        "method": "refine",
        "kind": "seated",
        "class": "round",
        "success_01": ok01,
        "success_002": ok002,
        "status": status,
        "undetermined": undetermined,
        "flagged": flagged,
        "silent_miss": not ok01 and not flagged,
        "false_flag": ok002 and flagged,
        "seconds": seconds,
        "renders": renders,
    }


def test_summary_counts_silent_misses_and_false_flags(bench):
    rows = [
        _row(),  # right, not flagged
        _row(status="doubtful"),  # right within 0.02 d and flagged: a false flag
        _row(ok002=False, undetermined="depth"),  # within 0.1 d only, flagged: no false flag
        _row(ok01=False, ok002=False),  # a silent miss
        _row(ok01=False, ok002=False, status="failed", seconds=0.0, renders=0),  # a flagged miss
        _row(split="tuned", ok01=False, ok002=False),  # the other split
        _row(pert="salt 1%", seconds=9.0),  # another perturbation
    ]
    s = bench.summarise(rows)
    assert list(s) == ["tuned | clean | refine", "held_out | clean | refine", "held_out | salt 1% | refine"]
    h = s["held_out | clean | refine"]
    assert h["n"] == 5 and h["silent_misses"] == 1 and h["false_flags"] == 1 and h["flagged"] == 3
    assert h["pct_01"] == pytest.approx(60.0) and h["pct_002"] == pytest.approx(40.0)
    assert h["flagged_right_pct"] == pytest.approx(50.0)
    assert h["median_seconds"] == 2.0 and h["max_seconds"] == 2.0 and h["median_renders"] == 100
    assert s["tuned | clean | refine"]["silent_misses"] == 1 and s["held_out | salt 1% | refine"]["max_seconds"] == 9.0
    assert "| held_out | salt 1% | refine | 1 | 100.0 |" in bench.table(s)


def test_perturbations_keep_the_drawing(bench, manifest, tmp_path):
    e = next(e for e in manifest["problems"] if e["size"] == 224 and e["hidden"] and e["kind"] == "seated")
    lines = cv2.imread(str(DATA / e["sketches"][-1]), cv2.IMREAD_GRAYSCALE) < 128
    grown = cv2.dilate(lines.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
    for name in bench.PERTURB:
        path = bench.perturbed_problem(e, DATA, name, 0, tmp_path)
        problem = json.loads(path.read_text())
        out = cv2.imread(problem["steps"][-1]["sketch"], cv2.IMREAD_GRAYSCALE) < 128
        assert out.shape == lines.shape and out.any()
        if name != "salt 1%":
            assert (out & grown).sum() > 0.95 * out.sum(), name  # ink stays on the lines
        assert all(Path(p["mesh"]).is_file() for p in problem["parts"])


def test_one_held_out_seated_problem_solves(bench, manifest):
    e = next(e for e in bench.select(manifest, quick=True) if e["class"] == "round")
    (row,) = bench.solve_entry(e, DATA, "refine")
    assert row["status"] != "refused" and row["success_01"], row
    assert row["split"] == "held_out" and row["silent_miss"] is False
