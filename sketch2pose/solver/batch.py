"""Solving many problems: one task per problem on a `sketch2pose.distributed.Pool`.

Each problem's outputs go to OUT/<its path below the common folder, without suffix>/:
attempts.log (a line per start of its task), result.json and its overlays, then row.json,
written last and atomically: a problem whose
row.json exists is done, and a rerun skips it (a run killed at any moment loses at most the
problems in flight). A problem that fails (bad input, a failed step, a crash) gets a row with
its reason; the others go on; a rerun tries bad input and crashes again (the input may have
been fixed), not a solve that ran and failed a step. The summary (summary.json, summary.md) lists every problem.
"""

from __future__ import annotations

import glob
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

from sketch2pose.distributed import Pool, TaskFailure
from sketch2pose.errors import ProblemError, Sketch2PoseError
from sketch2pose.progress import Bar
from sketch2pose.solver.config import SolverConfig

PROBLEM_SUFFIXES = (".json", ".yaml", ".yml")
ROW, RESULT, ATTEMPTS = "row.json", "result.json", "attempts.log"
WARM_MODULES = ("sketch2pose.solver.solve", "sketch2pose.solver.batch")  # what a worker imports to solve


@dataclass(frozen=True)
class BatchItem:
    """One problem of a batch: its file, its truth file (or None) and its output folder."""

    problem: Path
    truth: Path | None
    out: Path


def _is_problem(path: Path) -> bool:
    """A problem file has `parts` and `steps` (a folder may also hold truth, sketch and result files)."""
    if path.name.endswith(".truth.json") or path.suffix.lower() not in PROBLEM_SUFFIXES or not path.is_file():
        return False
    try:
        if path.stat().st_size > 16 * 2**20:
            return False
        import yaml

        text = path.read_text(encoding="utf-8")
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (OSError, ValueError, UnicodeDecodeError, yaml.YAMLError):
        return False
    return isinstance(data, dict) and "parts" in data and "steps" in data


def find_problems(target: str | Path, out: Path) -> list[BatchItem]:
    """The problems of a folder (its problem files, not its subfolders) or a glob pattern, sorted,
    each with its output folder under `out` and its truth file NAME.truth.json when present."""
    target = str(target)
    if Path(target).is_dir():
        found = sorted(p for p in Path(target).iterdir() if _is_problem(p))
    else:
        found = sorted(Path(p) for p in glob.glob(target, recursive=True) if _is_problem(Path(p)))
    out_r = out.resolve()
    found = [p for p in found if out_r not in p.resolve().parents]  # never our own outputs
    if not found:
        raise ProblemError(f"no problem files (JSON/YAML with 'parts' and 'steps') in {target}; name a folder or a glob")
    root = Path(os.path.commonpath([str(p.resolve().parent) for p in found]))
    items = []
    for p in found:
        rel = p.resolve().relative_to(root).with_suffix("")
        truth = p.with_name(p.name.rsplit(".", 1)[0] + ".truth.json")
        items.append(BatchItem(p, truth if truth.is_file() else None, out / rel))
    return items


def _errors(problem, result, truth_path: Path) -> list[dict]:
    import numpy as np

    from sketch2pose.geometry.poses import pose_errors
    from sketch2pose.problem import load_poses
    from sketch2pose.solver.instances import match_truth

    truth = load_poses(truth_path)
    match = match_truth(problem, result.poses, truth)  # identical parts of one step: the best assignment
    truth = {n: truth[match[n]] for n in result.poses if match[n] in truth}
    rows = []
    for name, T in result.poses.items():
        if name in truth:
            part = problem.part(name)
            cam = result.camera or problem.camera
            e = pose_errors(
                T, truth[name], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh, view_dir=np.asarray(cam.view_dir)
            )
            rows.append({"part": name, "rotation_deg": e.rotation_deg, "adds": e.adds, "adds_ok": e.within()})
    return rows


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


# A local batch runs on Ray only when it holds more solving than this (steps x parts, about
# SECONDS_PER_PART_STEP each): below, Ray's start-up costs more than its second worker saves.
RAY_WORTH_S = 30.0
SECONDS_PER_PART_STEP = 1.0


def solve_task(problem: str, truth: str | None, out: str, cfg: SolverConfig, cad: bool = True) -> dict:
    """Solve one problem into `out` (a worker's task): result.json, overlays, report.html and,
    with `cad`, assembly.step and assembly.glb; returns its summary row (also row.json)."""
    from sketch2pose.export import export_files, write_exports
    from sketch2pose.outputs import Outputs
    from sketch2pose.problem import load_problem
    from sketch2pose.solver.solve import solve, write_result

    t0 = time.perf_counter()
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    with (out_dir / ATTEMPTS).open("a") as f:  # one line per start: a task Ray reran shows two
        f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {_worker()}\n")
    row: dict = {"problem": problem, "out": out, "status": "error", "reason": None, "parts": 0, "steps": 0}
    row.update(seconds=0.0, drawings=0, errors=[])
    try:
        p = load_problem(problem)
        row["steps"] = len(p.steps) + sum(len(g.steps) for g in p.subassemblies)
        inputs = [problem, truth, *(q.source for q in p.parts), *(s.sketch for s in p.steps)]
        outputs = Outputs("solve", inputs, force=True)  # the batch owns the folder; inputs stay untouched
        outputs.folder(out_dir)
        result_path = outputs.claim(out_dir / RESULT)
        for k in range(len(p.steps)):
            outputs.claim(out_dir / f"result_overlay_step_{k:02d}.png")
        for g in p.subassemblies:
            for k in range(len(g.steps)):
                outputs.claim(out_dir / f"result_overlay_{g.name}_step_{k:02d}.png")
        for path in export_files(result_path, cad):
            outputs.claim(path)
        result = solve(p, cfg, progress=False)
        images: list[dict] = []
        write_result(result, p, result_path, images=images)
        write_exports(p, result, result_path, images, cad=cad)
        solved = [s for s in result.steps if s.pose is not None]
        row.update(parts=len(solved), drawings=sum(s.renders for s in result.steps))
        failed = next((s for s in result.steps if s.status == "failed"), None)
        doubtful = [s for s in result.steps if s.status == "doubtful"]
        row["status"] = "failed" if len(solved) < row["steps"] else "doubtful" if doubtful else "ok"
        if failed is not None:
            row["reason"] = f"step {failed.index} ({failed.part}): {failed.error}"
        elif doubtful:
            row["reason"] = f"step {doubtful[0].index} ({doubtful[0].part}) doubtful: {doubtful[0].evidence.why}"
        if truth:
            row["errors"] = _errors(p, result, Path(truth))
    except Sketch2PoseError as exc:
        row["reason"] = " ".join(str(exc).split())
    except Exception as exc:  # a bug must not stop the batch: report it with the problem
        row.update(status="crashed", reason=f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}")
    row["seconds"] = time.perf_counter() - t0
    row["worker"] = _worker()
    row["attempts"] = len((out_dir / ATTEMPTS).read_text().splitlines())
    _write_atomic(out_dir / ROW, json.dumps(row, indent=1, default=float))
    return row


def _worker() -> str:
    """Where this task ran: "HOST pid N", and the Ray node's id inside a Ray worker."""
    import socket
    import sys

    where = f"{socket.gethostname()} pid {os.getpid()}"
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        where += f" node {ray.get_runtime_context().get_node_id()[:12]}"
    return where


def estimated_cost(item: BatchItem) -> float:
    """A problem's relative cost: steps x parts (a step's solve grows with the parts already placed)."""
    try:
        import yaml

        text = item.problem.read_text(encoding="utf-8")
        data = json.loads(text) if item.problem.suffix.lower() == ".json" else yaml.safe_load(text)
        return float(len(data["steps"]) * max(1, len(data["parts"])))
    except (OSError, ValueError, TypeError, KeyError, yaml.YAMLError):
        return 0.0


def done_row(item: BatchItem) -> dict | None:
    """The row of a problem solved by an earlier run (None: not done, or its row is unreadable)."""
    try:
        row = json.loads((item.out / ROW).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(row, dict) or row.get("problem") != str(item.problem):
        return None
    # A solve that ran is done (a failed step is a result too); bad input or a crash is tried again.
    return row if row.get("status") in ("ok", "doubtful", "failed") else None


def solve_batch(
    items: list[BatchItem], cfg: SolverConfig, pool: Pool, progress: bool = True, cad: bool = True
) -> tuple[list[dict], dict]:
    """Solve every item not done yet on `pool`; returns (rows in item order, run info)."""
    rows: dict[int, dict] = {}
    todo = []
    for i, item in enumerate(items):
        row = done_row(item)
        if row is not None:
            rows[i] = {**row, "skipped": True}
        else:
            todo.append(i)
    if pool.uses_ray:
        # Longest first: a long problem started last would leave the other workers idle at the end.
        todo.sort(key=lambda i: -estimated_cost(items[i]))
    t0 = time.perf_counter()
    with pool, Bar(total=len(items), initial=len(items) - len(todo), desc="solve", unit="problem", enabled=progress) as bar:
        args = [(str(items[i].problem), items[i].truth and str(items[i].truth), str(items[i].out), cfg, cad) for i in todo]
        for j, result in pool.run(solve_task, args):
            i = todo[j]
            if isinstance(result, TaskFailure):
                result = {
                    "problem": str(items[i].problem),
                    "out": str(items[i].out),
                    "status": "crashed",
                    "reason": result.reason,
                }
                result.update(parts=0, steps=0, seconds=0.0, drawings=0, errors=[])
            rows[i] = result
            bar.update(1)
            bar.note(f"{Path(items[i].problem).name}: {result['status']}")
    info = {"problems": len(items), "solved_now": len(todo), "skipped": len(items) - len(todo)}
    info.update(wall_s=time.perf_counter() - t0, startup_s=pool.startup_s, shutdown_s=pool.shutdown_s)
    info.update(workers=pool.workers, address=pool.address)
    return [rows[i] for i in range(len(items))], info


def summary_markdown(rows: list[dict], info: dict) -> str:
    """The summary table: per problem status, parts solved, seconds, drawings and, with truth, the errors."""
    lines = [
        f"{info['problems']} problems: {sum(r['status'] == 'ok' for r in rows)} ok; solved now {info['solved_now']}, "
        f"skipped (done before) {info['skipped']}; {info['wall_s']:.1f} s wall ({info['workers']} workers"
        + (f"; {info['in_process']}" if info.get("in_process") else "")
        + (f" on {info['address']}" if info["address"] else "")
        + f", Ray start-up {info['startup_s']:.1f} s, shut-down {info.get('shutdown_s', 0.0):.1f} s)",
        "",
        "| problem | status | parts | seconds | drawings | max rotation error [deg] | ADD-S < 0.1 d | reason |",
        "|---|---|---|---|---|---|---|---|",
    ]  # fmt: skip
    for r in rows:
        errs = r.get("errors") or []
        rot = f"{max(e['rotation_deg'] for e in errs):.2f}" if errs else ""
        ok = f"{sum(e['adds_ok'] for e in errs)}/{len(errs)}" if errs else ""
        reason = (r.get("reason") or "").replace("|", "/")[:120]
        lines.append(
            f"| {Path(r['problem']).name} | {r['status']} | {r['parts']}/{r['steps']} | {r['seconds']:.1f} | {r['drawings']} "
            f"| {rot} | {ok} | {reason} |"
        )
    return "\n".join(lines) + "\n"


def solve_many(
    target: str, out: Path, cfg: SolverConfig, pool: Pool, *, force: bool = False, progress: bool = True, cad: bool = True
):
    """`sketch2pose solve DIR_OR_GLOB --out OUT`: find the problems, check OUT (new, empty, or
    written by an earlier batch: then the problems done there are skipped), solve the rest,
    write OUT/summary.json and OUT/summary.md; returns (rows, info)."""
    from sketch2pose.outputs import Outputs

    out = Path(out)
    items = find_problems(target, out)
    outputs = Outputs("solve", [i.problem for i in items] + [i.truth for i in items], force=force)
    outputs.folder(out, empty_or_ours=True)
    for item in items:
        item.out.mkdir(parents=True, exist_ok=True)
    summary_json, summary_md = outputs.claim(out / "summary.json"), outputs.claim(out / "summary.md")
    outputs.record()  # the problem folders are this command's from now on: a killed run resumes here
    todo = [i for i in items if done_row(i) is None]
    estimate = SECONDS_PER_PART_STEP * sum(estimated_cost(i) for i in todo)
    local = pool.uses_ray and pool.address is None and estimate < RAY_WORTH_S
    if local:
        # Ray's start-up (~6 s here) would cost more than the second worker saves.
        pool = Pool(1)
    rows, info = solve_batch(items, cfg, pool, progress, cad)
    info["in_process"] = f"about {estimate:.0f} s of solving, under {RAY_WORTH_S:.0f} s: one process, no Ray" if local else ""
    _write_atomic(summary_json, json.dumps({"run": info, "problems": rows}, indent=1, default=float))
    _write_atomic(summary_md, summary_markdown(rows, info))
    outputs.record()
    return rows, info
