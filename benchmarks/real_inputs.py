"""The solver on real-looking inputs: the bundled manuals and the FreeCAD sample laid out as scanned
manual pages (benchmarks/pages.py: two or three steps to an A4 page with a step number and a caption
beside each drawing, a scan's blur, grey noisy paper, the page turned 0.3-1.5 deg), one thread.

    python benchmarks/real_inputs.py [--dpis 150 300] [--settings full crop alone pdf] [--pdf-dpi 150]
                                     [--only NAME ...] [--seed 0] [--quick] [--pages DIR]
                                     [--out results/real_inputs.json]

Settings, at each dpi (each drawing is rendered at the pixel size its 65 mm square has at that dpi:
our renderer through the manual's camera resized, cairosvg for the FreeCAD SVGs):
  full   the current format: each step's drawing cut back out of its page, registered (turned
         back), with the full camera (units_per_px, center_world, image_size): the baseline;
  crop   the page PNG and a crop box [x0, y0, x1, y1] (page px) per step, the camera's directions
         only (no units_per_px, center_world, image_size): the scale and centre are fitted;
  alone  one drawing to an A5 page, no crop: the page alone, the directions only;
  pdf    as crop, the A4 pages as one PDF (PIL, JPEG inside) with `page` and `dpi` per step (at
         --pdf-dpi only).

Prints per setting and dpi: success (ADD-S < 0.1 d, the criterion of benchmarks/solve.py; a step
the solver never reached or whose problem was refused counts as failed), median rotation error
[deg], translation error of the part's centre [mm] (all, in the drawing plane, along view_dir),
the fitted scale's relative error against the true units_per_px (per px of the page as read), the
fitted roll's error against the page's turn [deg], median seconds per step (loading the problem
included) and their ratio to the full setting's at the same dpi (measured in this run), success per
problem group; writes the JSON (--out), a row per step.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one thread, set before numpy loads
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "osmesa")

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pages import Figure, PageSet, deskewed, lay_out

from sketch2pose import progress
from sketch2pose.cad.library import list_assemblies, load_assembly
from sketch2pose.drawing.manual import draw_manual
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import ADDS_STRICT, pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.solve import SolverConfig, solve

ROOT = Path(__file__).resolve().parents[1]
FREECAD = ROOT / "tests" / "data" / "freecad_sample" / "problems"
SETTINGS = ("full", "crop", "alone", "pdf")
QUICK = ("freecad/goal_00", "seen/plate_peg")
DIRECTIONS = ("projection", "view_dir", "screen_right", "screen_up")


@dataclass
class Source:
    """One manual to lay out: its parts, the camera its drawings are made with, its truth.

    Attributes:
        name: "freecad/goal_NN" or "split/assembly".
        units: "mm" or "m".
        parts: problem-file part entries, mesh paths absolute.
        adds: the part each step adds, in order.
        camera: the drawings' camera at some size; resized to each drawing's side [px].
        truth: part name -> true 4x4 pose [units].
        draw: side [px] -> one (side, side) uint8 drawing per step.
    """

    name: str
    units: str
    parts: list[dict]
    adds: list[str]
    camera: CameraSpec
    truth: dict[str, np.ndarray]
    draw: Callable[[int], list[np.ndarray]]


def _bundled(split: str, name: str) -> Source:
    a = load_assembly(name)
    camera = a.camera()
    cache: dict[int, list[np.ndarray]] = {}

    def draw(side: int) -> list[np.ndarray]:
        if side not in cache:
            cache[side] = [d.image for d in draw_manual(a, camera.resized(side))[1:]]
        return cache[side]

    parts = []
    for i, p in enumerate(a.parts):
        entry = {"name": p.name, "mesh": str(Path(p.source).resolve()), "symmetry": p.symmetry.to_dict()} | p.cad_keys()
        if i == 0:
            entry["pose"] = np.asarray(a.assembled[p.name]).tolist()
        parts.append(entry)
    truth = {n: np.asarray(a.assembled[n]) for n in a.steps[1:]}
    return Source(f"{split}/{name}", a.units, parts, a.steps[1:], camera, truth, draw)


def _svg(path: Path, side: int) -> np.ndarray:
    import cairosvg

    png = cairosvg.svg2png(url=str(path), output_width=side, output_height=side, background_color="white")
    return cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE)


def _freecad(path: Path) -> Source:
    data = json.loads(path.read_text())
    parts = [{**p, "mesh": str((path.parent / p["mesh"]).resolve())} for p in data["parts"]]
    svgs = [(path.parent / s["sketch"]).resolve().with_suffix(".svg") for s in data["steps"]]
    truth = load_poses(path.with_suffix(".truth.json"))
    adds = [s["adds"] for s in data["steps"]]
    camera = CameraSpec.from_dict(data["camera"])
    return Source(f"freecad/{path.stem}", data["units"], parts, adds, camera, truth, lambda side: [_svg(f, side) for f in svgs])


def sources(only: list[str] | None = None) -> list[Source]:
    """The FreeCAD goals and every bundled assembly (or those named in `only`), in that order."""
    names = [f"freecad/{p.stem}" for p in sorted(FREECAD.glob("goal_??.json"))]
    names += [f"{s}/{n}" for s in ("seen", "unseen", "multi") for n in list_assemblies(s)]
    if only:
        unknown = sorted(set(only) - set(names))
        if unknown:
            raise SystemExit(f"--only: unknown problem(s) {', '.join(unknown)}; valid: {', '.join(names)}")
        names = [n for n in names if n in only]
    out = []
    for n in names:
        group, name = n.split("/")
        out.append(_freecad(FREECAD / f"{name}.json") if group == "freecad" else _bundled(group, name))
    return out


def figures(srcs: list[Source]) -> list[Figure]:
    """One figure per step of every source, in manual order; captions name the part added."""
    out = []
    for src in srcs:
        base = src.parts[0]["name"].replace("_", " ")
        for k, part in enumerate(src.adds):
            text = f"Fit the {part.replace('_', ' ')} to the {base}." if k == 0 else f"Add the {part.replace('_', ' ')}."
            out.append(Figure(f"{src.name}/{k}", k + 1, text, lambda side, src=src, k=k: src.draw(side)[k]))
    return out


def _camera_block(src: Source, side: int | None) -> dict:
    """The full camera at `side` px, or (side None) the view directions only."""
    cam = src.camera.to_dict()
    return src.camera.resized(side).to_dict() if side else {k: cam[k] for k in DIRECTIONS}


def write_problems(
    srcs: list[Source], sets: dict[str, PageSet], dpi: int, root: Path, settings: list[str], pdf: bool
) -> dict[tuple[str, str], Path]:
    """Write the pages (PNG, PDF) under root/dpiN and one problem file per source and setting
    (paths relative to it); return {(setting, source name): problem path}."""
    multi, single = sets["multi"], sets["single"]
    d = root / f"dpi{dpi}"
    for label, ps in (("a4", multi), ("a5", single)):
        (d / label).mkdir(parents=True, exist_ok=True)
        for i, page in enumerate(ps.pages):
            cv2.imwrite(str(d / label / f"page_{i + 1:02d}.png"), page)
    if pdf:
        from PIL import Image

        images = [Image.fromarray(p) for p in multi.pages]
        images[0].save(d / "a4" / "pages.pdf", "PDF", resolution=float(dpi), save_all=True, append_images=images[1:])
    (d / "crops").mkdir(exist_ok=True)
    out = {}
    for src in srcs:
        keys = [f"{src.name}/{k}" for k in range(len(src.adds))]
        slug = src.name.replace("/", "__")
        for setting in settings:
            if setting == "pdf" and not pdf:
                continue
            steps = []
            for key, adds in zip(keys, src.adds):
                p = multi.placements[key]
                if setting == "full":
                    path = d / "crops" / f"{key.replace('/', '__')}.png"
                    cv2.imwrite(str(path), deskewed(multi.pages[p.page], p))
                    steps.append({"sketch": str(path), "adds": adds})
                elif setting == "crop":
                    steps.append({"sketch": str(d / "a4" / f"page_{p.page + 1:02d}.png"), "crop": list(p.crop), "adds": adds})
                elif setting == "pdf":
                    page = {"sketch": str(d / "a4" / "pages.pdf"), "page": p.page + 1, "dpi": dpi, "crop": list(p.crop)}
                    steps.append({**page, "adds": adds})
                else:
                    q = single.placements[key]
                    steps.append({"sketch": str(d / "a5" / f"page_{q.page + 1:02d}.png"), "adds": adds})
            side = multi.placements[keys[0]].side if setting == "full" else None
            path = d / "problems" / setting / f"{slug}.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            steps = [{**st, "sketch": os.path.relpath(st["sketch"], path.parent)} for st in steps]
            parts = [{**part, "mesh": os.path.relpath(part["mesh"], path.parent)} for part in src.parts]
            problem = {"units": src.units, "camera": _camera_block(src, side), "parts": parts, "steps": steps}
            problem["name"] = f"{src.name} ({setting}, {dpi} dpi)"
            path.write_text(json.dumps(problem, indent=1))
            out[(setting, src.name)] = path
    return out


def step_camera(result, k: int) -> CameraSpec | None:
    """The camera the solver used for step k: the step's own (page inputs) or the problem's."""
    cam = getattr(result.steps[k], "camera", None) if k < len(result.steps) else None
    if isinstance(cam, dict):
        cam = CameraSpec.from_dict({"projection": "orthographic", **cam})
    return cam or result.camera


def solve_one(src: Source, setting: str, dpi: int, path: Path, side: int, angles: list[float]) -> list[dict]:
    """Solve one problem file; one row per step of the source (unreached steps are failures).
    `angles`: each step's page turn [deg] (counter-clockwise)."""
    true_upp = src.camera.resized(side).units_per_px
    base = {"setting": setting, "dpi": dpi, "problem": src.name, "units_per_px_true": true_upp}
    t0 = time.perf_counter()
    try:
        problem = load_problem(path)
    except Sketch2PoseError as exc:  # the reader does not take this input
        return [{**base, "step": k, "part": a, "status": "refused", "error": str(exc)[:300]} for k, a in enumerate(src.adds)]
    try:
        result = solve(problem, SolverConfig(), progress=False)
    except Sketch2PoseError as exc:  # raised before any step (the camera fit of page inputs)
        return [{**base, "step": k, "part": a, "status": "failed", "error": str(exc)[:300]} for k, a in enumerate(src.adds)]
    wall = time.perf_counter() - t0
    rows = []
    for k, (adds, angle) in enumerate(zip(src.adds, angles)):
        row = {**base, "step": k, "part": adds, "status": "not reached", "error": None, "adds_ok": False}
        row["page_turn_deg"] = angle
        if k < len(result.steps):
            s = result.steps[k]
            row.update({"status": s.status, "error": s.error, "seconds": s.seconds, "distance_px": s.distance_px})
            row["problem_seconds_per_step"] = wall / len(src.adds)
            cam = step_camera(result, k)
            if cam is not None and setting != "full":
                # The fitted scale per px of the page as read (the sketch may be a crop read down).
                upp = cam.units_per_px * float(getattr(s, "sketch_scale", 1.0))
                row.update({"units_per_px_fit": upp, "scale_rel_error": abs(upp - true_upp) / true_upp})
                roll = getattr(s, "camera_fit", {}).get("roll_deg")
                if roll is not None:  # the page turned counter-clockwise by angle: a roll of -angle
                    row.update({"roll_deg_fit": roll, "roll_error_deg": abs(roll + angle)})
                row["sketch_box"] = getattr(s, "sketch_box", None)
            if s.pose is not None:
                part = problem.part(adds)
                e = pose_errors(
                    s.pose, src.truth[adds], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh, units_per_px=true_upp
                )
                row.update(e.as_dict())
                row["adds_ok"] = e.within()
                row["adds_ok_002"] = e.within(ADDS_STRICT)
        rows.append(row)
    return rows


def _med(rows: list[dict], key: str) -> float:
    v = np.array([r[key] for r in rows if r.get(key) is not None], float)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if len(v) else float("nan")


def summarise(rows: list[dict]) -> dict:
    """Per 'setting | dpi': steps, success rates, median errors and seconds, time ratio to full."""
    out = {}
    for setting in SETTINGS:
        for dpi in sorted({r["dpi"] for r in rows}):
            rs = [r for r in rows if r["setting"] == setting and r["dpi"] == dpi]
            if not rs:
                continue
            out[f"{setting} | {dpi}"] = {
                "setting": setting,
                "dpi": dpi,
                "steps": len(rs),
                "refused": sum(r["status"] == "refused" for r in rs),
                "failed": sum(r["status"] in ("failed", "not reached") for r in rs),
                "success_adds": float(np.mean([r.get("adds_ok", False) for r in rs])),
                "success_adds_002": float(np.mean([r.get("adds_ok_002", False) for r in rs])),
                "median_rotation_deg": _med(rs, "rotation_deg"),
                "median_translation": _med(rs, "translation"),
                "median_in_plane": _med(rs, "translation_in_plane"),
                "median_along_view": _med(rs, "translation_along_view"),
                "median_scale_rel_error": _med(rs, "scale_rel_error"),
                "max_scale_rel_error": max((r["scale_rel_error"] for r in rs if "scale_rel_error" in r), default=float("nan")),
                "median_roll_error_deg": _med(rs, "roll_error_deg"),
                "success_by_group": {
                    g: float(np.mean([r.get("adds_ok", False) for r in rs if r["problem"].startswith(g + "/")]))
                    for g in dict.fromkeys(r["problem"].split("/")[0] for r in rs)
                },
                "median_seconds_per_step": _med(rs, "seconds"),
                "median_problem_seconds_per_step": _med(rs, "problem_seconds_per_step"),
            }
    for v in out.values():
        full = out.get(f"full | {v['dpi']}")
        ref = full["median_problem_seconds_per_step"] if full else float("nan")
        v["seconds_vs_full"] = v["median_problem_seconds_per_step"] / ref if ref and np.isfinite(ref) else float("nan")
    return out


def print_summary(summary: dict) -> None:
    print(
        f"\n{'setting | dpi':14s} steps refused  ADD-S<.1d  <.02d  rot[deg]  transl  plane  along  "
        "scale err med/max  roll err  s/step  vs full  ADD-S<.1d by group"
    )
    for k, v in summary.items():
        print(
            f"{k:14s} {v['steps']:5d} {v['refused']:7d}  {v['success_adds']:9.2f}  {v['success_adds_002']:5.2f}"
            f"  {v['median_rotation_deg']:8.2f}  {v['median_translation']:6.2f}  {v['median_in_plane']:5.2f}"
            f"  {v['median_along_view']:5.2f}  {v['median_scale_rel_error']:8.4f}/{v['max_scale_rel_error']:<8.4f}"
            f"  {v['median_roll_error_deg']:8.2f}  {v['median_problem_seconds_per_step']:6.2f}  {v['seconds_vs_full']:6.2f}x"
            f"  {' '.join(f'{g} {x:.2f}' for g, x in v['success_by_group'].items())}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dpis", type=int, nargs="+", default=[150, 300], help="page resolutions [px per inch]")
    ap.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=SETTINGS)
    ap.add_argument("--pdf-dpi", type=int, default=150, help="the dpi of the one PDF variant")
    ap.add_argument("--only", nargs="+", help="problems by name (freecad/goal_00, seen/plate_peg, multi/table, ...)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the layout, page turns and noise")
    ap.add_argument("--quick", action="store_true", help=f"{' and '.join(QUICK)} at 150 dpi only (a test)")
    ap.add_argument("--pages", type=Path, help="write the pages and problems here (default: a temporary folder)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "real_inputs.json")
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/real_inputs.py", args, None, at_exit=True)
    import torch

    torch.set_num_threads(1)
    only, dpis = (list(QUICK), [150]) if args.quick else (args.only, args.dpis)
    settings = ["full", *(s for s in args.settings if s != "full")]  # the baseline first, always
    srcs = sources(only)
    figs = figures(srcs)
    load_start = os.getloadavg()[0]
    rows: list[dict] = []
    layouts = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = args.pages or Path(tmp)
        for dpi in dpis:
            t0 = time.perf_counter()
            sets = {
                "multi": lay_out(figs, dpi, paper="A4", per_page=(2, 3), seed=[args.seed, dpi, 0]),
                "single": lay_out(figs, dpi, paper="A5", per_page=(1, 1), seed=[args.seed, dpi, 1]),
            }
            paths = write_problems(srcs, sets, dpi, root, settings, pdf=dpi == args.pdf_dpi)
            side = next(iter(sets["multi"].placements.values())).side
            layouts[dpi] = {
                "drawing_side_px": side,
                "a4_pages": len(sets["multi"].pages),
                "a5_pages": len(sets["single"].pages),
                "page_turns_deg": sorted({p.angle_deg for p in sets["multi"].placements.values()}),
                "seconds_to_make": time.perf_counter() - t0,
            }
            print(f"{dpi} dpi: {len(figs)} drawings of {side} px on {layouts[dpi]['a4_pages']} A4 and "
                  f"{layouts[dpi]['a5_pages']} A5 pages ({layouts[dpi]['seconds_to_make']:.1f} s)", flush=True)  # fmt: skip
            for setting in [s for s in settings if any(k[0] == s for k in paths)]:
                t1 = time.perf_counter()
                for src in srcs:
                    if (setting, src.name) in paths:
                        ps = sets["single" if setting == "alone" else "multi"]
                        angles = [ps.placements[f"{src.name}/{k}"].angle_deg for k in range(len(src.adds))]
                        rows += solve_one(src, setting, dpi, paths[(setting, src.name)], side, angles)
                print(f"  {setting}: {time.perf_counter() - t1:.0f} s", flush=True)
    summary = summarise(rows)
    print_summary(summary)
    config = {"dpis": dpis, "settings": settings, "pdf_dpi": args.pdf_dpi, "seed": args.seed, "quick": args.quick}
    config.update({"problems": [s.name for s in srcs], "solver": f"{SolverConfig.method} (SolverConfig defaults)", "threads": 1})
    config.update({"load_average_at_start": load_start, "load_average_at_end": os.getloadavg()[0]})
    args.out.parent.mkdir(parents=True, exist_ok=True)
    report = {"config": config, "layouts": layouts, "summary": summary, "rows": rows}
    args.out.write_text(json.dumps(report, indent=1, default=float))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
