"""Fuzzing the command line, the long profile: does bad input always end in one line
`sketch2pose: error: ...` and exit status 2 (or succeed), never in a traceback or a hang?

Cases come from the hypothesis strategies of tests/fuzz/ (FAMILIES in tests/fuzz/families.py; the
short profile, tests/fuzz/test_fuzz.py, stops at the first failure of each family; this one runs
them all and groups what went wrong), spread over the input families by WEIGHTS, deduplicated, plus
the minimal case of each root cause found so far (KNOWN), shuffled, and run in worker processes that each call
`sketch2pose.cli.main` in-process (one import of torch and mujoco per worker, not per case). Each
case has a SIGALRM watchdog inside its worker (--timeout); a worker stuck in C code past that is
killed by this process and the case counted as a hang, a worker that dies as a crash. Workers are
replaced every RECYCLE cases, so that leaks (GL contexts, memory) of one case do not pile up.

Prints a table by input family (cases, ok, clean error, traceback, hang, crash; accepted: bad input
that succeeded; slow: over SLOW_S) and the root causes, and writes results/fuzz.json: the counts,
every traceback grouped by root cause (exception type + innermost sketch2pose frame) with a
sample message, command and description of the input, and the bad inputs that were accepted.

Run: python benchmarks/fuzz.py [--cases 2000] [--seed 0] [--workers 2] [--timeout 60]
     [--families problem,sketch,...] [--out results/fuzz.json]
(2000 cases take about 15-25 min on 2 cores.)
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import random
import shutil
import sys
import tempfile
import time
from collections import Counter, defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from sketch2pose import progress
from sketch2pose.progress import Bar

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
os.environ.setdefault("MUJOCO_GL", "osmesa")
# One thread each for torch and llvmpipe, as in tests/conftest.py: the workers share the cores.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("LP_NUM_THREADS", "1")

# Share of the cases per family. The cheap families (a render or a parse: ~0.1 s) get most; config
# and model cases load torch models (~1 s when a bad input gets that far) and get fewer.
WEIGHTS = {"problem": 0.28, "sketch": 0.14, "mesh": 0.14, "poses": 0.12, "config": 0.09, "model": 0.06, "argv": 0.17}
RECYCLE = 150  # cases per worker process before it is replaced
KILL_GRACE_S = 30.0  # past the in-worker watchdog, before the worker is killed
COLUMNS = ("cases", "ok", "clean", "traceback", "hang", "crash", "accepted", "slow")


def generate(family: str, n: int, seed: int) -> list:
    """n distinct cases of `family` drawn by hypothesis under `seed` (slow commands allowed)."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hseed

    from tests.fuzz.families import FAMILIES

    seen: set = set()
    out: list = []

    @hseed(seed)
    @settings(
        max_examples=3 * n,
        database=None,
        phases=[Phase.generate],
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(FAMILIES[family](slow=True))
    def collect(case: Any) -> None:
        key = (case.argv, case.files)
        if len(out) < n and key not in seen:
            seen.add(key)
            out.append(case)

    collect()
    return out


def _worker(conn: Connection) -> None:
    """Run cases sent over `conn` until None; stdout/stderr of C libraries (libpng, Mesa) silenced."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    from tests.fuzz.case import Outcome, outcome_dict, run

    while True:
        msg = conn.recv()
        if msg is None:
            return
        i, case, timeout = msg
        try:
            out = run(case, timeout)
        except Exception as exc:  # the harness itself failed (writing the case's files): say so, keep going
            out = Outcome("traceback", None, 0.0, f"harness:{type(exc).__name__}", str(exc)[:300])
        conn.send((i, outcome_dict(case, out)))


@dataclass
class Slot:
    proc: Any
    conn: Connection
    job: tuple[int, float] | None = None  # (case index, start time)
    done: int = 0


def _start(ctx: Any) -> Slot:
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_worker, args=(child,), daemon=True)
    proc.start()
    child.close()
    return Slot(proc, parent)


def _stop(slot: Slot, kill: bool = False) -> None:
    if kill:
        slot.proc.kill()
    else:
        try:
            slot.conn.send(None)
        except (BrokenPipeError, OSError):
            slot.proc.kill()
    slot.proc.join(10)
    if slot.proc.is_alive():
        slot.proc.kill()
        slot.proc.join()
    slot.conn.close()


def run_all(cases: list, workers: int, timeout: float) -> Iterator[tuple[int, dict]]:
    """Yield (index, outcome dict) as cases finish, in worker processes."""
    from tests.fuzz.case import Outcome, case_timeout, outcome_dict

    ctx = mp.get_context("spawn")
    todo = list(range(len(cases)))[::-1]
    slots = [_start(ctx) for _ in range(min(workers, len(cases)))]

    def assign(slot: Slot) -> None:
        if todo:
            i = todo.pop()
            slot.conn.send((i, cases[i], timeout))
            slot.job = (i, time.monotonic())
        else:
            slot.job = None

    for s in slots:
        assign(s)
    try:
        while any(s.job for s in slots):
            busy = {s.conn: s for s in slots if s.job}
            for conn in wait(list(busy), timeout=1.0):
                s = busy[conn]
                k = slots.index(s)
                try:
                    i, res = conn.recv()
                except (EOFError, OSError):
                    i = s.job[0]
                    s.proc.join(5)
                    took = time.monotonic() - s.job[1]
                    out = Outcome("crash", None, took, f"WorkerDied(exit {s.proc.exitcode})", "the worker process died")
                    res = outcome_dict(cases[i], out)
                    _stop(s, kill=True)
                    slots[k] = _start(ctx)
                else:
                    s.done += 1
                    if s.done >= RECYCLE:
                        _stop(s)
                        slots[k] = _start(ctx)
                yield i, res
                assign(slots[k])
            now = time.monotonic()
            for k, s in enumerate(slots):
                if s.job and now - s.job[1] > case_timeout(cases[s.job[0]], timeout) + KILL_GRACE_S:
                    i = s.job[0]
                    out = Outcome("hang", None, now - s.job[1], "Timeout", "killed: stuck past the watchdog (in C code?)")
                    _stop(s, kill=True)
                    slots[k] = _start(ctx)
                    yield i, outcome_dict(cases[i], out)
                    assign(slots[k])
    finally:
        for s in slots:
            _stop(s, kill=s.job is not None)


def summarise(results: list[dict], slow_s: float) -> tuple[dict, list[dict], list[dict], list[dict]]:
    """(counts by family, root-cause groups, accepted bad inputs, slow cases)."""
    counts: dict[str, Counter] = defaultdict(Counter)
    groups: dict[str, list[dict]] = defaultdict(list)
    accepted, slow = [], []
    for r in results:
        c = counts[r["family"]]
        c["cases"] += 1
        c[r["kind"]] += 1
        if r["kind"] == "ok" and r["expect_error"] is True:
            c["accepted"] += 1
            accepted.append({k: r[k] for k in ("family", "what", "command")})
        if r["seconds"] > slow_s and r["kind"] != "hang":
            c["slow"] += 1
            slow.append({k: r[k] for k in ("family", "what", "command", "kind", "seconds")})
        if r["kind"] in ("traceback", "hang", "crash"):
            groups[r["root_cause"]].append(r)
    table = {f: {k: counts[f][k] for k in COLUMNS} for f in WEIGHTS if f in counts}
    table["total"] = {k: sum(t[k] for t in table.values()) for k in COLUMNS}
    causes = []
    for key, rs in sorted(groups.items(), key=lambda kv: -len(kv[1])):
        sample = min(rs, key=lambda r: (len(r["what"]), r["what"]))
        whats = sorted({r["what"] for r in rs}, key=len)
        causes.append(
            {
                "root_cause": key,
                "kind": sample["kind"],
                "exc_type": sample["exc_type"],
                "frame": sample["frame"],
                "where": sample["where"],
                "count": len(rs),
                "families": dict(Counter(r["family"] for r in rs)),
                "sample": {
                    "family": sample["family"],
                    "what": sample["what"],
                    "command": sample["command"],
                    "message": sample["message"],
                    "traceback": sample["tail"][-2500:],
                },
                "other_inputs": whats[:8],
            }
        )
    return table, causes, accepted, slow


def print_table(table: dict) -> None:
    head = f"{'family':10s}" + "".join(f"{c:>13s}" for c in ("cases", "ok", "clean error", *COLUMNS[3:]))
    print(head)
    print("-" * len(head))
    for fam, row in table.items():
        if fam == "total":
            print("-" * len(head))
        print(f"{fam:10s}" + "".join(f"{row[c]:>13d}" for c in COLUMNS))


def main(argv: list[str] | None = None) -> int:

    from tests.fuzz.case import CASE_TIMEOUT_S, SLOW_S
    from tests.fuzz.families import FAMILIES, KNOWN

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=2000, help="cases in all, spread over the families by WEIGHTS")
    ap.add_argument("--seed", type=int, default=0, help="hypothesis seed of the generation and of the shuffle")
    ap.add_argument("--workers", type=int, default=2, help="worker processes")
    ap.add_argument("--timeout", type=float, default=CASE_TIMEOUT_S, help="seconds before a case counts as a hang (solve: 3 x)")
    ap.add_argument("--families", default=",".join(WEIGHTS), help="comma-separated subset of: " + ", ".join(FAMILIES))
    ap.add_argument("--out", default=str(ROOT / "results" / "fuzz.json"))
    progress.add_arguments(ap)
    args = ap.parse_args(argv)
    progress.start("benchmarks/fuzz.py", args, argv, at_exit=True)
    families = [f for f in args.families.split(",") if f]
    unknown = [f for f in families if f not in FAMILIES]
    if unknown:
        ap.error(f"unknown families {unknown}; valid: {', '.join(FAMILIES)}")
    total_w = sum(WEIGHTS[f] for f in families)
    t0 = time.perf_counter()
    cases = []
    for f in families:
        n = max(1, round(args.cases * WEIGHTS[f] / total_w))
        got = generate(f, n, args.seed)
        print(f"{f}: {len(got)} distinct cases (asked {n}) + {len(KNOWN.get(f, ()))} known root causes", flush=True)
        cases += got + list(KNOWN.get(f, ()))
    random.Random(args.seed).shuffle(cases)
    t_gen = time.perf_counter() - t0

    # The workers' temporary case folders live under one folder, removed at the end (a killed
    # worker cannot clean up after itself).
    scratch = Path(tempfile.mkdtemp(prefix="sketch2pose_fuzz_"))
    old_tmp = os.environ.get("TMPDIR")
    os.environ["TMPDIR"] = str(scratch)
    results: list[dict | None] = [None] * len(cases)
    bad = 0
    try:
        with Bar(total=len(cases), desc="fuzz", unit="case", dynamic_ncols=True) as bar:
            for i, res in run_all(cases, args.workers, args.timeout):
                results[i] = res
                bad += res["kind"] in ("traceback", "hang", "crash")
                bar.note(f"failures {bad}")
                bar.update()
    finally:
        if old_tmp is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = old_tmp
        shutil.rmtree(scratch, ignore_errors=True)
    wall = time.perf_counter() - t0
    done = [r for r in results if r is not None]
    table, causes, accepted, slow = summarise(done, SLOW_S)

    print()
    print_table(table)
    print(f"\n{len(done)} cases in {wall:.0f} s ({t_gen:.0f} s generating), {args.workers} workers, timeout {args.timeout:g} s")
    print(f"\n{len(causes)} root causes (traceback / hang / crash):")
    for c in causes:
        print(f"  {c['count']:4d}  {c['root_cause']}")
        print(f"        e.g. [{c['sample']['family']}] {c['sample']['what'][:110]}")
        print(f"        -> {c['sample']['message'][:150]}")
    if accepted:
        print(f"\n{len(accepted)} bad inputs accepted (exit 0 or 1), e.g.:")
        for a in sorted({(a["family"], a["what"]) for a in accepted})[:25]:
            print(f"  [{a[0]}] {a[1][:120]}")

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    report = {
        "command": "python benchmarks/fuzz.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "cases": len(done),
        "seed": args.seed,
        "workers": args.workers,
        "timeout_s": args.timeout,
        "slow_s": SLOW_S,
        "wall_s": round(wall, 1),
        "generate_s": round(t_gen, 1),
        "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count()},
        "families": table,
        "root_causes": causes,
        "accepted": sorted({json.dumps(a, sort_keys=True) for a in accepted}),
        "slow": slow,
    }
    report["accepted"] = [json.loads(a) for a in report["accepted"]]
    out.write_text(json.dumps(report, indent=1, default=str))
    print(f"\nwrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
