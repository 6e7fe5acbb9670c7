"""Make tests/data/freecad_pairs: part pairs (and one triple) modelled with FreeCAD's Part workbench,
goal poses of the moved part checked for interference with FreeCAD booleans, drawn by TechDraw's exact
hidden-line projection, with problem files, truth files and a manifest for benchmarks/freecad_pairs.py.

    .venv/bin/python scripts/make_freecad_pairs.py [--out tests/data/freecad_pairs] [--seed 0] [--force]
                                                  [--only PAIR ...]

The shapes are in scripts/freecad_shapes.py, the projection, camera and rasteriser in
scripts/freecad_draw.py. Per pair: each part as STEP and STL (local origin at its bounding-box
centre); six goals of the moved part (the base at identity): seated, exploded along the insertion
axis by 0.5 and 1.2 part sizes (bounding-box diagonals), lifted 4-10 % of a size, tilted 8-20 deg
off its axis (and lifted until clear), off-axis (shifted 0.3-0.8 sizes sideways, lifted 0.1-0.4,
spun freely); spins about the seat's axis drawn from what the seat allows. A goal whose part
interpenetrates a placed one (FreeCAD common volume over 1e-6 of the part's volume, at least
0.001 mm^3) is drawn again (tilted: lifted further). Each goal at 224 and 448 px, with and without
hidden lines; each as a problem with STL parts and one with STEP parts. The triple (base, shaft,
collar) has goals of the shaft (base placed), of the collar (base and seated shaft placed) and
two-step problems (shaft goal k, then collar goal k relative to it). The split by pair into
"tuned" and "held_out" is drawn under --seed within each shape class (round, prismatic).
Deterministic under --seed (the STEP files' timestamps are fixed).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import time
import zlib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import freecad_draw as fd  # noqa: E402
import freecad_shapes as fs  # noqa: E402
from freecad_readme import write_readme  # noqa: E402

KINDS = ("seated", "exploded_near", "exploded_far", "lifted", "tilted", "off_axis")
SIZES = (224, 448)
EXPLODE = {"exploded_near": 0.5, "exploded_far": 1.2}
MAX_TRIES = 60


def trans(t) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = t
    return T


def rot_about(axis, deg: float, point) -> np.ndarray:
    """Rotation by deg about the line through `point` along `axis` (4x4)."""
    from scipy.spatial.transform import Rotation

    a = np.asarray(axis, float)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.radians(deg) * a / np.linalg.norm(a)).as_matrix()
    return trans(point) @ T @ trans(-np.asarray(point, float))


def perpendicular(u: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random unit vector at right angles to u."""
    a = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(u, a)
    phi = rng.uniform(0, 2 * np.pi)
    return np.cos(phi) * a + np.sin(phi) * b


class Piece:
    """One part in its local frame (origin at its bounding-box centre) and its seated pose in the world."""

    def __init__(self, name: str, shape, c_base: np.ndarray, symmetry: dict):
        bb = shape.BoundBox
        self.centre = np.array([bb.Center.x, bb.Center.y, bb.Center.z])
        self.name, self.shape = name, shape.copy()
        self.shape.translate(fs.V(*(-self.centre)))
        self.seated = trans(self.centre - c_base)
        self.size = float(np.linalg.norm([bb.XLength, bb.YLength, bb.ZLength]))
        self.volume = float(shape.Volume)
        self.symmetry = {**symmetry, "origin": (np.asarray(symmetry["origin"]) - self.centre).round(9).tolist()}

    def export(self, folder: Path) -> dict:
        import trimesh
        from MeshPart import meshFromShape

        folder.mkdir(parents=True, exist_ok=True)
        step = folder / f"{self.name}.step"
        self.shape.exportStep(str(step))
        text = re.sub(r"'\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d'", "'2000-01-01T00:00:00'", step.read_text())
        step.write_text(text)
        m = meshFromShape(Shape=self.shape, LinearDeflection=0.05, AngularDeflection=0.2, Relative=False)
        pts, tris = m.Topology
        mesh = trimesh.Trimesh(np.array([(p.x, p.y, p.z) for p in pts]), np.array(tris), process=True)
        if not mesh.is_watertight:
            raise SystemExit(f"{self.name}: the STL mesh is not watertight")
        mesh.export(folder / f"{self.name}.stl")
        return {
            "step": f"parts/{self.name}.step",
            "stl": f"parts/{self.name}.stl",
            "triangles": len(mesh.faces),
            "size_mm": self.size,
            "volume_mm3": self.volume,
            "symmetry": self.symmetry,
        }


def interference(mods, part: Piece, T: np.ndarray, placed: list[tuple[Piece, np.ndarray]]) -> float:
    """The common volume [mm^3] of `part` at T with the placed parts (FreeCAD booleans)."""
    App = mods[0]
    a = fd.posed(App, part.shape, T)
    return float(sum(a.common(fd.posed(App, p.shape, Tp)).Volume for p, Tp in placed))


def lift_clear(mods, part: Piece, T: np.ndarray, u: np.ndarray, lift: float, placed, tol: float):
    """T lifted along u from `lift` in steps of 0.02 part sizes until it interpenetrates nothing (at most
    2 sizes further); the pose, the lift [mm] and the number of steps taken."""
    for k in range(101):
        L = lift + 0.02 * k * part.size
        if interference(mods, part, trans(L * u) @ T, placed) <= tol:
            break
    return trans(L * u) @ T, float(L), k


def sample_goal(mods, kind, rng, part: Piece, spec: fs.Moved, c_base, placed, F=None) -> tuple[np.ndarray, dict]:
    """A goal pose of `part` of the given kind, not interpenetrating the placed parts; and how it was made.
    F: a motion of the seat (the triple's two-step goals: the collar's seat moves with its shaft)."""
    F = np.eye(4) if F is None else F
    u = F[:3, :3] @ np.asarray(spec.axis, float)
    u /= np.linalg.norm(u)
    pivot = (F @ np.r_[np.asarray(spec.pivot, float) - c_base, 1.0])[:3]
    tol = max(1e-3, 1e-6 * part.volume)
    s = part.size
    info: dict = {"kind": kind, "size_mm": s, "rejected": 0}
    for _ in range(MAX_TRIES):
        if spec.spins[0] == "uniform" or kind == "off_axis":
            lo, hi = spec.spins[1:] if spec.spins[0] == "uniform" else (0.0, 360.0)
            spin = float(rng.uniform(lo, hi))
        else:
            spin = float(rng.choice(spec.spins[1]))
        slide = 0.0
        if spec.slide is not None:
            slide = float(rng.uniform(spec.slide[1], spec.slide[2]))
        seat = trans(slide * (F[:3, :3] @ np.asarray(spec.slide[0], float)) if spec.slide else 0.0)
        T_seat = seat @ rot_about(u, spin, pivot) @ F @ part.seated
        info.update({"spin_deg": spin, "slide_mm": slide})
        centre = T_seat[:3, 3]
        if kind == "seated":
            T = T_seat
        elif kind in EXPLODE:
            T = trans(EXPLODE[kind] * s * u) @ T_seat
            info["lift_mm"] = EXPLODE[kind] * s
        elif kind == "lifted":
            info["lift_mm"] = float(rng.uniform(0.04, 0.10) * s)
            T = trans(info["lift_mm"] * u) @ T_seat
        elif kind == "tilted":
            axis, tilt = perpendicular(u, rng), float(rng.uniform(8.0, 20.0))
            info.update({"tilt_deg": tilt, "tilt_axis": axis.round(9).tolist()})
            T, info["lift_mm"], info["lift_steps"] = lift_clear(
                mods, part, rot_about(axis, tilt, centre) @ T_seat, u, 0.0, placed, tol
            )
        else:  # off_axis: lifted further (in steps of 0.02 sizes) where the sampled lift is not clear
            w = perpendicular(u, rng)
            shift, lift = float(rng.uniform(0.3, 0.8) * s), float(rng.uniform(0.1, 0.4) * s)
            info.update({"shift_mm": shift, "shift_dir": w.round(9).tolist(), "lift_sampled_mm": lift})
            T, info["lift_mm"], info["lift_steps"] = lift_clear(mods, part, trans(shift * w) @ T_seat, u, lift, placed, tol)
        vol = interference(mods, part, T, placed)
        if vol <= tol:
            info["interference_mm3"] = vol
            return T, info
        info["rejected"] += 1
    raise SystemExit(f"{part.name}: no {kind} goal free of interference in {MAX_TRIES} tries")


def split_pairs(specs: dict, seed: int) -> dict[str, str]:
    """Half the pairs of each shape class "tuned", the rest "held_out", drawn under the seed."""
    rng = np.random.default_rng([seed, 7])
    out = {}
    for klass in ("round", "prismatic"):
        names = sorted(n for n, s in specs.items() if s.klass == klass)
        order = rng.permutation(len(names))
        for i, k in enumerate(order):
            out[names[k]] = "tuned" if i < (len(names) + 1) // 2 else "held_out"
    return out


def make_pair(mods, spec: fs.PairSpec, seed: int, out: Path, split: str) -> tuple[dict, list[dict]]:
    """Model, pose, draw and write one pair; its manifest entry and its problems."""
    d = out / spec.name
    c = spec.base_shape.BoundBox.Center
    c_base = np.array([c.x, c.y, c.z])
    base = Piece(spec.base, spec.base_shape, c_base, spec.base_symmetry)
    moved = [Piece(m.name, m.shape, c_base, m.symmetry) for m in spec.moved]
    parts_info = {p.name: p.export(d / "parts") for p in [base, *moved]}
    eye = np.eye(4)
    goals = {}  # goal id -> (stage, kind, {part: pose} drawn, [unknown parts in step order], info)

    def rng_for(stage: int, kind: str) -> np.random.Generator:
        return np.random.default_rng([seed, zlib.crc32(spec.name.encode()), stage, KINDS.index(kind)])

    if len(moved) == 1:
        for kind in KINDS:
            T, info = sample_goal(mods, kind, rng_for(0, kind), moved[0], spec.moved[0], c_base, [(base, eye)])
            goals[kind] = ("single", kind, {base.name: eye, moved[0].name: T}, [moved[0].name], info)
    else:  # the triple: shaft goals, collar goals on the seated shaft, two-step goals
        (shaft, collar), (s_spec, c_spec) = moved, spec.moved
        shaft_T = {}
        for kind in KINDS:
            T, info = sample_goal(mods, kind, rng_for(0, kind), shaft, s_spec, c_base, [(base, eye)])
            shaft_T[kind] = T
            goals[f"{shaft.name}_{kind}"] = (shaft.name, kind, {base.name: eye, shaft.name: T}, [shaft.name], info)
        T_s = shaft_T["seated"]
        for stage, name in ((1, collar.name), (2, "both")):
            for kind in KINDS:
                Ts = T_s if stage == 1 else shaft_T[kind]
                F = Ts @ np.linalg.inv(shaft.seated)
                T, info = sample_goal(mods, kind, rng_for(stage, kind), collar, c_spec, c_base, [(base, eye), (shaft, Ts)], F)
                unknown = [collar.name] if stage == 1 else [shaft.name, collar.name]
                goals[f"{name}_{kind}"] = (name, kind, {base.name: eye, shaft.name: Ts, collar.name: T}, unknown, info)

    # -- project every goal's drawing, frame the camera -------------------------------------
    shapes = {p.name: p.shape for p in [base, *moved]}
    drawn = {g: fd.project(mods, [shapes[n] for n in poses], list(poses.values())) for g, (_, _, poses, _, _) in goals.items()}
    boxes = {g: fd.extent(v + h) for g, (v, h) in drawn.items()}
    union = np.r_[np.min([b[:2] for b in boxes.values()], axis=0), np.max([b[2:] for b in boxes.values()], axis=0)]
    seated_goal = "seated" if "seated" in goals else f"{moved[-1].name}_seated"
    cam = fd.frame(boxes[seated_goal], union)
    fill = {g: float(np.ptp(b.reshape(2, 2), axis=0).max() / (224 * cam["units_per_px"])) for g, b in boxes.items()}

    # -- write sketches, truths, problems -----------------------------------------------------
    problems = []
    for g, (stage, kind, poses, unknown, info) in goals.items():
        truth = {
            "poses": {n: poses[n].round(12).tolist() for n in unknown},
            "goal": {**info, "id": f"{spec.name}/{g}"},
            "symmetry": {n: parts_info[n]["symmetry"] for n in unknown},
        }
        (d / "problems").mkdir(parents=True, exist_ok=True)
        (d / "problems" / f"{g}.truth.json").write_text(json.dumps(truth, indent=1))
        for size in SIZES:
            camera = fd.resized(cam, size)
            for hidden in (True, False):
                tag = f"{size}_{'hidden' if hidden else 'visible'}"
                fd.write_png(fd.draw(*drawn[g], camera, hidden), d / "sketches" / f"{g}_{tag}.png")
                # The triple's two-step problem: step 0 is the shaft goal of the same kind, step 1 this one.
                sketches = [f"{shaft.name}_{kind}_{tag}.png", f"{g}_{tag}.png"] if stage == "both" else [f"{g}_{tag}.png"]
                for fmt in ("stl", "step"):
                    entries = []
                    for n, T in poses.items():
                        e = {"name": n, "mesh": f"../{parts_info[n][fmt]}"}
                        if n not in unknown:
                            e["pose"] = T.round(12).tolist()
                        entries.append(e)
                    problem = {
                        "units": "mm",
                        "name": f"{spec.name}/{g}_{tag}_{fmt}",
                        "description": f"{spec.description}; goal {kind} ({stage}), {size} px, "
                        f"{'with' if hidden else 'without'} hidden lines, {fmt.upper()} parts",
                        "camera": camera,
                        "parts": entries,
                        "steps": [{"sketch": f"../sketches/{s}", "adds": n} for s, n in zip(sketches, unknown)],
                    }
                    path = d / "problems" / f"{g}_{tag}_{fmt}.json"
                    path.write_text(json.dumps(problem, indent=1))
                    problems.append(
                        {
                            "id": problem["name"],
                            "problem": str(path.relative_to(out)),
                            "pair": spec.name,
                            "stage": stage,
                            "goal": g,
                            "kind": kind,
                            "size": size,
                            "hidden": hidden,
                            "parts_format": fmt,
                            "class": spec.klass,
                            "split": split,
                            "moved": unknown,
                            "truth": f"{spec.name}/problems/{g}.truth.json",
                            "sketches": [f"{spec.name}/sketches/{s}" for s in sketches],
                        }
                    )
    entry = {
        "class": spec.klass,
        "split": split,
        "description": spec.description,
        "base": base.name,
        "moved": [p.name for p in moved],
        "parts": parts_info,
        "camera_224": cam,
        "camera_448": fd.resized(cam, 448),
        "fill_of_image": fill,
        "goals": {g: {**v[4], "stage": v[0]} for g, v in goals.items()},
    }
    return entry, problems


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "tests" / "data" / "freecad_pairs")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--force", action="store_true", help="replace an existing output folder")
    ap.add_argument("--only", nargs="+", choices=sorted(fs.PAIRS), help="these pairs only")
    args = ap.parse_args(argv)
    if args.out.exists() and any(args.out.iterdir()):
        if not args.force:
            raise SystemExit(f"{args.out} exists; pass --force to replace it")
        shutil.rmtree(args.out)
    mods = fd.freecad()
    fs.use(mods[0], mods[1])
    t0 = time.perf_counter()
    specs = {name: f() for name, f in fs.PAIRS.items()}
    splits = split_pairs(specs, args.seed)
    pairs, problems = {}, []
    for name in args.only or list(specs):
        t = time.perf_counter()
        pairs[name], rows = make_pair(mods, specs[name], args.seed, args.out, splits[name])
        problems += rows
        print(
            f"{name:22s} {specs[name].klass:9s} {splits[name]:8s} {len(rows):4d} problems  {time.perf_counter() - t:5.1f} s",
            flush=True,
        )
    App, Part = mods[0], mods[1]
    manifest = {
        "made_by": " ".join([".venv/bin/python scripts/make_freecad_pairs.py", *(sys.argv[1:] if argv is None else argv)]),
        "seed": args.seed,
        "freecad": ".".join(App.Version()[:3]),
        "occ": Part.OCC_VERSION,
        "kinds": list(KINDS),
        "sizes": list(SIZES),
        "style": fd.STYLE,
        "split": {s: sorted(n for n in pairs if splits[n] == s) for s in ("tuned", "held_out")},
        "pairs": pairs,
        "problems": problems,
    }
    (args.out / "manifest.json").write_text(json.dumps(manifest, indent=1))
    write_readme(args.out, manifest)
    print(f"wrote {len(problems)} problems of {len(pairs)} pairs to {args.out} in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
