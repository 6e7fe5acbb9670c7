import json
import os
import signal
import subprocess
import sys
import time

import numpy as np

from sketch2pose.cli import main
from sketch2pose.distributed import Pool
from sketch2pose.solver.batch import ROW, BatchItem, estimated_cost, find_problems, solve_many
from sketch2pose.solver.config import SolverConfig
from tests.datasets import FREECAD


def _copy_problem(k, folder, name=None):
    """The sample's goal k as a problem file in `folder`, its paths made absolute."""
    data = json.loads((FREECAD / "problems" / f"goal_{k:02d}.json").read_text())
    for p in data["parts"]:
        p["mesh"] = str((FREECAD / "problems" / p["mesh"]).resolve())
    data["steps"][0]["sketch"] = str((FREECAD / "problems" / data["steps"][0]["sketch"]).resolve())
    name = name or f"goal_{k:02d}"
    (folder / f"{name}.json").write_text(json.dumps(data))
    (folder / f"{name}.truth.json").write_text((FREECAD / "problems" / f"goal_{k:02d}.truth.json").read_text())
    return data


def test_a_folder_yields_its_problems_with_their_truth_files(tmp_path):
    items = find_problems(FREECAD / "problems", tmp_path / "out")
    assert [i.problem.name for i in items] == [f"goal_{k:02d}.json" for k in range(5)]
    assert all(i.truth is not None and i.truth.name == i.problem.name.replace(".json", ".truth.json") for i in items)
    assert [i.out for i in items] == [tmp_path / "out" / f"goal_{k:02d}" for k in range(5)]
    # A sketch's metadata JSON is no problem file; a glob works like a folder.
    assert [i.problem.name for i in find_problems(str(FREECAD / "*" / "goal_0[12].json"), tmp_path)] == [
        "goal_01.json",
        "goal_02.json",
    ]


def test_the_estimated_cost_is_steps_times_parts(tmp_path):
    from sketch2pose.cad.library import load_assembly
    from sketch2pose.drawing.manual import write_manual

    one = BatchItem(FREECAD / "problems" / "goal_00.json", None, tmp_path)
    write_manual(load_assembly("gearbox"), tmp_path / "gearbox")
    (manual,) = [i for i in find_problems(tmp_path / "gearbox", tmp_path / "out")]
    data = json.loads(manual.problem.read_text())
    assert estimated_cost(one) == 2.0  # one step, two parts
    assert estimated_cost(manual) == len(data["steps"]) * len(data["parts"]) > 2.0
    assert estimated_cost(BatchItem(tmp_path / "missing.json", None, tmp_path)) == 0.0


def test_a_failing_problem_is_reported_and_a_rerun_skips_what_is_done(tmp_path):
    src = tmp_path / "manuals"
    src.mkdir()
    _copy_problem(0, src)
    bad = _copy_problem(1, src, "broken")
    bad["parts"][0]["mesh"] = str(tmp_path / "missing.stl")
    (src / "broken.json").write_text(json.dumps(bad))
    out = tmp_path / "out"
    rows, info = solve_many(str(src), out, SolverConfig(), Pool(), progress=False)
    by_name = {os.path.basename(r["problem"]): r for r in rows}
    assert by_name["goal_00.json"]["status"] == "ok" and by_name["goal_00.json"]["errors"][0]["adds_ok"]
    assert by_name["broken.json"]["status"] == "error" and "mesh file not found" in by_name["broken.json"]["reason"]
    assert info["solved_now"] == 2 and (out / "summary.md").is_file() and (out / "goal_00" / "result.json").is_file()
    done = (out / "goal_00" / ROW).stat().st_mtime_ns
    rows, info = solve_many(str(src), out, SolverConfig(), Pool(), progress=False)
    assert info["skipped"] == 1 and info["solved_now"] == 1  # the broken one is tried again
    assert (out / "goal_00" / ROW).stat().st_mtime_ns == done


def test_ray_workers_give_the_serial_results(tmp_path, ray_cluster, monkeypatch):
    from sketch2pose.solver import batch

    monkeypatch.setattr(batch, "RAY_WORTH_S", 0.0)  # two small problems: on Ray only when told to
    pattern = str(FREECAD / "problems" / "goal_0[34].json")
    serial, _ = solve_many(pattern, tmp_path / "serial", SolverConfig(), Pool(), progress=False)
    assert main(["solve", pattern, "--out", str(tmp_path / "ray"), "--workers", "2"]) == 0
    for name in ("goal_03", "goal_04"):
        a = json.loads((tmp_path / "serial" / name / "result.json").read_text())
        b = json.loads((tmp_path / "ray" / name / "result.json").read_text())
        for part in a["parts"]:
            np.testing.assert_array_equal(a["parts"][part]["pose"], b["parts"][part]["pose"])
    assert [r["status"] for r in serial] == ["ok", "ok"]


def test_a_small_batch_runs_in_one_process_not_on_ray(tmp_path, capsys):
    pattern = str(FREECAD / "problems" / "goal_0[34].json")
    assert main(["solve", pattern, "--out", str(tmp_path / "out"), "--workers", "2"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["run"]["workers"] == 1 and "one process, no Ray" in summary["run"]["in_process"]
    assert all(f"pid {os.getpid()}" in r["worker"] for r in summary["problems"])  # solved here
    assert "one process, no Ray" in capsys.readouterr().out


def test_a_killed_batch_resumes_losing_only_the_problem_in_flight(tmp_path):
    src = tmp_path / "manuals"
    src.mkdir()
    for k in range(3):
        _copy_problem(k, src)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "sketch2pose", "solve", str(src), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    while not (out / "goal_00" / ROW).is_file() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    first = (out / "goal_00" / ROW).stat().st_mtime_ns
    assert not (out / "summary.md").is_file()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "skipped (done before) " in r.stdout and "3 problems: 3 ok" in r.stdout
    assert (out / "goal_00" / ROW).stat().st_mtime_ns == first
