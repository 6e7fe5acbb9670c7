"""benchmarks/assembly_trials.py: the trials written, resumed and summarised, wherever --out lies."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "assembly_trials.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_assembly_trials", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_assembly_trials"] = mod  # the process pool pickles `one` by its module
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow  # one plate_peg trial in a worker process (about 10 s)
def test_a_summary_outside_the_repository(bench, tmp_path):
    # --out outside the checkout once ended in a ValueError after the first trial file was written.
    out = tmp_path / "trials.json"
    argv = ["--assemblies", "plate_peg", "--settings", "offset_3", "--trials", "1", "--jobs", "1", "--out", str(out), "-q"]
    assert bench.main(argv) == 0
    (row,) = json.loads(out.read_text())["rows"]
    assert row["file"] == str((tmp_path / "assembly_trials" / "plate_peg_offset_3.json").resolve())
    assert row["assembled"] == 0 and row["attempted"] == 1  # a target 3 mm off fails
    trial = tmp_path / "assembly_trials" / "plate_peg_offset_3.json"
    written = trial.stat().st_mtime_ns
    assert bench.main(argv) == 0  # resumed: the trial is not run again
    assert trial.stat().st_mtime_ns == written
    out.unlink()
    summary = ["--assemblies", "plate_peg", "--settings", "offset_3", "--trials", "5", "--summary-only", "--out", str(out), "-q"]
    assert bench.main(summary) == 0  # runs nothing, though 5 trials are asked for
    assert json.loads(out.read_text())["rows"][0]["trials"] == 1 and trial.stat().st_mtime_ns == written


def test_bad_arguments_are_one_line_errors(bench, capsys):
    with pytest.raises(SystemExit) as e:
        bench.main(["--assemblies", "tabel", "--out", "unused.json"])
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert e.value.code == 2 and "tabel" in err and "table" in err  # the valid choices listed
    with pytest.raises(SystemExit) as e:
        bench.main(["--trials", "0"])
    assert e.value.code == 2 and "--trials and --jobs must be >= 1" in capsys.readouterr().err
