"""Kill and resume: `sketch2pose train` killed with SIGKILL at random moments continues with
`--resume` from what it last saved and ends with the same weights as an uninterrupted run.

A kill comes a random delay after a random number of saves (warm-start rounds, warm_start.zip,
checkpoints), both drawn from a seeded generator (KILL_RESUME_SEED, default 0; set it to try
others). The slow test kills twice: in the warm start, then in the resumed reinforcement learning.
"""

import io
import json
import os
import random
import re
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from sketch2pose.agents.model_zip import read_model_zip
from sketch2pose.training.checkpoints import latest_checkpoint
from sketch2pose.training.config import TrainConfig
from sketch2pose.training.train import train

SEED = int(os.environ.get("KILL_RESUME_SEED", "0"))
TOTAL = 192  # RL steps: rollouts of 32, checkpoints at 64, 128 and the end
CONFIG = {
    "name": "kill_resume",
    "algo": "recurrent_ppo",
    "seed": 3,
    "total_timesteps": TOTAL,
    "n_envs": 1,
    "vec_env": "dummy",
    "env": {"sources": ["procedural"], "procedural_pool": 1, "image_size": 32, "max_steps": 12},
    "policy": {"features_width": 8, "fuse_after": 2, "features_dim": 32, "net_arch": [32], "lstm_hidden_size": 16},
    "hyperparams": {"learning_rate": 1.0e-4, "gamma": 0.975, "batch_size": 32, "n_steps": 32, "n_epochs": 2},
    "warm_start": {"steps_per_round": 48, "rounds": 2, "independent_rounds": 1, "epochs": 2, "batch_size": 32, "chunk": 8},
    "checkpoint_every": 64,
    "eval_every": 96,
    "eval_episodes": 1,
}


def _start(cfg: Path, run: Path, log: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "MUJOCO_GL": "osmesa", "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "sketch2pose", "train", str(cfg), "--run", str(run), *extra]
    with log.open("w") as out:
        return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)


def _on_disk(run: Path) -> dict:
    """What a resume can start from: finished warm-start rounds, warm_start.zip, checkpoints."""
    try:
        rounds = len(json.loads((run / "warm_start_rounds" / "rounds.json").read_text())["history"])
    except FileNotFoundError:  # none yet, or removed as the warm start ended
        rounds = 0
    steps = [int(m[1]) for f in (run / "checkpoints").glob("*") if (m := re.fullmatch(r"model_(\d+)_steps\.zip", f.name))]
    return {
        "started": (run / "config.yaml").is_file(),
        "rounds": rounds,
        "warm": (run / "warm_start.zip").is_file(),
        "checkpoints": sorted(steps),
    }


def _kill_when(proc: subprocess.Popen, run: Path, ready, delay: float) -> dict | None:
    """SIGKILL `proc` `delay` s after `ready(_on_disk(run))`; what was on disk after the kill
    (None: the run ended first)."""
    deadline = time.time() + 300
    while not ready(_on_disk(run)):
        assert proc.poll() is None or proc.returncode == 0, f"the run failed (rc {proc.returncode})"
        if proc.poll() is not None:
            return None
        assert time.time() < deadline, "the run made no progress"
        time.sleep(0.02)
    time.sleep(delay)
    if proc.poll() is not None:
        return None
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    return _on_disk(run)


def _check_resume_point(at_kill: dict, log: str) -> None:
    """The resumed session starts from the last thing saved before the kill: at most one
    checkpoint interval (or one warm-start round) is lost."""
    if at_kill["checkpoints"]:
        found = re.findall(r"resuming from .*model_(\d+)_steps\.zip", log)
        assert found and int(found[0]) == at_kill["checkpoints"][-1], log[-2000:]
    elif at_kill["warm"]:
        assert "warm start found" in log, log[-2000:]
    elif at_kill["rounds"]:
        assert f"warm start: resuming after round {at_kill['rounds']}" in log, log[-2000:]
    else:  # killed before anything was saved: it starts over
        assert "resuming" not in log and "warm start found" not in log, log[-2000:]


def _wait(proc: subprocess.Popen, log: Path) -> str:
    assert proc.wait(timeout=300) == 0, log.read_text()[-3000:]
    return log.read_text()


def _evaluations(run: Path) -> list[str]:
    """log.jsonl without the times (as JSON text: NaN compares equal)."""
    lines = (run / "log.jsonl").read_text().splitlines()
    return [json.dumps({k: v for k, v in json.loads(x).items() if k != "time"}, sort_keys=True) for x in lines]


def _progress(s: dict) -> int:
    """The saves so far, in order: the warm-start rounds, warm_start.zip, the checkpoints."""
    return CONFIG["warm_start"]["rounds"] + 1 + len(s["checkpoints"]) if s["warm"] else s["rounds"]


def _kill_and_resume(tmp_path: Path, kills: list[tuple[int, float]], capsys) -> None:
    """Kill the run at each (saves, delay) of `kills` (`delay` s after `_progress` reaches
    `saves`, counted from the start of the run), resuming it after each; then compare it with an
    uninterrupted run."""
    cfg = tmp_path / "kill_resume.yaml"
    cfg.write_text(yaml.safe_dump(CONFIG, sort_keys=False))
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    reference = run = _start(cfg, whole, tmp_path / "whole.log")
    try:
        at_kill = None
        for i, (saves, delay) in enumerate(kills):
            log = tmp_path / f"killed.{i}.log"
            run = _start(cfg, killed, log, *(["--resume"] if i else []))
            before, at_kill = at_kill, _kill_when(run, killed, lambda s, n=saves: s["started"] and _progress(s) >= n, delay)
            print(f"seed {SEED}: kill {i + 1} after {saves} saves + {delay:.2f} s: {at_kill}")
            if before is not None:
                _check_resume_point(before, log.read_text())
            if at_kill is None:  # it finished first: resuming a finished run must give the same weights
                at_kill = _on_disk(killed)
        # a session killed after it wrote its summary (or one that finished first) counts
        summary = killed / "summary.json"
        sessions_before = json.loads(summary.read_text())["sessions"] if summary.is_file() else 0
        with (killed / "log.jsonl").open("a") as f:
            f.write('{"timesteps": 1')  # an evaluation line cut short by the kill
        log = tmp_path / "killed.resumed.log"
        _check_resume_point(at_kill, _wait(_start(cfg, killed, log, "--resume"), log))
        _wait(reference, tmp_path / "whole.log")
    finally:
        for p in (reference, run):
            if p.poll() is None:
                p.kill()
                p.wait()

    a, b = (read_model_zip(r / "model.zip", optimizer=True) for r in (whole, killed))
    assert a.num_timesteps == b.num_timesteps == TOTAL
    assert a.policy.keys() == b.policy.keys() and all(torch.equal(a.policy[k], b.policy[k]) for k in a.policy)
    assert a.optimizer["state"].keys() == b.optimizer["state"].keys()
    for k, s in a.optimizer["state"].items():
        assert all(torch.equal(s[n], b.optimizer["state"][k][n]) for n in s)
    # the same evaluations, none lost and none repeated
    assert _evaluations(killed) == _evaluations(whole)
    assert json.loads(summary.read_text())["sessions"] == sessions_before + 1
    assert not (killed / "warm_start_rounds").exists()

    # a checkpoint cut short (as by a kill during a save that wrote in place) is skipped
    last = latest_checkpoint(killed / "checkpoints")
    torn = last.with_name("model_1000000_steps.zip")
    torn.write_bytes(last.read_bytes()[: last.stat().st_size // 2])
    assert latest_checkpoint(killed / "checkpoints") == last
    assert "skipping checkpoint" in capsys.readouterr().out


def test_a_run_killed_at_a_random_moment_resumes_to_the_weights_of_an_uninterrupted_run(tmp_path, capsys):
    """One kill in the reinforcement learning: after the first or second checkpoint, plus up to
    1.5 s (the resume replays the environments)."""
    rng = random.Random(SEED)
    _kill_and_resume(tmp_path, [(rng.randint(4, 5), rng.uniform(0.0, 1.5))], capsys)


@pytest.mark.slow  # ~1.5 min on 2 cores: four sessions
def test_a_run_killed_twice_resumes_to_the_weights_of_an_uninterrupted_run(tmp_path, capsys):
    """A kill in the warm start (after 0 or 1 rounds, plus up to 2 s), another in the
    reinforcement learning of the resumed session (after 0, 1 or 2 checkpoints, plus up to 1.5 s)."""
    rng = random.Random(SEED)
    first = (rng.randint(0, 1), rng.uniform(0.0, 2.0))
    _kill_and_resume(tmp_path, [first, (rng.randint(3, 5), rng.uniform(0.0, 1.5))], capsys)


def _rewrite(zip_path: Path, **entries: bytes | None) -> None:
    """Replace (bytes) or drop (None) entries of a zip."""
    with zipfile.ZipFile(zip_path) as zf:
        kept = {n: zf.read(n) for n in zf.namelist()}
    for name, data in entries.items():
        if data is None:
            kept.pop(name)
        else:
            kept[name] = data
    with zipfile.ZipFile(zip_path, "w") as zf:
        for name, data in kept.items():
            zf.writestr(name, data)


def test_a_resume_that_cannot_be_exact_says_so_and_goes_on(tmp_path, capsys):
    policy = {k: v for k, v in CONFIG["policy"].items() if k != "lstm_hidden_size"}
    cfg = TrainConfig(**{**CONFIG, "algo": "ppo", "warm_start": None, "policy": policy})
    train(cfg, run=tmp_path / "r", timesteps=64)
    ckpt = tmp_path / "r" / "checkpoints" / "model_64_steps.zip"
    # the environments replay to other observations (their code changed, say)
    with zipfile.ZipFile(ckpt) as zf, np.load(io.BytesIO(zf.read("resume_state.npz"))) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["last_obs_current"] = 255 - arrays["last_obs_current"]
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    _rewrite(ckpt, **{"resume_state.npz": buf.getvalue()})
    assert read_model_zip(train(cfg, run=tmp_path / "r", resume=True, timesteps=96)).num_timesteps == 96
    assert "do not reach the checkpoint's observations" in capsys.readouterr().out
    # a checkpoint without the training state (an earlier version's)
    ckpt = tmp_path / "r" / "checkpoints" / "model_96_steps.zip"
    _rewrite(ckpt, **{"resume_state.npz": None, "resume_state.json": None})
    assert read_model_zip(train(cfg, run=tmp_path / "r", resume=True, timesteps=128)).num_timesteps == 128
    assert "holds no training state" in capsys.readouterr().out
