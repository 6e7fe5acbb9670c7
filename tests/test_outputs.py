"""Outputs never overwrite inputs or files the command did not write (sketch2pose.outputs)."""

from __future__ import annotations

import shutil

import pytest

from sketch2pose.cli import main
from sketch2pose.outputs import MANIFEST, OutputError, Outputs
from tests.datasets import FREECAD


def test_an_input_is_never_an_output(tmp_path):
    problem = tmp_path / "p.json"
    problem.write_text("{}")
    for force in (False, True):
        with pytest.raises(OutputError, match="input of this run"):
            Outputs("solve", [problem], force=force).claim(problem)


def test_a_foreign_file_needs_force_and_our_own_is_replaced(tmp_path):
    target = tmp_path / "r.json"
    target.write_text("mine, not sketch2pose's")
    with pytest.raises(OutputError, match="--force"):
        Outputs("solve").claim(target)
    out = Outputs("solve", force=True)
    out.claim(target)
    out.record()
    assert (tmp_path / MANIFEST).is_file()
    Outputs("solve").claim(target)  # now a previous output of the same command
    with pytest.raises(OutputError, match="not written by `sketch2pose render`"):
        Outputs("render").claim(target)


def test_folders(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="existing file"):
        Outputs("evaluate").folder(tmp_path / "file")
    with pytest.raises(OutputError, match="existing folder"):
        Outputs("solve").claim(tmp_path)
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("the user's")
    with pytest.raises(OutputError, match="did not write"):
        Outputs("evaluate").folder(busy, empty_or_ours=True)
    fresh = Outputs("evaluate")
    fresh.folder(tmp_path / "new", empty_or_ours=True)
    (tmp_path / "new" / "evaluation.json").write_text("{}")
    fresh.record()
    Outputs("evaluate").folder(tmp_path / "new", empty_or_ours=True)  # a rerun writes there again


def test_solve_refuses_bad_outputs_before_solving(tmp_path, capsys):
    problem = FREECAD / "problems" / "goal_00.json"
    # the problem itself, a folder, and a file of the user's: each refused at once (exit 2)
    local = tmp_path / "problem"
    shutil.copytree(FREECAD, local)
    p = local / "problems" / "goal_00.json"
    before = p.read_bytes()
    assert main(["solve", str(p), "--out", str(p), "--method", "refine"]) == 2
    assert p.read_bytes() == before
    assert main(["solve", str(problem), "--out", str(tmp_path), "--method", "refine"]) == 2
    (tmp_path / "mine.json").write_text("{}")
    assert main(["solve", str(problem), "--out", str(tmp_path / "mine.json"), "--method", "refine"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("sketch2pose: error: ") for line in err)
    assert "input of this run" in err[0] and "existing folder" in err[1] and "--force" in err[2]


def test_render_never_writes_over_a_sketch(tmp_path):
    import json

    local = tmp_path / "problem"
    shutil.copytree(FREECAD, local)
    p = local / "problems" / "goal_00.json"
    data = json.loads(p.read_text())
    for part in data["parts"]:
        part["symmetry"] = "none"  # declared: no detection (seconds a part) in each of the runs below
    p.write_text(json.dumps(data))
    sketches = local / "sketches"
    truth = local / "problems" / "goal_00.truth.json"
    (sketches / "notes.png").write_bytes((sketches / "goal_00.png").read_bytes())
    (sketches / "step_00_overlay.png").write_bytes(b"the user's file")
    assert main(["render", str(p), "--poses", str(truth), "--out", str(sketches)]) == 2  # a file of the user's
    # a problem whose sketch is named as render's first output: refused even with --force
    data = json.loads(p.read_text())
    (sketches / "step_00.png").write_bytes((sketches / "goal_00.png").read_bytes())
    data["steps"][0]["sketch"] = "../sketches/step_00.png"
    q = local / "problems" / "named.json"
    q.write_text(json.dumps(data))
    before = (sketches / "step_00.png").read_bytes()
    assert main(["render", str(q), "--poses", str(truth), "--out", str(sketches), "--force"]) == 2
    assert (sketches / "step_00.png").read_bytes() == before
    assert main(["render", str(p), "--poses", str(truth), "--out", str(sketches / "drawn")]) == 0


def test_training_run_names_and_folders(tmp_path, capsys):
    cfg = tmp_path / "escape.yaml"
    cfg.write_text("name: ../..\nalgo: ppo\n")
    assert main(["train", str(cfg)]) == 2
    assert "not a run name" in capsys.readouterr().err
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    cfg.write_text("name: tiny\nalgo: ppo\n")
    assert main(["train", str(cfg), "--run", str(run)]) == 2
    assert "--resume" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["train", str(cfg), "--timesteps", "-5"])
    assert exc.value.code == 2
