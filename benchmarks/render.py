"""Drawing speed: drawings per second at 64, 128 and 224 px, for a two-part assembly and for
the table, with and without hidden lines, in one process, split into MuJoCo rendering, edge
extraction and rasterisation.

With FreeCAD installed (0.20: `apt-get install freecad`), the same run also draws FreeCAD's own
sample scene (tests/data/freecad_sample: the plate and peg STEP solids, in mm, the plate at
identity, the peg at the poses of problems/goal_0N.truth.json in turn, the problems' orthographic
isometric camera, 224 px, hidden lines on) both with this project's renderer (STL meshes of the same
parts) and through TechDraw's exact hidden-line projection (`TechDraw.projectEx`, OCC HLRBRep_Algo).
A TechDraw drawing is timed as: move the peg (shape.Placement), compound (or `--combine fuse`) it
with the plate, project to the visible and hidden edge sets. That headline figure stops at edge
sets: it does NOT include rasterising them. Rasterising (discretising the V/VO edges solid and the
H/HO edges dashed into a 224 px image, as ours draws) is timed separately and reported beside it
(`with_raster`), with a ratio for each. Ours is timed for what `LineRenderer.draw` does: the visible
and hidden line images. The ratio is our drawings/s over TechDraw's; results/render.json `freecad`.

Run: python benchmarks/render.py [--n 300] [--only-freecad]   (writes results/render.json)
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import cv2
import numpy as np

import sketch2pose  # noqa: F401
from sketch2pose import progress
from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.render import LineRenderer, LineStyle
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.poses import pose_from_euler
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.progress import Bar

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
FREECAD_SAMPLE = ROOT / "tests" / "data" / "freecad_sample"
FREECAD_LIBS = ("/usr/lib/freecad/lib", "/usr/lib/freecad-python3/lib", "/usr/lib/freecad-daily/lib")
# TechDraw's projection frame for direction (1,1,1) (rows: 2D x, 2D y, direction; world frame): gp_Ax2's
# own choice of X, as the sample's sketches/goal_NN.json records and the projected bounding box confirms.
TECHDRAW_FRAME = np.array([[1, 0, -1] / np.sqrt(2), [-1, 2, -1] / np.sqrt(6), [1, 1, 1] / np.sqrt(3)])


def bench_case(name: str, size: int, hidden: bool, n: int, rng: np.random.Generator) -> dict:
    a = load_assembly(name)
    moved = a.parts[-1]
    with Scene(list(a.parts), a.camera(size)) as scene:
        scene.set_poses(a.assembled)
        r = LineRenderer(scene, LineStyle.for_image(size, hidden=hidden))
        # A fresh random pose of the moved part every drawing, as in training.
        poses = [
            a.assembled[moved.name] @ pose_from_euler(rng.uniform(-0.3, 0.3, 3) * a.size, rng.uniform(-30, 30, 3))
            for _ in range(n)
        ]
        r.draw({moved.name: poses[0]})
        split = {"render": 0.0, "edges": 0.0, "raster": 0.0}
        t0 = time.perf_counter()
        for T in poses:
            d = r.draw({moved.name: T})
            for k, v in d.timings.items():
                split[k] += v
        total = time.perf_counter() - t0
    return {
        "assembly": name,
        "size_px": size,
        "hidden": hidden,
        "drawings": n,
        "drawings_per_s": n / total,
        "ms_per_drawing": 1e3 * total / n,
        "ms_split": {k: 1e3 * v / n for k, v in split.items()},
    }


def _import_freecad():
    """(FreeCAD, Part, TechDraw) modules, or None where FreeCAD is not installed."""
    import sys

    for lib in FREECAD_LIBS:
        if Path(lib).is_dir() and lib not in sys.path:
            sys.path.append(lib)
    try:
        import FreeCAD  # type: ignore[import-not-found]
        import Part  # type: ignore[import-not-found]
        import TechDraw  # type: ignore[import-not-found]
    except ImportError:
        return None
    return FreeCAD, Part, TechDraw


def _stamp(shape: tuple[int, int], pts: np.ndarray, width: int) -> np.ndarray:
    """(H, W) bool: width x width squares centred on the (col, row) points."""
    h, w = shape
    ij = np.floor(pts - (width - 1) / 2.0).astype(np.int64) + width
    ok = (ij[:, 0] >= 0) & (ij[:, 0] < w + width) & (ij[:, 1] >= 0) & (ij[:, 1] < h + width)
    canvas = np.zeros((h + width, w + width), np.uint8)
    canvas[ij[ok, 1], ij[ok, 0]] = 1
    if width > 1:
        canvas = cv2.dilate(canvas, np.ones((width, width), np.uint8), anchor=(width - 1, width - 1))
    return canvas[width:, width:].astype(bool)


def _rasterise(polylines: list[np.ndarray], shape: tuple[int, int], width: int, dash: tuple[float, float] | None) -> np.ndarray:
    """Polylines (each (K, 2) col, row) sampled every 0.5 px and stamped; dashed (on, off) [px] when dash."""
    polylines = [q for q in polylines if len(q) >= 2]
    if not polylines:
        return np.zeros(shape, bool)
    a = np.concatenate([q[:-1] for q in polylines])
    b = np.concatenate([q[1:] for q in polylines])
    L = np.hypot(*(b - a).T)
    n = np.ceil(L / 0.5).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(n)), n)
    t = (np.arange(len(seg)) - (np.cumsum(n) - n)[seg]) / np.maximum(n[seg] - 1, 1)
    pts = a[seg] + t[:, None] * (b[seg] - a[seg])
    if dash is not None:
        # The dash phase runs along each polyline (one edge), from its start.
        cum = np.cumsum(L) - L
        first = np.cumsum([0] + [len(q) - 1 for q in polylines[:-1]])
        owner = np.repeat(np.arange(len(polylines)), [len(q) - 1 for q in polylines])
        phase = (cum - cum[first][owner])[seg] + t * L[seg]
        pts = pts[np.mod(phase, sum(dash)) < dash[0]]
    return _stamp(shape, pts, width)


def _chamfer_px(lines: np.ndarray, reference: np.ndarray) -> float:
    """Symmetric mean distance [px] between two line images' pixels (0 = the same lines)."""

    def one_way(x: np.ndarray, ref: np.ndarray) -> float:
        dist = cv2.distanceTransform(np.where(ref, 0, 255).astype(np.uint8), cv2.DIST_L2, 3)
        return float(dist[x].mean()) if x.any() else float("inf")

    return 0.5 * (one_way(lines, reference) + one_way(reference, lines))


def bench_freecad(n: int, combine: str = "compound") -> dict | None:
    """The FreeCAD sample's plate-and-peg scene drawn n times by our renderer and by TechDraw.

    Both draw the peg at the poses of problems/goal_0N.truth.json in turn (a new pose every
    drawing), with the problems' camera (orthographic isometric, 224 px) and hidden lines on.
    TechDraw's drawing = peg placement + compound (or fuse) with the plate + `TechDraw.projectEx`
    to the visible (V, VO) and hidden (H, HO) edge sets: the headline `ms_per_drawing` stops
    there and does not include rasterising; `with_raster` adds discretising and rasterising those
    edges like ours (visible solid, hidden dashed), timed in the same loop.
    Returns None where FreeCAD is not installed (or the sample is missing), after a one-line message.
    """
    mods = _import_freecad()
    if mods is None:
        print("FreeCAD not installed: TechDraw comparison skipped (apt-get install freecad)")
        return None
    truths = sorted((FREECAD_SAMPLE / "problems").glob("goal_0*.truth.json"))
    if not truths:
        print(f"FreeCAD sample not found under {FREECAD_SAMPLE}: TechDraw comparison skipped")
        return None
    App, Part, TechDraw = mods
    problem = load_problem(truths[0].with_name(truths[0].name.replace(".truth", "")))
    cam = problem.camera
    (base, base_T), moved = next(iter(problem.known.items())), problem.steps[0].adds
    goals = [load_poses(p)[moved] for p in truths]
    w, h = cam.image_size
    style = LineStyle.for_image(h, hidden=True)
    load = os.getloadavg()

    # -- TechDraw --------------------------------------------------------------------------
    # Pre-rotation Q: TechDraw's frame for direction (1,1,1) becomes the camera's (right, up, view_dir).
    Q = np.eye(4)
    Q[:3, :3] = TECHDRAW_FRAME.T @ cam.axes

    def placement(T: np.ndarray):
        return App.Placement(App.Matrix(*(Q @ T).ravel().tolist()))

    shapes = {name: Part.read(str(FREECAD_SAMPLE / "parts" / f"{name}.step")) for name in (base, moved)}
    shapes[base].Placement = placement(base_T)
    peg = shapes[moved]
    direction = App.Vector(*TECHDRAW_FRAME[2])
    c_px = np.asarray(cam.center_world) @ np.asarray(cam.screen_right)
    c_py = np.asarray(cam.center_world) @ np.asarray(cam.screen_up)
    deflection = 0.25 * cam.units_per_px

    def project(T: np.ndarray):
        peg.Placement = placement(T)
        if combine == "fuse":
            shape = shapes[base].fuse(peg)
        else:
            shape = Part.makeCompound([shapes[base], peg])
        V, _V1, _VN, VO, _VI, H, _H1, _HN, HO, _HI = TechDraw.projectEx(shape, direction)
        return (V, VO), (H, HO)

    def rasterise(visible, hidden) -> tuple[np.ndarray, np.ndarray]:
        def polylines(groups):
            out = []
            for g in groups:
                for e in g.Edges:
                    q = np.array([(p.x, p.y) for p in e.discretize(Deflection=deflection)])
                    out.append(np.c_[w / 2 + (q[:, 0] - c_px) / cam.units_per_px, h / 2 - (q[:, 1] - c_py) / cam.units_per_px])
            return out

        vis = _rasterise(polylines(visible), (h, w), style.visible_width_px, None)
        hid = _rasterise(polylines(hidden), (h, w), style.hidden_width_px, (style.dash_on_px, style.dash_off_px)) & ~vis
        return vis, hid

    # -- the two, interleaved in rounds: a load that changes during the run hits both alike ----
    rounds = max(1, min(5, n))
    ours_split = {"render": 0.0, "edges": 0.0, "raster": 0.0}
    split = {"place_and_project": 0.0, "raster": 0.0}
    n_edges = {"visible": 0, "hidden": 0}
    ours_total = 0.0
    with Scene(list(problem.parts), cam) as scene:
        scene.set_poses(problem.known)
        r = LineRenderer(scene, style)
        ours_goal0 = r.draw({moved: goals[0]}).lines  # also the warm-ups
        vis, hid = rasterise(*project(goals[0]))
        techdraw_goal0 = vis | hid
        for k in range(rounds):
            todo = range(k * n // rounds, (k + 1) * n // rounds)
            t0 = time.perf_counter()
            for i in todo:
                d = r.draw({moved: goals[i % len(goals)]})
                for key, v in d.timings.items():
                    ours_split[key] += v
            ours_total += time.perf_counter() - t0
            for i in todo:
                t0 = time.perf_counter()
                visible, hidden = project(goals[i % len(goals)])
                t1 = time.perf_counter()
                rasterise(visible, hidden)
                t2 = time.perf_counter()
                split["place_and_project"] += t1 - t0
                split["raster"] += t2 - t1
                n_edges["visible"] += sum(len(g.Edges) for g in visible)
                n_edges["hidden"] += sum(len(g.Edges) for g in hidden)
    ours_s = ours_total / n
    td_s = split["place_and_project"] / n
    td_raster_s = (split["place_and_project"] + split["raster"]) / n

    sample = cv2.imread(str(problem.steps[0].sketch), cv2.IMREAD_GRAYSCALE) < 128
    return {
        "drawn": (
            f"FreeCAD sample {FREECAD_SAMPLE.relative_to(ROOT)}: {base} (identity) + {moved} at the poses of "
            f"{', '.join(p.name for p in truths)} in turn, a new pose every drawing; orthographic isometric "
            f"view_dir {np.round(cam.view_dir, 4).tolist()}, {w}x{h} px, {cam.units_per_px} mm/px, hidden lines on"
        ),
        "drawings": n,
        "techdraw_call": (
            f"{moved}.Placement = pose; Part.makeCompound([{base}, {moved}])"
            if combine == "compound"
            else f"{moved}.Placement = pose; {base}.fuse({moved})"
        )
        + "; TechDraw.projectEx(shape, (1,1,1)) -> V, VO visible, H, HO hidden (exact HLR, OCC HLRBRep_Algo)",
        "raster_included": False,
        "timing_note": (
            f"ms_per_drawing / drawings_per_s / ratio: TechDraw up to edge sets (placement, {combine}, projectEx), "
            "rasterising NOT included; with_raster adds discretising and rasterising those edges (visible solid, "
            "hidden dashed, our 224 px line style). Ours: LineRenderer.draw, visible and hidden line images."
        ),
        "ms_per_drawing": 1e3 * td_s,
        "drawings_per_s": 1.0 / td_s,
        "ratio": td_s / ours_s,
        "with_raster": {
            "ms_per_drawing": 1e3 * td_raster_s,
            "drawings_per_s": 1.0 / td_raster_s,
            "ratio": td_raster_s / ours_s,
            "ms_split": {k: 1e3 * v / n for k, v in split.items()},
        },
        "edges_per_drawing": {k: v / n for k, v in n_edges.items()},
        "sketch2pose": {
            "ms_per_drawing": 1e3 * ours_s,
            "drawings_per_s": 1.0 / ours_s,
            "ms_split": {k: 1e3 * v / n for k, v in ours_split.items()},
            "meshes": "parts/*.stl",
        },
        "interleaved_rounds": rounds,
        "chamfer_px_vs_sample_goal_00": {
            "techdraw_rasterised": _chamfer_px(techdraw_goal0, sample),
            "sketch2pose": _chamfer_px(ours_goal0, sample),
        },
        "freecad_version": ".".join(App.Version()[:3]),
        "occ_version": getattr(Part, "OCC_VERSION", None),
        "loadavg_1_5_15_before": list(load),
        "loadavg_1_5_15_after": list(os.getloadavg()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=300, help="drawings per case, and per renderer in the FreeCAD comparison")
    ap.add_argument("--only-freecad", action="store_true", help="only the FreeCAD comparison (other results kept)")
    ap.add_argument("--combine", choices=("compound", "fuse"), default="compound", help="how TechDraw's scene joins the parts")
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/render.py", args, None, at_exit=True)
    with contextlib.suppress(AttributeError, OSError):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core, as the target says
    out_path = RESULTS / "render.json"
    if args.only_freecad:
        out = json.loads(out_path.read_text()) if out_path.is_file() else {}
    else:
        rng = np.random.default_rng(0)
        cases = [(a, s, h) for a in ("plate_peg", "table") for s in (64, 128, 224) for h in (True, False)]
        rows = [bench_case(a, s, h, args.n, rng) for a, s, h in Bar(cases, desc="render benchmark")]
        print(f"{'assembly':10s} {'px':>4s} {'hidden':>6s} {'draw/s':>8s} {'ms':>6s} {'mujoco':>7s} {'edges':>6s} {'raster':>7s}")
        for r in rows:
            s = r["ms_split"]
            print(
                f"{r['assembly']:10s} {r['size_px']:4d} {r['hidden']!s:>6s} {r['drawings_per_s']:8.0f} "
                f"{r['ms_per_drawing']:6.2f} {s['render']:7.2f} {s['edges']:6.2f} {s['raster']:7.2f}"
            )
        target = [r for r in rows if r["size_px"] == 224 and r["hidden"]]
        worst = min(r["drawings_per_s"] for r in target)
        print(f"224 px with hidden lines: {worst:.0f} drawings/s (worst case; target >= 150 on one core)")
        out = {"cases": rows, "worst_224_hidden_per_s": worst}
    fc = bench_freecad(args.n, args.combine)
    if fc:
        ours, wr = fc["sketch2pose"], fc["with_raster"]
        print(
            f"FreeCAD {fc['freecad_version']} TechDraw, sample plate+peg, 224 px, hidden lines, {fc['drawings']} drawings: "
            f"{fc['ms_per_drawing']:.2f} ms/drawing to edge sets, not rasterised ({wr['ms_per_drawing']:.2f} rasterised); "
            f"sketch2pose {ours['ms_per_drawing']:.2f} ms/drawing; ratio (our drawings/s over TechDraw's) "
            f"{fc['ratio']:.2f} ({wr['ratio']:.2f} against rasterised)"
        )
    out.update(
        freecad=fc,
        cpu=platform.processor() or platform.machine(),
        mujoco_gl=os.environ["MUJOCO_GL"],
        loadavg_1_5_15=list(os.getloadavg()),
    )
    RESULTS.mkdir(exist_ok=True)
    out_path.write_text(json.dumps(out, indent=1))
    print(f"wrote {out_path}")


if __name__ == "__main__":
    main()
