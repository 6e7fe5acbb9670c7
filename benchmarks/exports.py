"""What a solve hands back: assembly.step and assembly.glb read back against result.json, and
report.html's size and opening time in headless Chromium.

    python benchmarks/exports.py [--assemblies table plate_peg ...] [--opens 5] [--out results/exports.json]

For every bundled assembly (their parts are meshes: faceted solids in the STEP), the FreeCAD
sample (mesh parts) and the FreeCAD export shaft_support.step (three STEP solids: exact BREP),
it draws the manual, solves it with `sketch2pose solve` (the command line, as a user runs it),
reads assembly.step back with OpenCASCADE and assembly.glb with trimesh, and prints the largest
difference from result.json's poses [units] and the seconds the exports took. Then it runs the
demo (table, with the arm) and opens its report.html `--opens` times in headless Chromium (the
system's, `apt-get install chromium`), from navigation to the 3-D view drawn: the median and
worst seconds, the file's size, console errors and requests outside its folder. Targets: every
placement within 1e-6; the demo's report under 5 MB, open in under 2 s.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np

from sketch2pose import progress
from sketch2pose.cad.library import list_assemblies, load_assembly, write_assembly_from_cad
from sketch2pose.cli import main as cli
from sketch2pose.drawing.manual import write_manual
from sketch2pose.export import read_step_placements
from sketch2pose.export.gltf import T_GLTF_WORLD
from sketch2pose.progress import Bar

ROOT = Path(__file__).resolve().parents[1]
FREECAD = ROOT / "tests" / "data" / "freecad_sample" / "problems" / "goal_00.json"
SHAFT_SUPPORT = ROOT / "tests" / "data" / "cad_exports" / "shaft_support.step"
UNITS_PER_M = {"mm": 1000.0, "m": 1.0}
TARGET_PLACEMENT, TARGET_MB, TARGET_OPEN_S = 1e-6, 5.0, 2.0


def placement_errors(folder: Path) -> dict:
    """The largest difference [units] between result.json's poses and where assembly.step and
    assembly.glb put each solved part (the files also hold the parts the problem gave)."""
    import trimesh

    result = json.loads((folder / "result.json").read_text())
    units = result["units"]
    poses = {n: np.array(p["pose"]) for n, p in result["parts"].items()}
    step = read_step_placements(folder / "assembly.step", units)
    scene = trimesh.load(folder / "assembly.glb", force="scene")
    err_step = err_glb = 0.0
    for name, T in poses.items():
        err_step = max(err_step, float(np.abs(step[name] - T).max()))
        T_glb = np.linalg.inv(T_GLTF_WORLD) @ scene.graph.get(name)[0]
        T_glb[:3, 3] *= UNITS_PER_M[units]
        err_glb = max(err_glb, float(np.abs(T_glb - T).max()))
    return {"parts": len(poses), "step_max_err": err_step, "glb_max_err": err_glb, "components": len(step)}


def solve_case(name: str, problem: Path, out: Path) -> dict:
    t0 = time.perf_counter()
    status = cli(["-q", "solve", str(problem), "--out", str(out / "result.json")])
    row = {"case": name, "exit_status": status, "seconds": time.perf_counter() - t0}
    row.update(placement_errors(out))
    row["step_kb"] = (out / "assembly.step").stat().st_size / 1024
    row["glb_kb"] = (out / "assembly.glb").stat().st_size / 1024
    return row


def open_report(path: Path, opens: int) -> dict:
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        return {"skipped": "no Chromium (apt-get install chromium)"}
    times, errors, outside = [], [], []
    folder = path.parent.resolve().as_uri()
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=chromium, args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"]
        )
        try:
            for _ in range(opens):
                page = browser.new_page(viewport={"width": 1280, "height": 900})
                page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
                page.on("request", lambda r: None if r.url.startswith(folder) else outside.append(r.url))
                t0 = time.perf_counter()
                page.goto(path.resolve().as_uri())
                page.wait_for_selector("canvas[data-ready='1']", timeout=30_000)
                times.append(time.perf_counter() - t0)
                page.close()
        finally:
            browser.close()
    return {"open_s_median": statistics.median(times), "open_s_max": max(times), "opens": opens,
            "console_errors": errors, "requests_outside": outside}  # fmt: skip


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--assemblies", nargs="*", default=None, help="bundled assemblies (default: all)")
    ap.add_argument("--opens", type=int, default=5, help="times the demo's report is opened")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "exports.json")
    progress.add_arguments(ap)
    args = ap.parse_args(argv)
    progress.start("benchmarks/exports.py", args, argv, at_exit=True)
    names = args.assemblies if args.assemblies is not None else list_assemblies()
    rows = []
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        cases = [(n, None) for n in names] + [("freecad_sample", FREECAD), ("shaft_support (STEP)", SHAFT_SUPPORT)]
        for name, source in (bar := Bar(cases, desc="exports", unit="assembly")):
            bar.note(name)
            folder = tmp / name.split()[0]
            if source is None or source.suffix == ".step":
                asm_file = None
                if source is not None:
                    shutil.copy(source, tmp / source.name)
                    asm_file = write_assembly_from_cad(tmp / source.name, tmp / "assembly.yaml", "mm")
                problem = write_manual(load_assembly(str(asm_file) if asm_file else name), folder / "manual")["problem"]
            else:
                problem = source
            rows.append(solve_case(name, problem, folder / "solved"))
        t0 = time.perf_counter()
        cli(["-q", "demo", "table", "--out", str(tmp / "demo")])
        demo_s = time.perf_counter() - t0
        report = tmp / "demo" / "report.html"
        demo = {"seconds": demo_s, "report_mb": report.stat().st_size / 2**20, **open_report(report, args.opens)}
    worst = max(max(r["step_max_err"], r["glb_max_err"]) for r in rows)
    out = {
        "command": "python " + " ".join([f"benchmarks/{Path(__file__).name}", *(argv if argv is not None else sys.argv[1:])]),
        "cases": rows,
        "worst_placement_err": worst,
        "demo": demo,
        "targets": {"placement": TARGET_PLACEMENT, "report_mb": TARGET_MB, "open_s": TARGET_OPEN_S},
        "met": {
            "placement": worst <= TARGET_PLACEMENT,
            "report_mb": demo["report_mb"] < TARGET_MB,
            "open_s": demo.get("open_s_max", float("inf")) < TARGET_OPEN_S,
        },
    }
    print(f"{'case':<24} {'parts':>5} {'STEP err':>10} {'GLB err':>10} {'STEP kB':>8} {'GLB kB':>7} {'solve s':>7}")
    for r in rows:
        errs = f"{r['step_max_err']:>10.1e} {r['glb_max_err']:>10.1e}"
        print(f"{r['case']:<24} {r['parts']:>5} {errs} {r['step_kb']:>8.0f} {r['glb_kb']:>7.0f} {r['seconds']:>7.1f}")
    nan = float("nan")
    opened = f"{demo.get('open_s_median', nan):.2f} s (median of {args.opens}, worst {demo.get('open_s_max', nan):.2f} s)"
    errors, outside = len(demo.get("console_errors", [])), len(demo.get("requests_outside", []))
    print(f"demo: {demo_s:.1f} s; report.html {demo['report_mb']:.2f} MB, opened in {opened}; console errors {errors}, "
          f"requests outside its folder {outside}")  # fmt: skip
    print("targets met: " + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in out["met"].items()))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1, default=float))
    print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
