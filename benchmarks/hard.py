"""The hard benchmark (issue 23): manuals the repo draws of its hard assemblies (assets/hard/,
8-9 parts each, NIST task-board meshes and procedural parts, every mesh in a random frame),
solved step-wise and as a whole.

    python benchmarks/hard.py [--assemblies NAME ...] [--seeds 0 1 2 3 ...] [--size 448]
                              [--modes step whole] [--without turn hover tilt frames] [--quick]
                              [--keep DIR] [--out results/hard.json]

Per assembly and seed (all seeded): the whole assembly turned by 15-40 deg about a random axis
(redrawn until no part lies within 10 deg of a quarter turn of the world's axes: the other
parts' frames are already random, see scripts/make_hard_assets.py); each part that may hover
(insertion.yaml) drawn off its seat along its insertion axis with probability 1/2, by a
distance in its range (an exploded view; at least one part hovers and one sits); the view
tilted from the isometric by 5-20 deg about a random axis in the drawing plane; each step
drawn at --size px. Then:

- step-wise: one problem per step, every earlier part at its true pose;
- whole-manual: one problem, the solver carrying its own poses from step to step.

Seeds 0 to 3 by default: the solver's rules were worked out on the manuals of seeds 0 and 1
(TUNED_SEEDS), so seeds 2 and 3 are the held-out check (a summary row per seed and one for the
held-out seeds). Success is ADD-S < 0.1 d and < 0.02 d (d:
the part's diameter; geometry.poses.pose_errors).
Prints a table per mode and assembly (success, median errors, seconds per step and per
manual), and each step's hidden share (the fraction of the added part's drawn line length
that is hidden); writes the JSON (--out). --quick: one manual (bolted_channel, 8 parts),
128 px, step-wise, written to results/hard_quick.json unless --out is given. --without leaves
stressors out, as a control (each from its own seeded stream, so the others stay as they were):
`turn`, `hover`, `tilt`, and `frames` (each mesh turned into its assembled orientation, so every
part sits at the identity rotation, as the easy bundled manuals' parts do).

Targets of issue 23 (for later work on the solver; reported, not asserted): step-wise >= 95 %
within 0.1 d and >= 80 % within 0.02 d; whole manual >= 90 % of parts within 0.1 d; an 8-part
manual in <= 4 min at 448 px.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
import zlib
from dataclasses import dataclass, replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one thread, set before numpy loads
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np
import yaml
from scipy.optimize import linear_sum_assignment
from scipy.spatial.transform import Rotation

from sketch2pose import progress
from sketch2pose.cad.hard import HARD_DIR, quarter_turn_distance_deg
from sketch2pose.cad.library import Assembly, load_assembly_file
from sketch2pose.drawing.manual import write_manual
from sketch2pose.drawing.render import LineRenderer, LineStyle
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.camera import ISO_SCREEN_RIGHT, ISO_SCREEN_UP, ISO_VIEW_DIR, CameraSpec
from sketch2pose.geometry.poses import ADDS_STRICT, ADDS_SUCCESS, pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.solver.solve import SolverConfig, solve

ROOT = Path(__file__).resolve().parents[1]
TURN_DEG = (15.0, 40.0)  # whole-assembly turn [deg]
TILT_DEG = (5.0, 20.0)  # view tilt from the isometric [deg]
MIN_TURN_DEG = 10.0  # least angle of a part to a quarter turn of the world's axes [deg]
TUNED_SEEDS = (0, 1)  # the seeds whose manuals the solver's rules were worked out on
QUICK = {"assemblies": ["bolted_channel"], "seeds": [0], "size": 128, "modes": ["step"]}
TARGETS = {"step_adds_01": 0.95, "step_adds_002": 0.80, "whole_adds_01": 0.90, "manual_seconds_448": 240.0}


def flagged(row: dict) -> bool:
    """Whether the solver flagged a step: doubtful (its drawing does not explain the sketch),
    failed, or not determined by its drawing."""
    return row["status"] != "ok" or bool(row.get("undetermined"))


def hard_assemblies() -> list[str]:
    """Names of the hard assemblies (folders of assets/hard/ with an assembly.yaml)."""
    return sorted(f.parent.name for f in HARD_DIR.glob("*/assembly.yaml"))


@dataclass
class Manual:
    """One drawn manual of a hard assembly.

    Attributes:
        name, seed: the assembly and the seed.
        assembly: the assembly at its drawn poses (turned, hovering parts off their seats) [mm].
        camera: the tilted camera.
        turn_deg, tilt_deg: the whole-assembly turn and the view's tilt from the isometric [deg].
        hover_mm: part -> distance drawn off its seat [mm] (0: seated).
        hidden_share: part -> fraction of its drawn line length hidden in the step adding it.
        quarter_turn_deg: part -> least angle to a quarter turn of the world's or another part's frame [deg].
        paths: write_manual's files (problem, truth, sketches).
    """

    name: str
    seed: int
    assembly: Assembly
    camera: CameraSpec
    turn_deg: float
    tilt_deg: float
    hover_mm: dict[str, float]
    hidden_share: dict[str, float]
    quarter_turn_deg: dict[str, float]
    paths: dict[str, Path]


def turn_distances(assembly: Assembly, poses: dict[str, np.ndarray]) -> dict[str, float]:
    """Per part but the base: least angle [deg] to a quarter turn of the world's or another part's frame."""
    out = {}
    for p in assembly.parts[1:]:
        frames = [np.eye(3)] + [T[:3, :3] for n, T in poses.items() if n != p.name]
        S = p.symmetry.transforms(90)[:, :3, :3]
        out[p.name] = quarter_turn_distance_deg(poses[p.name][:3, :3], frames, S)
    return out


def tilted_camera(
    points: np.ndarray, rng: np.random.Generator, size: int, pad: float, tilt: bool = True
) -> tuple[CameraSpec, float]:
    """The isometric camera tilted by a seeded 5-20 deg (`tilt`; else 0) about a random axis in its
    drawing plane, its view box fitted to `points` [mm] plus `pad` [mm]; and the tilt [deg]."""
    phi = rng.uniform(0.0, 2.0 * np.pi)
    tilt = float(rng.uniform(*TILT_DEG)) if tilt else 0.0
    axis = np.cos(phi) * ISO_SCREEN_RIGHT + np.sin(phi) * ISO_SCREEN_UP
    R = Rotation.from_rotvec(np.radians(tilt) * axis).as_matrix()
    v, r = R @ ISO_VIEW_DIR, R @ ISO_SCREEN_RIGHT
    u = np.cross(v, r)  # view_dir = right x up
    x, y = points @ r, points @ u
    half = max(x.max() - x.min(), y.max() - y.min()) / 2.0 + pad
    centre = (x.max() + x.min()) / 2 * r + (y.max() + y.min()) / 2 * u + float((points @ v).mean()) * v
    axes = [tuple(float(c) for c in x) for x in (v, r, u)]
    cam = CameraSpec(*axes, float(2.0 * half / size * 1.1), (size, size), tuple(float(c) for c in centre))
    return cam, tilt


def hidden_shares(assembly: Assembly, camera: CameraSpec) -> dict[str, float]:
    """Per step's added part: the fraction of its drawn line pixels that are hidden (lines drawn
    1 px wide and undashed, so both kinds count by length), with the parts before it drawn."""
    style = LineStyle(visible_width_px=1, hidden_width_px=1, dash_on_px=1.0, dash_off_px=0.0)
    out = {}
    with Scene(list(assembly.parts), camera) as scene:
        scene.set_poses(assembly.assembled)
        renderer = LineRenderer(scene, style)
        for k, name in enumerate(assembly.steps[1:], start=1):
            d = renderer.draw(parts=assembly.steps[: k + 1], owners=True)
            mine = d.owners == k
            out[name] = float((mine & d.hidden).sum() / max(mine.sum(), 1))
    return out


STRESSORS = ("turn", "hover", "tilt", "frames")


def aligned(a: Assembly, out: Path) -> Assembly:
    """The assembly with each mesh turned into its assembled orientation (written under `out`):
    every part then sits at the identity rotation, as in the easy bundled manuals (the control)."""
    from sketch2pose.geometry.symmetry import Symmetry

    out.mkdir(parents=True, exist_ok=True)
    parts, poses = [], {}
    for p in a.parts:
        R = a.assembled[p.name][:3, :3]
        mesh = p.mesh.copy()
        mesh.vertices = mesh.vertices @ R.T
        mesh.export(out / f"{p.name}.stl")
        s = p.symmetry
        if s.kind != "none":
            s = Symmetry(s.kind, tuple(R @ np.asarray(s.axis)), tuple(R @ np.asarray(s.origin)), s.n)
        parts.append(replace(p, mesh=mesh, source=out / f"{p.name}.stl", symmetry=s))
        poses[p.name] = np.eye(4)
        poses[p.name][:3, 3] = a.assembled[p.name][:3, 3]
    return replace(a, parts=tuple(parts), assembled=poses)


def make_manual(name: str, seed: int, size: int, out: Path, without: tuple[str, ...] = ()) -> Manual:
    """Draw the seeded manual of hard assembly `name` at `size` px into `out`; `without` names
    stressors (STRESSORS) to leave out (a control: the others are drawn as with all of them)."""
    a = load_assembly_file(HARD_DIR / name / "assembly.yaml")
    if "frames" in without:
        a = aligned(a, out / "aligned_meshes")
    insertion = yaml.safe_load((HARD_DIR / name / "insertion.yaml").read_text())["parts"]
    rng_turn, rng_hover, rng_tilt = (np.random.default_rng([seed, zlib.crc32(name.encode()), i]) for i in range(3))
    centre = a.assembled_points().mean(axis=0)
    best = (0.0, 0.0, np.eye(3), {n: P.copy() for n, P in a.assembled.items()})
    for _ in range(0 if "turn" in without else 100):  # the first turn leaving every part MIN_TURN_DEG off the world's
        axis = rng_turn.normal(size=3)
        turn = float(rng_turn.uniform(*TURN_DEG))
        R = Rotation.from_rotvec(np.radians(turn) * axis / np.linalg.norm(axis)).as_matrix()
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, centre - R @ centre
        poses = {n: T @ P for n, P in a.assembled.items()}
        world = min(quarter_turn_distance_deg(poses[p.name][:3, :3], [np.eye(3)], p.symmetry.transforms(90)[:, :3, :3])
                    for p in a.parts[1:])  # fmt: skip
        if world > best[0] or best[1] == 0.0:
            best = (world, turn, R, poses)
        if world >= MIN_TURN_DEG:
            break
    _, turn, R, poses = best
    dist = turn_distances(a, poses)
    movable = [p.name for p in a.parts[1:] if insertion[p.name]["hover_mm"][1] > 0]
    chosen = [n for n in movable if rng_hover.random() < 0.5]
    if not chosen or len(chosen) == len(a.parts) - 1:  # at least one hovering and one seated part
        chosen = sorted(rng_hover.choice(movable, size=max(1, len(movable) // 2), replace=False).tolist())
    hover = {p.name: 0.0 for p in a.parts[1:]}
    for n in [] if "hover" in without else chosen:
        lo, hi = insertion[n]["hover_mm"]
        hover[n] = float(rng_hover.uniform(lo, hi))
        poses[n][:3, 3] += hover[n] * (R @ np.asarray(insertion[n]["out"], float))
    drawn = replace(a, assembled=poses)
    cam, tilt = tilted_camera(drawn.assembled_points(), rng_tilt, size, pad=0.05 * a.size, tilt="tilt" not in without)
    paths = write_manual(drawn, out, cam)
    return Manual(name, seed, drawn, cam, turn, tilt, hover, hidden_shares(drawn, cam), dist, paths)


def step_problems(manual: Manual) -> list[Path]:
    """One problem file per step beside the manual's: the parts before it at their true poses."""
    problem = json.loads(manual.paths["problem"].read_text())
    out = []
    for k, step in enumerate(problem["steps"]):
        p = json.loads(json.dumps(problem))
        for entry in p["parts"][: k + 1]:
            entry["pose"] = np.asarray(manual.assembly.assembled[entry["name"]]).tolist()
        p["steps"] = [step]
        path = manual.paths["problem"].with_name(f"step_{k + 1:02d}.json")
        path.write_text(json.dumps(p, indent=1))
        out.append(path)
    return out


def identical(assembly: Assembly, name: str) -> list[str]:
    """The parts of the assembly made from the same mesh file with the same symmetry as `name` (itself included)."""
    part = next(p for p in assembly.parts if p.name == name)
    return [p.name for p in assembly.parts if p.source == part.source and p.symmetry == part.symmetry]


def solve_rows(manual: Manual, mode: str, paths: list[Path], cfg: SolverConfig) -> list[dict]:
    """Solve each problem; one row per step with its errors against the truth."""
    truth = load_poses(manual.paths["truth"])
    cam = manual.camera
    rows = []
    for path in paths:
        t0 = time.perf_counter()
        problem = load_problem(path)
        result = solve(problem, cfg, progress=False)
        wall = time.perf_counter() - t0
        for s in result.steps:
            row = {"mode": mode, "assembly": manual.name, "seed": manual.seed, "part": s.part, "status": s.status}
            row.update({"step": manual.assembly.steps.index(s.part), "hover_mm": manual.hover_mm[s.part]})
            row.update({"hidden_share": manual.hidden_share[s.part], "seconds": s.seconds, "error": s.error})
            row["undetermined"] = s.undetermined
            row.update({"rung": s.rung, "rungs": s.rungs, "evidence": s.evidence.to_json() if s.evidence else None})
            row.update({"distance_px": s.distance_px, "depth_rule": s.depth_rule})
            row["problem_seconds"] = wall / len(result.steps)
            row["adds_ok"] = row["adds_ok_002"] = False
            if s.pose is not None:
                part = problem.part(s.part)
                e = pose_errors(s.pose, truth[s.part], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh,
                                view_dir=np.asarray(cam.view_dir), screen_right=np.asarray(cam.screen_right),
                                screen_up=np.asarray(cam.screen_up), units_per_px=cam.units_per_px)  # fmt: skip
                row.update(e.as_dict())
                row["adds_ok"] = e.within()
                row["adds_ok_002"] = e.within(ADDS_STRICT)
                row["pose"] = np.asarray(s.pose).tolist()
            rows.append(row)
        interchangeable(manual, problem, truth, rows[len(rows) - len(result.steps) :], mode)
    return rows


def interchangeable(manual: Manual, problem, truth: dict, rows: list[dict], mode: str) -> None:
    """Set each row's `adds_ok_any`: success with identical parts (one mesh, one symmetry)
    interchangeable, as they are in the product (two nuts swapped between two bolts make the same
    assembly). Step-wise, the part may take the truth of any part of its kind not placed before
    it (those are at their truths); a whole manual's parts of a kind take their kind's truths by
    the assignment that places the most within ADD-S 0.1 d (ties: the least ADD-S), which the
    parts' own names are one of."""
    order = manual.assembly.steps
    by_part = {r["part"]: r for r in rows if "pose" in r}
    for r in rows:
        r["adds_ok_any"] = r["adds_ok"]
    groups = {tuple(identical(manual.assembly, name)) for name in by_part}
    for group in groups:
        solved = [n for n in group if n in by_part]
        if len(group) < 2 or not solved:
            continue
        part = problem.part(solved[0])
        cost = np.zeros((len(solved), len(group)))
        for i, n in enumerate(solved):
            held = set(order[: order.index(n)]) if mode == "step-wise" else set()
            for j, m in enumerate(group):
                adds = pose_errors(
                    np.asarray(by_part[n]["pose"]), truth[m], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh
                ).adds
                ok = adds < ADDS_SUCCESS * by_part[n]["diameter"]
                cost[i, j] = np.inf if m in held else (0.0 if ok else 1.0) + 1e-9 * adds
        if mode == "step-wise":  # each step its own problem: its part alone picks among the free truths
            for i, n in enumerate(solved):
                by_part[n]["adds_ok_any"] = bool(cost[i].min() < 1.0)
            continue
        rows_i, cols_j = linear_sum_assignment(cost)
        for i, j in zip(rows_i, cols_j, strict=True):
            by_part[solved[i]]["adds_ok_any"] = bool(cost[i, j] < 1.0)
            by_part[solved[i]]["matched"] = group[j]


def summarise(rows: list[dict]) -> dict:
    """Per mode and assembly, per seed where there are several, and over all: success at 0.1 d and 0.02 d (all, seated, hovering),
    median errors, median seconds per step, seconds per manual."""

    def med(rs: list[dict], key: str) -> float:
        v = [r[key] for r in rs if key in r and np.isfinite(r[key])]
        return float(np.median(v)) if v else float("nan")

    out = {}
    for mode in [m for m in ("step-wise", "whole-manual") if any(r["mode"] == m for r in rows)]:
        seeds = sorted({r["seed"] for r in rows})
        held = [k for k in seeds if k not in TUNED_SEEDS]
        groups = [*sorted({r["assembly"] for r in rows}), *(f"seed {k}" for k in seeds if len(seeds) > 1)]
        groups += ["held out"] if held and len(seeds) > 1 else []
        for group in [*groups, "all"]:
            rs = [r for r in rows if r["mode"] == mode and group in ("all", r["assembly"], f"seed {r['seed']}")]
            rs = rs if group != "held out" else [r for r in rows if r["mode"] == mode and r["seed"] in held]
            if not rs:
                continue
            seated, hovering = [r for r in rs if r["hover_mm"] == 0], [r for r in rs if r["hover_mm"] > 0]
            manuals = {(r["assembly"], r["seed"]) for r in rs}
            out[f"{mode} | {group}"] = {
                "parts": len(rs),
                "manuals": len(manuals),
                "success_adds": float(np.mean([r["adds_ok"] for r in rs])),
                "success_adds_002": float(np.mean([r["adds_ok_002"] for r in rs])),
                # ...with ADD-S to the truth's nearest vertex, not its surface (pose_errors)
                "success_adds_002_vertices": float(
                    np.mean([r.get("adds_vertices", np.inf) < 0.02 * r.get("diameter", 0.0) for r in rs])
                ),
                # ...with identical parts interchangeable (solve_rows)
                "success_adds_any": float(np.mean([r.get("adds_ok_any", r["adds_ok"]) for r in rs])),
                "success_seated": float(np.mean([r["adds_ok"] for r in seated])) if seated else float("nan"),
                "success_hovering": float(np.mean([r["adds_ok"] for r in hovering])) if hovering else float("nan"),
                "failed_steps": sum(r["status"] == "failed" for r in rs),
                "doubtful_steps": sum(r["status"] == "doubtful" for r in rs),
                "median_rotation_deg": med(rs, "rotation_deg"),
                "median_in_plane": med(rs, "translation_in_plane"),
                "median_along_view": med(rs, "translation_along_view"),
                "median_seconds_per_step": med(rs, "seconds"),
                "seconds_per_manual": float(sum(r["problem_seconds"] for r in rs) / len(manuals)),
                "median_hidden_share": med(rs, "hidden_share"),
                # The solver's own doubt: steps it flagged as not determined by the drawing, and
                # the misses (ADD-S >= 0.1 d) it did not flag (silent guesses).
                "flagged": int(sum(flagged(r) for r in rs)),
                "silent_misses": int(sum(not r["adds_ok"] and not flagged(r) for r in rs)),
                "flagged_right": int(sum(r["adds_ok"] and flagged(r) for r in rs)),
            }
    return out


def print_summary(summary: dict, size: int) -> None:
    print(f"\nhard benchmark at {size} px (success: ADD-S < 0.1 d / < 0.02 d / < 0.02 d to the nearest vertex, not the surface /")
    print("< 0.1 d with identical parts interchangeable; errors in mm, medians)")
    head = (
        "mode | assembly".ljust(30)
        + " parts  <.1d  <.02d  (vert)  any  seated  hover  failed  rot[deg]  plane  along  s/step  s/manual"
        + "  hidden  flagged  silent"
    )
    print(head)
    for k, v in summary.items():
        print(
            f"{k:30s} {v['parts']:5d}  {v['success_adds']:4.2f}  {v['success_adds_002']:5.2f}"
            f"  {v['success_adds_002_vertices']:6.2f}  {v['success_adds_any']:4.2f}"
            f"  {v['success_seated']:6.2f}"
            f"  {v['success_hovering']:5.2f}  {v['failed_steps']:6d}  {v['median_rotation_deg']:8.2f}"
            f"  {v['median_in_plane']:5.2f}"
            f"  {v['median_along_view']:5.2f}  {v['median_seconds_per_step']:6.1f}  {v['seconds_per_manual']:8.1f}"
            f"  {v['median_hidden_share']:6.2f}  {v['flagged']:7d}  {v['silent_misses']:6d}"
        )
    print(
        f"targets: step-wise >= {TARGETS['step_adds_01']:.0%} < 0.1 d and >= {TARGETS['step_adds_002']:.0%} < 0.02 d; "
        f"whole manual >= {TARGETS['whole_adds_01']:.0%} < 0.1 d; "
        f"an 8-part manual <= {TARGETS['manual_seconds_448']:.0f} s at 448 px"
    )


def run(args: argparse.Namespace, work: Path) -> dict:
    """Draw and solve every manual; the report (config, manuals, summary, rows)."""
    cfg = SolverConfig()
    cfg = cfg if args.grid is None else replace(cfg, grid=args.grid)
    cfg = cfg if args.mates is None else replace(cfg, mates=args.mates)
    rows, manuals = [], []
    for name in args.assemblies:
        for seed in args.seeds:
            t0 = time.perf_counter()
            m = make_manual(name, seed, args.size, work / f"{name}_seed{seed}", tuple(args.without))
            info = {"assembly": name, "seed": seed, "parts": len(m.assembly.parts), "turn_deg": m.turn_deg}
            info.update({"tilt_deg": m.tilt_deg, "hover_mm": m.hover_mm, "hidden_share": m.hidden_share})
            info.update({"quarter_turn_deg": m.quarter_turn_deg, "draw_seconds": time.perf_counter() - t0})
            info["camera"] = m.camera.to_dict()
            manuals.append(info)
            print(f"{name} seed {seed}: turned {m.turn_deg:.1f} deg, view tilted {m.tilt_deg:.1f} deg, "
                  f"{sum(d > 0 for d in m.hover_mm.values())} of {len(m.hover_mm)} parts hovering", flush=True)  # fmt: skip
            first = len(rows)
            if "step" in args.modes:
                rows += solve_rows(m, "step-wise", step_problems(m), cfg)
            if "whole" in args.modes:
                rows += solve_rows(m, "whole-manual", [m.paths["problem"]], cfg)
            for r in rows[first:]:
                print(f"  {r['mode']:12s} {r['part']:22s} {r['status']:6s} ADD-S {r.get('adds', np.nan):7.2f} mm "
                      f"(d {r.get('diameter', np.nan):5.1f}) rot {r.get('rotation_deg', np.nan):6.1f} deg "
                      f"hover {r['hover_mm']:4.1f} hidden {r['hidden_share']:.2f} {r['seconds']:5.1f} s", flush=True)  # fmt: skip
    config = {"assemblies": args.assemblies, "seeds": args.seeds, "size": args.size, "modes": args.modes}
    config["without"] = list(args.without)
    config.update({"method": cfg.method, "refiner": cfg.refiner, "grid": cfg.grid, "mates": cfg.mates, "threads": 1})
    config.update({"quick": args.quick, "targets": TARGETS})
    return {"config": config, "manuals": manuals, "summary": summarise(rows), "rows": rows}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--assemblies", nargs="+", default=None, help="hard assemblies (default: all of assets/hard/)")
    ap.add_argument("--seeds", "--seed", nargs="+", type=int, default=None, help="manual seeds (default: 0 1 2 3)")
    ap.add_argument("--size", type=int, default=None, help="drawing size [px] (default 448)")
    ap.add_argument("--grid", type=int, default=None, help="the solver's SO(3) grid of coarse orientations (SolverConfig.grid)")
    ap.add_argument("--mates", type=int, default=None, help="the solver's mate starts (SolverConfig.mates; 0: none)")
    ap.add_argument("--modes", nargs="+", choices=("step", "whole"), default=None, help="default: step whole")
    ap.add_argument("--without", nargs="+", choices=STRESSORS, default=[], help="a control: leave these stressors out")
    ap.add_argument("--quick", action="store_true", help="one 8-part manual at 128 px, step-wise (the test's subset)")
    ap.add_argument("--keep", type=Path, help="keep the drawn manuals and problems in this folder")
    ap.add_argument("--out", type=Path, default=None, help="default: results/hard.json (--quick: results/hard_quick.json)")
    progress.add_arguments(ap)
    args = ap.parse_args(argv)
    progress.start("benchmarks/hard.py", args, argv, at_exit=True)
    full = {"assemblies": hard_assemblies(), "seeds": [0, 1, 2, 3], "size": 448, "modes": ["step", "whole"]}
    base = QUICK if args.quick else full
    for key, value in base.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    unknown = sorted(set(args.assemblies) - set(hard_assemblies()))
    if unknown:
        raise SystemExit(f"unknown hard assembly {', '.join(unknown)}; valid choices: {', '.join(hard_assemblies())}")
    out = args.out or ROOT / "results" / ("hard_quick.json" if args.quick else "hard.json")
    import torch

    torch.set_num_threads(1)
    if args.keep:
        args.keep.mkdir(parents=True, exist_ok=True)
        report = run(args, args.keep)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            report = run(args, Path(tmp))
    print_summary(report["summary"], args.size)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1, default=float))
    print(f"wrote {out}")
    return report


if __name__ == "__main__":
    main()
