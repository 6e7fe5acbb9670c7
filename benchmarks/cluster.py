"""A batch solve across a two-node Ray cluster that loses a node mid-run.

    python benchmarks/cluster.py [--problems 8] [--kill-after 2] [--port 6390] [--out results/cluster.json]

Starts a Ray head and a second Ray node on this machine (`ray start --head`, `ray start
--address`, one CPU each), runs `sketch2pose solve DIR --address HEAD` over the problems of
`benchmarks/scale.py`, kills the second node (its whole process group, SIGKILL) once
`--kill-after` problems are done, and checks that every problem was still solved exactly once
(one row and one result each, all ok: Ray reran the tasks the node took down with it). Both
nodes are shut down at the end, whatever happens. Prints the rows (which node solved what) and
writes the JSON (--out).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from scale import make_problems  # noqa: E402  (a sibling script)

from sketch2pose import progress  # noqa: E402  (after the sibling-script path)

RAY = str(Path(sys.executable).with_name("ray"))
ROW_KEYS = ("problem", "status", "seconds", "worker", "attempts")


def _start(args: list[str], log: Path) -> subprocess.Popen:
    """A `ray start ... --block` in its own process group (so the node can be killed whole)."""
    with log.open("w") as f:
        return subprocess.Popen([RAY, "start", *args, "--block"], stdout=f, stderr=subprocess.STDOUT, start_new_session=True)


def _alive_nodes(address: str) -> int:
    code = f"import ray; ray.init(address={address!r}, log_to_driver=False); print(sum(n['Alive'] for n in ray.nodes()))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    return int(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 and r.stdout.strip() else 0


def _wait_nodes(address: str, n: int, timeout_s: float = 120.0) -> None:
    deadline = time.time() + timeout_s
    while _alive_nodes(address) < n:
        if time.time() > deadline:
            raise RuntimeError(f"the Ray cluster at {address} did not reach {n} nodes in {timeout_s:.0f} s")
        time.sleep(1.0)


def _stop(proc: subprocess.Popen | None) -> None:
    if proc is None or proc.poll() is not None:
        return
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=15)
            return
        except subprocess.TimeoutExpired:
            continue


def run(problems: int, kill_after: int, port: int, tmp: Path) -> dict:
    """The experiment; returns its record (raises if a problem was lost or solved twice)."""
    pattern = make_problems(tmp / "problems", problems)
    out = tmp / "out"
    address = f"127.0.0.1:{port}"
    head = node = solve = None
    t0 = time.perf_counter()
    try:
        head = _start(["--head", "--num-cpus", "1", "--port", str(port), "--include-dashboard", "false"], tmp / "head.log")
        _wait_nodes(address, 1)
        node = _start(["--address", address, "--num-cpus", "1"], tmp / "node.log")
        _wait_nodes(address, 2)
        startup = time.perf_counter() - t0
        cmd = [sys.executable, "-m", "sketch2pose", "solve", pattern, "--out", str(out), "--address", address]
        with (tmp / "solve.log").open("w") as log:
            solve = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
            killed_at = None
            while solve.poll() is None:
                done = len(list(out.glob("*/*/row.json")))
                if killed_at is None and done >= kill_after:
                    _stop(node)  # SIGTERM first: the node's raylet and its workers go together
                    killed_at = {"rows_done": done, "seconds": time.perf_counter() - t0}
                time.sleep(0.2)
        if solve.returncode not in (0, 1):
            raise RuntimeError(f"the batch solve failed ({solve.returncode}): {(tmp / 'solve.log').read_text()[-2000:]}")
    finally:
        _stop(solve) if solve is not None and solve.poll() is None else None
        _stop(node)
        _stop(head)
        # `ray start --head` records its address for later ray.init() calls; it is gone now.
        current = Path(tempfile.gettempdir()) / "ray" / "ray_current_cluster"
        if current.is_file() and current.read_text().strip().endswith(f":{port}"):
            current.unlink()
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["problems"]
    results = list(out.glob("*/*/result.json"))
    record = {
        "problems": problems, "kill_after": kill_after, "cluster_startup_s": startup, "killed_at": killed_at,
        "wall_s": time.perf_counter() - t0, "rows": [{k: r[k] for k in ROW_KEYS} for r in rows],
        "all_ok": all(r["status"] == "ok" for r in rows), "rows_n": len(rows), "results_n": len(results),
        "rerun": [Path(r["problem"]).parent.name for r in rows if r["attempts"] > 1],
        "nodes": sorted({r["worker"].split(" node ")[-1] for r in rows if " node " in r["worker"]}),
    }  # fmt: skip
    if killed_at is None:
        raise RuntimeError("the run ended before the node was killed: give more --problems or a smaller --kill-after")
    if not (record["all_ok"] and record["rows_n"] == record["results_n"] == problems):
        raise RuntimeError(f"problems lost or failed after the node was killed: {json.dumps(record)[:1500]}")
    return record


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", type=int, default=8)
    ap.add_argument("--kill-after", type=int, default=2)
    ap.add_argument("--port", type=int, default=6390)
    ap.add_argument("--out", default=str(ROOT / "results" / "cluster.json"))
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/cluster.py", args, None, at_exit=True)
    with tempfile.TemporaryDirectory(prefix="s2p_cluster_") as tmp:
        rec = run(args.problems, args.kill_after, args.port, Path(tmp))
    print(f"2-node cluster up in {rec['cluster_startup_s']:.1f} s; second node killed after {rec['killed_at']['rows_done']} rows "
          f"({rec['killed_at']['seconds']:.1f} s); {rec['rows_n']} rows, {rec['results_n']} results, all ok: {rec['all_ok']}; "
          f"{rec['wall_s']:.1f} s in all")  # fmt: skip
    print(f"rerun by Ray after the node died: {', '.join(rec['rerun']) or 'none'}")
    print("| problem | status | seconds | attempts | worker (last) |\n|---|---|---|---|---|")
    for r in rec["rows"]:
        print(f"| {Path(r['problem']).parent.name} | {r['status']} | {r['seconds']:.1f} | {r['attempts']} | {r['worker']} |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rec, indent=1, default=float))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
