"""benchmarks/render.py: the TechDraw comparison's rasteriser, and its skip without FreeCAD."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "render.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_render", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_rasterise_solid_and_dashed(bench):
    line = [np.array([[10.0, 20.0], [80.0, 20.0]])]
    solid = bench._rasterise(line, (40, 100), 2, None)
    assert solid[:, 10:80].any(axis=0).all() and solid.sum() == pytest.approx(2 * 71, abs=4)
    dashed = bench._rasterise(line, (40, 100), 1, (4.0, 3.0))
    assert 0.45 < dashed.sum() / 71 < 0.7  # on 4 px of every 7
    assert bench._chamfer_px(solid, solid) == 0.0 and bench._chamfer_px(dashed, solid) < 1.0


def test_freecad_absent_is_skipped_with_a_message(bench, monkeypatch, capsys):
    monkeypatch.setattr(bench, "FREECAD_LIBS", ())
    monkeypatch.setitem(sys.modules, "FreeCAD", None)  # import FreeCAD -> ImportError
    assert bench.bench_freecad(2) is None
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and "FreeCAD not installed" in out[0]


@pytest.mark.slow  # needs the optional FreeCAD (apt-get install freecad); run by make test-slow
def test_freecad_comparison_draws_the_sample(bench):
    if bench._import_freecad() is None:
        pytest.skip("FreeCAD not installed")
    fc = bench.bench_freecad(2)
    assert fc["raster_included"] is False and fc["ratio"] > 0 and fc["drawings_per_s"] > 0
    assert fc["edges_per_drawing"]["visible"] > 0 and fc["edges_per_drawing"]["hidden"] > 0
    # Both drawings of goal_00 lie on the shipped TechDraw sketch (mean distance under a pixel).
    assert max(fc["chamfer_px_vs_sample_goal_00"].values()) < 1.0
