"""Run folders: what a run writes and keeps, model selection, and shipping a run's model.

Every file a resume reads is written whole or not at all (`write_atomic`, `save_atomic`: a hidden
temporary name in the same folder, then renamed), so a run killed at any moment continues.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import yaml

from sketch2pose.errors import Sketch2PoseError


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write `data` to `path` whole or not at all (a temporary file beside it, then renamed)."""
    tmp = path.with_name(f".{path.name}.tmp")
    if isinstance(data, bytes):
        tmp.write_bytes(data)
    else:
        tmp.write_text(data)
    os.replace(tmp, path)


def save_atomic(model, path: Path) -> None:
    """`model.save(path)` (an SB3 model) whole or not at all."""
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("wb") as f:
        model.save(f)
    os.replace(tmp, path)


def trim_log(log_file: Path, warm_done: bool, resumed_at: int | None) -> None:
    """Before a resume: drop the evaluations of the steps to be redone from log.jsonl (those of the
    warm start unless it is done, those of the reinforcement learning after the checkpoint at
    `resumed_at` steps, all of them without one, the final evaluation, which a session killed after
    it redoes) and any line cut short by a kill."""
    text = log_file.read_text()
    lines, kept = text.splitlines(), []
    for line in lines:
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut short by a kill
        if not isinstance(rec, dict):
            continue
        if rec.get("phase") == "warm_start":
            if warm_done:
                kept.append(line)
        elif rec.get("phase") == "final":
            continue  # every session that reaches the end evaluates the final model again
        elif resumed_at is not None and isinstance(rec.get("timesteps"), int) and rec["timesteps"] <= resumed_at:
            kept.append(line)
    if len(kept) < len(lines) or not text.endswith("\n"):
        write_atomic(log_file, "".join(f"{line}\n" for line in kept))
    if len(kept) < len(lines):
        print(f"{log_file}: {len(lines) - len(kept)} lines of the steps to be redone left out")


def _score(stats: dict) -> tuple[float, float]:
    """Model selection: success rate first, then the lower median rotation error."""
    return (stats.get("success_rate", 0.0), -stats.get("median_rotation_error_deg", 180.0))


def select_best(run: Path, final: dict) -> None:
    """best_model.zip: the final model or the warm start, whichever evaluated better (RL
    fine-tuning can undo a warm start); best.json says which and why."""
    candidates = {"model.zip": final}
    ws = run / "warm_start.json"
    if ws.is_file() and (run / "warm_start.zip").is_file():
        try:
            candidates["warm_start.zip"] = json.loads(ws.read_text())["eval"]
        except (json.JSONDecodeError, KeyError, TypeError):
            print(f"{ws} does not read: the warm start is left out of the model selection")
    name = max(candidates, key=lambda k: _score(candidates[k]))
    shutil.copy2(run / name, run / ".best_model.zip.tmp")
    os.replace(run / ".best_model.zip.tmp", run / "best_model.zip")
    write_atomic(run / "best.json", json.dumps({"selected": name, "evaluations": candidates}, indent=1))
    print(f"best model: {name} (success {candidates[name].get('success_rate', 0):.2f})")


def write_summary(cfg, run: Path, seconds: float, steps: int, device: str) -> None:
    evals = []
    if (run / "log.jsonl").is_file():
        for line in (run / "log.jsonl").read_text().splitlines():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by a kill
            evals.append(rec)
    try:
        prev = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() else {}
    except json.JSONDecodeError:
        print(f"{run / 'summary.json'} does not read: the earlier sessions are left out of the new one")
        prev = {}
    summary = {
        "name": cfg.name,
        "algo": cfg.algo,
        "timesteps": int(steps),
        "wall_seconds_total": prev.get("wall_seconds_total", 0.0) + seconds,
        "sessions": prev.get("sessions", 0) + 1,
        "devices": [*prev.get("devices", []), f"{device}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}"],
        "evaluations": evals,
    }
    write_atomic(run / "summary.json", json.dumps(summary, indent=1))


RUN_RECORDS = ("config.yaml", "summary.json", "log.jsonl", "warm_start.json", "best.json")
RUN_STATE = ("model.zip", "checkpoints", "warm_start.zip", "warm_start_rounds")  # what --resume continues from
RUN_OUTPUTS = (*RUN_STATE, "best_model.zip", "tb", *RUN_RECORDS)


def prepare_run_folder(run: Path, resume: bool, force: bool) -> None:
    """Check a run folder before training: a folder that holds a run is continued (`resume`) or
    started over (`force`: the run's own files are deleted, nothing else); never both, never silently."""
    run = Path(run)
    if run.exists() and not run.is_dir():
        raise Sketch2PoseError(f"run folder {run} is an existing file; name a folder (--run)")
    if resume and force:
        raise Sketch2PoseError("--resume continues a run and --force starts it over; give one of them")
    held = [n for n in RUN_STATE if (run / n).exists()]
    if not held or resume:
        return
    if not force:
        raise Sketch2PoseError(
            f"run folder {run} already holds a run ({', '.join(held)}); continue it with --resume, or give --force "
            "to start it over (its checkpoints and models are deleted)"
        )
    leftovers = [p.name for p in run.glob(".*.tmp")]  # a write cut short by a kill
    for name in (*RUN_OUTPUTS, *leftovers):
        p = run / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()


def ship_outputs(run: Path, dest: Path, force: bool = False):
    """The files `ship` writes into `dest`, checked (`sketch2pose.outputs`): run this before training
    so a bad --ship is found before the run, not after it."""
    from sketch2pose.outputs import OutputError, Outputs

    if dest.resolve() == run.resolve():
        raise OutputError(f"--ship {dest} is the run folder itself; name the folder the model is shipped to")
    outputs = Outputs("train --ship", [run / "model.zip", run / "best_model.zip"], force=force)
    outputs.folder(dest)
    for name in ("model.zip", *RUN_RECORDS):
        outputs.claim(dest / name)
    return outputs


def ship(run: str | Path, dest: str | Path, force: bool = False) -> Path:
    """Copy a run's best model (as model.zip), config, summary and logs into an assets/models folder.

    A run that started from another run's model (`init_from`) brings that run's records along in
    `dest/init_from/`, so the shipped folder tells the whole training (two stages, their budgets).
    """
    run, dest = Path(run), Path(dest)
    outputs = ship_outputs(run, dest, force)
    dest.mkdir(parents=True, exist_ok=True)
    best = run / "best_model.zip"
    shutil.copy2(best if best.is_file() else run / "model.zip", dest / "model.zip")
    for name in RUN_RECORDS:
        if (run / name).is_file():
            shutil.copy2(run / name, dest / name)
    shutil.rmtree(dest / "init_from", ignore_errors=True)
    init_from = yaml.safe_load((run / "config.yaml").read_text()).get("init_from") if (run / "config.yaml").is_file() else None
    source = Path(init_from).parent if init_from else None
    if source is not None and (source / "config.yaml").is_file() and source.resolve() != dest.resolve():
        (dest / "init_from").mkdir()
        for name in RUN_RECORDS:
            if (source / name).is_file():
                shutil.copy2(source / name, dest / "init_from" / name)
    size = (dest / "model.zip").stat().st_size / 2**20
    if size > 30:
        (dest / "model.zip").unlink()
        raise Sketch2PoseError(f"model is {size:.1f} MB; shipped models must stay under 30 MB")
    outputs.record()
    return dest
