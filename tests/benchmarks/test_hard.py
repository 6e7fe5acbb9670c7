"""benchmarks/hard.py: the hard assemblies and their manuals (8+ parts, random orientations,
tilted views, hovering and hidden parts), and its seeded quick subset solved step-wise. The
solver's accuracy there is reported, not asserted (issue 23's targets are for later work)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from sketch2pose.cad.hard import HARD_DIR, quarter_turn_distance_deg, quarter_turns
from sketch2pose.cad.library import list_assemblies, load_assembly_file

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "hard.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_hard", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_hard"] = mod  # its dataclass looks its module up there
    spec.loader.exec_module(mod)
    return mod


def test_quarter_turn_distance():
    Q = quarter_turns()
    assert len(Q) == 24 and np.allclose([np.linalg.det(q) for q in Q], 1.0)
    eye = np.eye(3)[None]
    assert quarter_turn_distance_deg(Q[5], [np.eye(3)], eye) == pytest.approx(0.0, abs=1e-6)
    c, s = np.cos(np.radians(30)), np.sin(np.radians(30))
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert quarter_turn_distance_deg(Rz, [np.eye(3)], eye) == pytest.approx(30.0, abs=1e-6)
    # Round about z: every turn about z is the same orientation, so it is at a quarter turn.
    round_z = np.array([[[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]] for a in np.radians(range(0, 360, 4))])
    assert quarter_turn_distance_deg(Rz, [np.eye(3)], round_z) == pytest.approx(0.0, abs=1e-6)


def test_hard_assemblies_are_bundled_apart(bench):
    names = bench.hard_assemblies()
    assert len(names) >= 3
    assert not set(names) & set(list_assemblies())  # not among the easy ones (their tests iterate those)
    assert (HARD_DIR / "nist" / "LICENSE.txt").is_file()
    for name in names:
        a = load_assembly_file(HARD_DIR / name / "assembly.yaml")
        assert len(a.parts) >= 8 and a.units == "mm"
        insertion = yaml.safe_load((HARD_DIR / name / "insertion.yaml").read_text())["parts"]
        assert set(insertion) == set(a.steps)
        assert any(v["hover_mm"][1] > 0 for v in insertion.values())
        for p in a.parts:  # meshes in random frames: no part at a quarter turn of its file's axes
            assert a.assembled[p.name][:3, :3].round(6).tolist() != np.eye(3).tolist()


def test_quick_run(bench, tmp_path):
    """The --quick run (one 8-part manual at 128 px, step-wise; about 40 s): one test, so that
    parallel workers do not each run it."""
    report = bench.main(["--quick", "--keep", str(tmp_path / "manuals"), "--out", str(tmp_path / "hard_quick.json")])
    check_manual(report, tmp_path)
    check_step_wise(report, tmp_path)


def check_manual(report: dict, tmp: Path) -> None:
    """The manual is hard: 8+ parts, turned, tilted, hovering and seated parts, no quarter turns, hidden later parts."""
    (m,) = report["manuals"]
    assert m["parts"] >= 8
    assert 15.0 <= m["turn_deg"] <= 40.0 and 5.0 <= m["tilt_deg"] <= 20.0
    view = np.asarray(m["camera"]["view_dir"])
    tilt = np.degrees(np.arccos(view @ np.ones(3) / np.sqrt(3)))
    assert tilt == pytest.approx(m["tilt_deg"], abs=0.01)
    hover = m["hover_mm"]
    assert any(d > 0 for d in hover.values()) and any(d == 0 for d in hover.values())
    # Every part at least 5 deg (up to its symmetry) from a quarter turn of the world's or any other part's frame.
    assert min(m["quarter_turn_deg"].values()) >= 5.0
    # Later parts mostly hidden: most of the line length of the second half of the steps' parts is dashed.
    shares = list(m["hidden_share"].values())
    assert np.mean(shares[len(shares) // 2 :]) >= 0.5, shares
    sketches = sorted((tmp / "manuals").glob("*/sketches/step_*.png"))
    assert len(sketches) == m["parts"]
    for s in sketches:
        assert (cv2.imread(str(s), cv2.IMREAD_GRAYSCALE) < 128).sum() > 50


def check_step_wise(report: dict, tmp: Path) -> None:
    """Every step solved and reported (its accuracy is not asserted)."""
    (m,) = report["manuals"]
    rows = report["rows"]
    assert [r["step"] for r in rows] == list(range(1, m["parts"]))
    assert all(r["mode"] == "step-wise" for r in rows)
    for r in rows:
        assert r["status"] in ("ok", "doubtful", "failed")
        assert r["status"] == "failed" or np.isfinite(r["adds"])
    s = report["summary"]["step-wise | all"]
    assert s["parts"] == m["parts"] - 1 and 0.0 <= s["success_adds_002"] <= s["success_adds"] <= 1.0
    assert json.loads((tmp / "hard_quick.json").read_text())["config"]["size"] == 128


def test_control_leaves_the_stressors_out(bench, tmp_path):
    m = bench.make_manual("bolted_channel", 0, 96, tmp_path, bench.STRESSORS)
    assert m.turn_deg == 0.0 and m.tilt_deg == 0.0 and not any(m.hover_mm.values())
    assert np.allclose(m.camera.view_dir, np.ones(3) / np.sqrt(3))
    assert all(np.allclose(T[:3, :3], np.eye(3)) for T in m.assembly.assembled.values())


@pytest.mark.slow  # the whole-manual solve of one manual (about a minute at 128 px)
def test_whole_manual_solve_reports_every_step(bench, tmp_path):
    report = bench.main(["--quick", "--modes", "whole", "--out", str(tmp_path / "whole.json")])
    rows = report["rows"]
    assert len(rows) == report["manuals"][0]["parts"] - 1 and all(r["mode"] == "whole-manual" for r in rows)


def test_a_part_at_no_quarter_turn_is_found_square_to_the_placed_parts_or_on_the_grid(bench, tmp_path):
    """peg_board's 8 mm hole block (seed 0, 448 px): the quarter turns of the known frames leave it
    139 deg off (ADD-S 0.28 d; the nearest of them 30 deg from it). Its principal axes laid along
    the board's (the default starts) bring it within 0.1 d, as the SO(3) grid's 288 orientations do."""
    from dataclasses import replace

    from sketch2pose.solver.solve import SolverConfig

    m = bench.make_manual("peg_board", 0, 448, tmp_path)
    path = bench.step_problems(m)[0]
    assert json.loads(path.read_text())["steps"][0]["adds"] == "round_hole_8mm"
    (aligned,) = bench.solve_rows(m, "step-wise", [path], SolverConfig())
    (grid,) = bench.solve_rows(m, "step-wise", [path], replace(SolverConfig(), grid=288))
    assert aligned["adds_ok"] and aligned["rotation_deg"] < 20.0
    assert grid["adds_ok"] and grid["rotation_deg"] < 20.0


def test_identical_parts_are_those_of_one_mesh_and_symmetry(bench):
    """Nuts on bolts are interchangeable in the product; the base and the bolts are not nuts."""
    a = load_assembly_file(HARD_DIR / "bolted_channel" / "assembly.yaml")
    assert bench.identical(a, "nut2") == ["nut1", "nut2", "nut3"]
    assert bench.identical(a, "bolt1") == ["bolt1", "bolt2", "bolt3"]
    assert bench.identical(a, "plate") == ["plate"]
