"""The `sketch2pose` command line."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from sketch2pose.errors import Sketch2PoseError
from sketch2pose.solve_cli import cmd_solve, problem_inputs

if TYPE_CHECKING:
    import numpy as np

log = logging.getLogger("sketch2pose")
FORCE_HELP = "replace existing files in the output that this command did not write (inputs are never replaced)"


def _write_rgb(path: Path, rgb: np.ndarray) -> None:
    import cv2

    cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))


def _is_problem(target: str) -> bool:
    p = Path(target)
    if p.suffix.lower() not in (".json", ".yaml", ".yml") or not p.is_file():
        return False
    if p.name == "assembly.yaml":
        return False
    try:
        import yaml

        data = json.loads(p.read_text()) if p.suffix.lower() == ".json" else yaml.safe_load(p.read_text())
    except Exception:
        return True  # let the problem reader report what is wrong with it
    return isinstance(data, dict) and "steps" in data


def _overlay_with(path: str, drawing_lines: np.ndarray, out: Path, name: str) -> Path:
    from sketch2pose.drawing.sketch import load_sketch
    from sketch2pose.drawing.viz import overlay
    from sketch2pose.geometry.camera import CameraSpec

    h, w = drawing_lines.shape
    other = load_sketch(path, CameraSpec(image_size=(w, h)))  # an SVG is rasterised at the drawing's size
    target = out / name
    _write_rgb(target, overlay(other.lines, drawing_lines))
    return target


def cmd_render(args: argparse.Namespace) -> int:
    import cv2

    from sketch2pose.drawing.render import LineRenderer
    from sketch2pose.drawing.viz import overlay
    from sketch2pose.outputs import Outputs

    out = Path(args.out)
    written: list[Path] = []
    if _is_problem(args.target):
        from sketch2pose.problem import load_poses, load_problem

        problem = load_problem(args.target)
        if problem.subassemblies:
            raise Sketch2PoseError(
                f"{args.target} has subassemblies ({', '.join(g.name for g in problem.subassemblies)}); render draws problems "
                "without them: solve it, and the solve's overlays show every step"
            )
        outputs = Outputs("render", [*problem_inputs(problem), args.poses, args.overlay], force=args.force)
        outputs.folder(out)
        for k in range(len(problem.steps)):
            outputs.claim(out / f"step_{k:02d}.png")
            outputs.claim(out / f"step_{k:02d}_overlay.png")
        poses = dict(problem.known)
        if args.poses:
            given = load_poses(args.poses)
            unknown = sorted(set(given) - {p.name for p in problem.parts})
            if unknown:
                raise Sketch2PoseError(f"{args.poses} gives poses of parts not in the problem: {unknown}")
            poses.update(given)
        missing = [s.adds for s in problem.steps if s.adds not in poses]
        if missing:
            raise Sketch2PoseError(f'no pose for {missing}: give them with --poses POSES.json ({{"poses": {{name: 4x4}}}})')
        from sketch2pose.solver.config import StepResult
        from sketch2pose.solver.solve import fit_step_camera, step_scene

        scene, shown, last, notes = None, list(problem.known), None, []
        try:
            for k, step in enumerate(problem.steps):
                ref = problem.load_sketch(k)
                # A camera the file leaves open is fitted to the step's sketch, as the solver does.
                before = {n: poses[n] for n in shown}
                camera = fit_step_camera(problem, k, before, ref, StepResult(k, step.adds), notes)
                if args.size:
                    camera, ref = camera.resized(args.size), ref.resized(args.size)
                scene = step_scene(scene, problem, camera)
                shown.append(step.adds)
                scene.set_poses({n: poses[n] for n in shown})
                d = LineRenderer(scene).draw(parts=shown, hidden=not args.no_hidden)
                path = out / f"step_{k:02d}.png"
                cv2.imwrite(str(path), d.image)
                written.append(path)
                ov = out / f"step_{k:02d}_overlay.png"
                _write_rgb(ov, overlay(ref.lines, d.lines))
                written.append(ov)
                last = d
        finally:
            if scene is not None:
                scene.close()
        for note in notes:
            print(f"note: {note}")
    else:
        from sketch2pose.cad.library import load_assembly
        from sketch2pose.drawing.manual import write_manual

        assembly = load_assembly(args.target)
        outputs = Outputs("render", [p.source for p in assembly.parts] + [args.overlay], force=args.force)
        outputs.folder(out, empty_or_ours=True)
        camera = assembly.camera(args.size or 224)
        paths = write_manual(assembly, out, camera)
        written.extend(paths.values())
        last = None
        if args.overlay:
            from sketch2pose.drawing.manual import draw_manual

            last = draw_manual(assembly, camera, hidden=not args.no_hidden)[-1]
    if args.overlay and last is not None:
        outputs.claim(out / "overlay.png")
        written.append(_overlay_with(args.overlay, last.lines, out, "overlay.png"))
    outputs.record()
    for p in written:
        print(p)
    print(f"wrote {len(written)} files to {out.resolve()}")
    return 0


def bounded(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi] (the message says the range)."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer from {lo} to {hi}, got {text!r}") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"expected an integer from {lo} to {hi}, got {n}")
        return n

    return parse


def build_parser() -> argparse.ArgumentParser:
    from sketch2pose import progress

    ap = argparse.ArgumentParser(prog="sketch2pose", description="Read ISO assembly drawings into part poses.")
    progress.add_arguments(ap)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="draw a problem's steps with given poses, or a bundled assembly's manual")
    r.add_argument("target", help="PROBLEM.json, or an assembly name (see `sketch2pose list`) or assembly.yaml")
    r.add_argument("--poses", help='POSES.json: {"poses": {name: 4x4}} for the parts to find')
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--overlay", help="another drawing (PNG/JPEG/BMP/SVG) to draw over the last step in two colours")
    r.add_argument("--size", type=bounded(8, 4096), help="image size [px] (default: the problem's / 224)")
    r.add_argument("--no-hidden", action="store_true", help="leave hidden lines out")
    r.add_argument("--force", action="store_true", help=FORCE_HELP)
    r.set_defaults(func=cmd_render)
    im = sub.add_parser("import", help="make an assembly file (parts, poses) from a STEP assembly export")
    im.add_argument("step", help="ASSEMBLY.step: every solid becomes a part, at the placement the file gives it")
    im.add_argument("--out", required=True, help="the assembly file to write (assembly.yaml), beside the STEP file or anywhere")
    im.add_argument("--units", default="mm", help="units of the assembly's poses and parts: mm or m (default mm)")
    im.add_argument("--tolerance", type=float, help="tessellation tolerance [units] (default 0.1 %% of each edge)")
    im.add_argument("--force", action="store_true", help=FORCE_HELP)
    im.set_defaults(func=cmd_import)
    ls = sub.add_parser("list", help="list the bundled assemblies")
    ls.set_defaults(func=cmd_list)
    t = sub.add_parser("train", help="train an agent from a YAML config (a name in sketch2pose/training/configs/ or a path)")
    t.add_argument("config", help="CONFIG.yaml, or a bundled config: agent_stage1, agent_stage2, fine_stage, baselines/dqn, ...")
    t.add_argument("--run", help="run folder (default runs/<name>)")
    t.add_argument("--resume", action="store_true", help="continue from the run folder's last checkpoint")
    t.add_argument("--timesteps", type=bounded(0, 10**10), help="total reinforcement-learning steps (overrides the config)")
    t.add_argument("--device", choices=("auto", "cpu", "cuda"), help="where the network trains (overrides the config)")
    t.add_argument("--ship", help="copy the finished model, config and logs into this folder (e.g. assets/models/ppo_lstm)")
    t.add_argument("--force", action="store_true", help="start the run folder over (its checkpoints and model are deleted)")
    t.add_argument("--address", help="an existing Ray cluster (HOST:6379 or auto) for the warm start's expert data")
    t.set_defaults(func=cmd_train)
    so = sub.add_parser("solve", help="find the pose of every part a problem's steps add (Algorithm 1)")
    so.add_argument("problem", help="PROBLEM.json (format: docs/problem_format.md), or a folder or glob of them")
    so.add_argument("--out", required=True, help="RESULT.json (overlays beside it); for a folder or glob, a folder")
    so.add_argument(
        "--truth", help="TRUTH.json: also print the errors against these poses (a folder: NAME.truth.json beside each)"
    )
    so.add_argument("--workers", type=bounded(1, 4096), default=1, help="problems solved at once on Ray (a folder or glob)")
    so.add_argument("--address", help="an existing Ray cluster (HOST:6379 or auto) to solve a folder on")
    so.add_argument("--method", default="refine", help="refine (default: no agent), agent+refine, or agent")
    so.add_argument("--refiner", default="edges", help="edges (default: edge tracking) or nelder-mead")
    so.add_argument("--model", help="agent model.zip (default: the shipped assets/models/ppo_lstm)")
    so.add_argument(
        "--grid", type=bounded(0, 4096), default=0, help="also try N orientations spread over all rotations (parts at any angle)"
    )
    so.add_argument("--seed", type=bounded(0, 2**32 - 1), default=0)
    so.add_argument("--lookahead", type=bounded(1, 256), default=1, help="candidates per agent step (1: the policy alone)")
    so.add_argument(
        "--ladder",
        nargs="*",
        default=None,
        metavar="RUNG",
        help="rungs climbed where a step's drawing does not explain its sketch (default: wide agent; none: --ladder)",
    )
    so.add_argument(
        "--no-export", action="store_true", help="skip assembly.step and assembly.glb beside the result (report.html stays)"
    )
    so.add_argument("--force", action="store_true", help=FORCE_HELP)
    so.set_defaults(func=cmd_solve)
    ev = sub.add_parser("evaluate", help="the thesis's experiments: JSON, markdown and plots under --out")
    ev.add_argument("--model", help="agent model.zip (default: the shipped assets/models/ppo_lstm)")
    ev.add_argument(
        "--out", default="out/evaluation", help="output folder (default out/evaluation; results/ holds the committed figures)"
    )
    ev.add_argument("--force", action="store_true", help=FORCE_HELP)
    ev.add_argument("--episodes", type=bounded(1, 100_000), default=50, help="episodes per setting")
    ev.add_argument(
        "--only", nargs="+", help="experiments: table1 ablation fig7 fig8 fig8_sweep fig9 sec45 step_error robustness freecad"
    )
    ev.add_argument("--runs", default="runs", help="folder of the baseline training runs (runs/<name>/model.zip)")
    ev.add_argument("--freecad", help="folder of FreeCAD-drawn problems (default tests/data/freecad_sample/problems)")
    ev.add_argument(
        "--lookahead",
        type=bounded(1, 256),
        default=1,
        help="candidates per step drawn from the policy and scored by the drawing distance (1: the policy alone)",
    )
    ev.add_argument(
        "--fine",
        help="a fine-stage model.zip (e.g. assets/models/ppo_lstm_fine/model.zip): it takes over where the stop test fires",
    )
    ev.add_argument(
        "--fine-lookahead", type=bounded(1, 256), default=1, help="the fine stage's candidates per step (1: its policy alone)"
    )
    ev.add_argument("--workers", type=bounded(1, 4096), default=1, help="episodes run at once on Ray (same tables)")
    ev.add_argument("--address", help="an existing Ray cluster (HOST:6379 or auto) to run the episodes on")
    ev.set_defaults(func=cmd_evaluate)
    de = sub.add_parser("demo", help="draw a bundled assembly's manual, solve it, and have the arm assemble it")
    de.add_argument("assembly", nargs="?", default="table", help="a bundled assembly (default: table)")
    de.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    de.add_argument("--no-video", action="store_true", help="skip the arm and its video")
    de.add_argument("--method", default="refine", help="refine (default: no agent), agent+refine, or agent")
    de.add_argument("--force", action="store_true", help=FORCE_HELP)
    de.set_defaults(func=cmd_demo)
    for command in dict.fromkeys(sub.choices.values()):
        progress.add_arguments(command, suppress=True)  # -q, -v, --json after the command as well as before
    return ap


def cmd_demo(args: argparse.Namespace) -> int:
    from sketch2pose.demo import run_demo
    from sketch2pose.outputs import Outputs

    outputs = Outputs("demo", force=args.force)
    outputs.folder(Path(args.out), empty_or_ours=True)
    run_demo(args.assembly, args.out, video=not args.no_video, method=args.method)
    outputs.record()
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from sketch2pose.agents.models import DEFAULT_MODEL, model_file
    from sketch2pose.errors import choices_message
    from sketch2pose.experiments.evaluate import EXPERIMENTS, FREECAD_SAMPLE, evaluate

    only = tuple(args.only or EXPERIMENTS)
    for e in only:
        if e not in EXPERIMENTS:
            raise Sketch2PoseError(choices_message("experiment", e, EXPERIMENTS))
    freecad = Path(args.freecad) if args.freecad else FREECAD_SAMPLE
    model = model_file(args.model) if args.model else DEFAULT_MODEL
    if args.lookahead < 1:
        raise Sketch2PoseError(f"--lookahead must be >= 1 (1 = the policy alone), got {args.lookahead}")
    if args.fine_lookahead < 1:
        raise Sketch2PoseError(f"--fine-lookahead must be >= 1 (1 = the fine policy alone), got {args.fine_lookahead}")
    fine = Path(args.fine) if args.fine else None
    if fine is not None and not fine.is_file():
        raise Sketch2PoseError(f"--fine: no model file {fine} (train one: sketch2pose train fine_stage)")
    from sketch2pose.outputs import Outputs

    outputs = Outputs("evaluate", [model, fine, freecad], force=args.force)
    outputs.folder(Path(args.out), empty_or_ours=True)
    from sketch2pose.distributed import Pool
    from sketch2pose.experiments.protocol import WARM_MODULES

    pool = Pool(args.workers, args.address, warm=WARM_MODULES)
    evaluate(
        model, Path(args.out), only, args.episodes, Path(args.runs), freecad, args.lookahead, fine, args.fine_lookahead, pool
    )
    outputs.record()
    print(f"wrote {Path(args.out) / 'evaluation.json'} and {Path(args.out) / 'evaluation.md'}")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from sketch2pose.training.config import TrainConfig
    from sketch2pose.training.runs import prepare_run_folder, ship, ship_outputs
    from sketch2pose.training.train import train

    cfg = TrainConfig.load(args.config)
    run = Path(args.run or Path("runs") / cfg.name)
    prepare_run_folder(run, resume=args.resume, force=args.force)
    if args.ship:
        ship_outputs(run, Path(args.ship), force=args.force)
    if args.device:
        from dataclasses import replace

        cfg = replace(cfg, device=args.device)
    model = train(cfg, run=args.run, resume=args.resume, timesteps=args.timesteps, address=args.address)
    print(f"model: {model}")
    if args.ship:
        print(f"shipped to {ship(model.parent, args.ship, force=args.force)}")
    return 0


def cmd_import(args: argparse.Namespace) -> int:
    from sketch2pose.cad.library import load_assembly_file, write_assembly_from_cad
    from sketch2pose.outputs import Outputs

    outputs = Outputs("import", [args.step], force=args.force)
    out = write_assembly_from_cad(args.step, outputs.claim(Path(args.out)), args.units, args.tolerance)
    outputs.record()
    assembly = load_assembly_file(out)  # the file reads back as an assembly
    for p in assembly.parts:
        print(f"{p.name}: {len(p.mesh.faces)} triangles, {p.size:.4g} {assembly.units} across")
    print(f"wrote {out} ({len(assembly.parts)} parts); draw its manual: sketch2pose render {out} --out DIR")
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    from sketch2pose.cad.library import list_assemblies, load_assembly

    for name in list_assemblies():
        a = load_assembly(name)
        print(f"{name:16s} {a.split:7s} {len(a.parts)} parts  {a.description}")
    return 0


def main(argv: list[str] | None = None) -> int:
    from sketch2pose import progress

    args = build_parser().parse_args(argv)
    progress.start(f"sketch2pose {args.command}", args, argv)
    try:
        return progress.finish(args.func(args))
    except Sketch2PoseError as exc:
        # One line, whatever a library put in the message (YAML errors quote the file over lines).
        return _error(progress, " ".join(str(exc).split()))
    except MemoryError:
        return _error(progress, "out of memory (an input far larger than a manual's: a mesh, image or run)")
    except OSError as exc:  # the file system's own refusal (a name too long, no permission, a full disk)
        name = str(exc.filename or "")
        where = f"{name[:100]}{'...' if len(name) > 100 else ''}: " if name else ""
        return _error(progress, f"{where}{exc.strerror or exc}; expected a path this machine can read and write")
    except BaseException:
        progress.restore()  # a bug's traceback, or ^C, reaches the terminal as it would without the log
        raise


def _error(progress, message: str) -> int:
    print(f"sketch2pose: error: {message}", file=sys.stderr)
    return progress.finish(2, message)


if __name__ == "__main__":
    sys.exit(main())
