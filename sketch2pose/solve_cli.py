"""The `sketch2pose solve` command: one problem, or a folder / glob of them on Ray."""

from __future__ import annotations

import argparse
from pathlib import Path

from sketch2pose.errors import Sketch2PoseError


def problem_inputs(problem) -> list[Path]:
    """Every file a problem reads: the problem file, its meshes and its sketches."""
    return [problem.path, *(p.source for p in problem.parts if p.source is not None), *(s.sketch for s in problem.steps)]


def cmd_solve(args: argparse.Namespace) -> int:
    from sketch2pose.export import export_files, write_exports
    from sketch2pose.outputs import Outputs
    from sketch2pose.problem import load_poses, load_problem
    from sketch2pose.solver.solve import SolverConfig, solve, write_result

    if Path(args.problem).is_dir() or any(c in args.problem for c in "*?[") or args.workers > 1 or args.address:
        return cmd_solve_many(args, SolverConfig)
    # The output is checked against the files named on the command line first (a second, not
    # after reading meshes), then against every file the problem reads.
    Outputs("solve", [args.problem, args.truth, args.model], force=args.force).claim(Path(args.out))
    problem = load_problem(args.problem)
    kw = {"method": args.method, "refiner": args.refiner, "seed": args.seed, "agent_lookahead": args.lookahead, "grid": args.grid}
    if args.ladder is not None:
        kw["ladder"] = tuple(args.ladder)
    if args.model:
        if args.method == "refine":
            raise Sketch2PoseError(
                f"--model {args.model} names an agent, but --method refine uses none; add --method agent+refine"
            )
        kw["model"] = Path(args.model)
    config = SolverConfig(**kw)
    truth = load_poses(args.truth) if args.truth else None
    outputs = Outputs("solve", [*problem_inputs(problem), args.truth, args.model], force=args.force)
    out = outputs.claim(Path(args.out))
    for k in range(len(problem.steps)):
        outputs.claim(out.parent / f"{out.stem}_overlay_step_{k:02d}.png")
    for g in problem.subassemblies:
        for k in range(len(g.steps)):
            outputs.claim(out.parent / f"{out.stem}_overlay_{g.name}_step_{k:02d}.png")
    cad = not args.no_export
    for path in export_files(out, cad):
        outputs.claim(path)
    result = solve(problem, config)
    images: list[dict] = []
    write_result(result, problem, out, images=images)
    written = write_exports(problem, result, out, images, cad=cad)
    outputs.record()
    for s in result.steps:
        print(
            f"step {s.index} {s.part}: {s.status} agent steps {s.agent_steps}, renders {s.renders}, "
            f"distance {s.distance_px:.3f} px, {s.seconds:.1f} s, depth: {s.depth_rule}" + (f" ({s.error})" if s.error else "")
        )
    for note in result.notes:
        print(f"note: {note}")
    if args.truth:
        cameras = {s.part: s.camera for s in result.steps if s.camera is not None}
        print_errors(problem, result.poses, truth, cameras)
    print(f"wrote {out}, " + ", ".join(str(p) for p in written.values()))
    every = len(problem.steps) + sum(len(g.steps) for g in problem.subassemblies)
    return 0 if all(s.status == "ok" for s in result.steps) and len(result.steps) == every else 1


def cmd_solve_many(args: argparse.Namespace, config) -> int:
    from sketch2pose.distributed import Pool
    from sketch2pose.solver.batch import WARM_MODULES, solve_many, summary_markdown

    if args.truth or args.model:
        raise Sketch2PoseError("a folder or glob of problems takes no --truth or --model: NAME.truth.json beside each is used")
    kw = {"method": args.method, "refiner": args.refiner, "seed": args.seed, "agent_lookahead": args.lookahead, "grid": args.grid}
    cfg = config(**kw, **({} if args.ladder is None else {"ladder": tuple(args.ladder)}))
    rows, info = solve_many(
        args.problem,
        Path(args.out),
        cfg,
        Pool(args.workers, args.address, warm=WARM_MODULES),
        force=args.force,
        cad=not args.no_export,
    )
    print(summary_markdown(rows, info), end="")
    print(f"wrote {Path(args.out) / 'summary.md'} and a folder per problem under {args.out}")
    return 0 if all(r["status"] == "ok" for r in rows) else 1


def print_errors(problem, found: dict, truth: dict, cameras: dict | None = None) -> list[dict]:
    """Print and return each found part's errors against `truth`; MSPD in the pixels of the
    part's step camera (`cameras`: part name -> camera; default the problem's)."""
    import numpy as np

    from sketch2pose.geometry.poses import ADDS_SUCCESS, pose_errors
    from sketch2pose.solver.instances import match_truth

    rows = []
    match = match_truth(problem, found, truth)  # identical parts of one step: scored by the best assignment
    truth = {n: truth[match[n]] for n in found if match[n] in truth}
    for name, T in found.items():
        if name not in truth:
            continue
        cam = (cameras or {}).get(name, problem.camera)
        part = problem.part(name)
        e = pose_errors(
            T, truth[name], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh,
            view_dir=np.asarray(cam.view_dir), screen_right=np.asarray(cam.screen_right),
            screen_up=np.asarray(cam.screen_up), units_per_px=cam.units_per_px,
        )  # fmt: skip
        row = {"part": name, **e.as_dict(), "adds_ok": e.within(), "scored_as": match[name]}
        rows.append(row)
        print(
            f"{name}: rotation {e.rotation_deg:.2f} deg, plane {e.translation_in_plane:.2f}, along view_dir "
            f"{e.translation_along_view:.2f} {problem.units}, MSPD {e.mspd_px:.2f} px, MSSD {e.mssd:.2f}, "
            f"ADD-S {e.adds:.2f} ({'<' if row['adds_ok'] else '>='} {ADDS_SUCCESS} d = {ADDS_SUCCESS * e.diameter:.2f})"
        )
    return rows
