"""Drawing speed: drawings per second at 64, 128 and 224 px, for a two-part assembly and for
the table, with and without hidden lines, in one process, split into MuJoCo rendering, edge
extraction and rasterisation. With FreeCAD installed, the same scenes through TechDraw.

Run: python benchmarks/render.py [--n 300]   (writes results/render.json)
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

import numpy as np
from tqdm import tqdm

import sketch2pose  # noqa: F401
from sketch2pose.library import load_assembly
from sketch2pose.poses import pose_from_euler
from sketch2pose.render import LineRenderer, LineStyle
from sketch2pose.scene import Scene

RESULTS = Path(__file__).resolve().parents[1] / "results"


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


def bench_freecad(n: int) -> dict | None:
    """TechDraw's hidden-line projection of the same plate-and-peg scene, when FreeCAD exists."""
    import sys

    for lib in ("/usr/lib/freecad/lib", "/usr/lib/freecad-python3/lib", "/usr/lib/freecad-daily/lib"):
        if Path(lib).is_dir() and lib not in sys.path:
            sys.path.append(lib)
    try:
        import FreeCAD  # noqa: F401  # type: ignore[import-not-found]
        import Part  # type: ignore[import-not-found]
        import TechDraw  # type: ignore[import-not-found]
    except ImportError:
        return None
    a = load_assembly("plate_peg")
    shapes = []
    for p in a.parts:
        mesh = Part.Shape()
        mesh.makeShapeFromMesh([tuple(map(tuple, p.mesh.vertices[f])) for f in p.mesh.faces], 0.01)
        shapes.append(Part.makeSolid(mesh))
    import FreeCAD as App  # type: ignore[import-not-found]

    t0 = time.perf_counter()
    for _ in range(n):
        fused = shapes[0].fuse(shapes[1])
        TechDraw.projectToSVG(fused, App.Vector(1, 1, 1), "ShowHiddenLines")
    return {"drawings_per_s": n / (time.perf_counter() - t0)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=300, help="drawings per case")
    args = ap.parse_args()
    with contextlib.suppress(AttributeError, OSError):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core, as the target says
    rng = np.random.default_rng(0)
    cases = [(a, s, h) for a in ("plate_peg", "table") for s in (64, 128, 224) for h in (True, False)]
    rows = [bench_case(a, s, h, args.n, rng) for a, s, h in tqdm(cases, desc="render benchmark")]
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
    fc = bench_freecad(max(10, args.n // 10))
    if fc:
        ratio = next(r for r in target if r["assembly"] == "plate_peg")["drawings_per_s"] / fc["drawings_per_s"]
        print(f"FreeCAD TechDraw: {fc['drawings_per_s']:.1f} drawings/s; sketch2pose is {ratio:.0f}x faster")
    else:
        print("FreeCAD not installed: TechDraw comparison skipped (apt-get install freecad)")
    RESULTS.mkdir(exist_ok=True)
    out = {
        "cases": rows,
        "worst_224_hidden_per_s": worst,
        "freecad": fc,
        "cpu": platform.processor() or platform.machine(),
        "mujoco_gl": os.environ["MUJOCO_GL"],
    }
    (RESULTS / "render.json").write_text(json.dumps(out, indent=1))
    print(f"wrote {RESULTS / 'render.json'}")


if __name__ == "__main__":
    main()
