"""Assemble a bundled assembly (or an assembly file) with the arm, in MuJoCo physics.

    python -m robot_sim table --video out/table.mp4 --out results/assemble_table.json
    python -m robot_sim table --trials 20 --noise 0.3,0.5 --seed 0 --out results/trials/table.json
    python -m robot_sim table --trials 20 --offset 3 --out results/trials/table_offset3.json

One run prints the per-part report (status, error, insertion force and time, why a part failed)
and exits 1 when a part is not assembled. --trials runs N trials with the targets and grasps
disturbed by --noise MM,DEG (RMS translation [mm], rotation [deg]) and every target moved --offset
MM in the table plane, judged against the true poses; it prints the success rate and per-part
reasons, and resumes from --out when that file holds trials of the same settings. -q, -v and
--json (events on stdout) as for every sketch2pose command (docs/events.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from robot_sim.errors import RobotError
from robot_sim.executor import ExecutorConfig, assemble
from robot_sim.trials import TrialSettings, run_trials
from sketch2pose import progress
from sketch2pose.cad.library import load_assembly
from sketch2pose.errors import Sketch2PoseError


def _noise(text: str) -> tuple[float, float]:
    try:
        mm, deg = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected MM,DEG (e.g. 0.3,0.5), got {text!r}") from None
    return mm, deg


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line and exit status 2, as for every other bad input
        print(f"robot_sim: error: {message}", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="python -m robot_sim", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("assembly", help="bundled assembly name (e.g. table, plate_peg) or assembly.yaml path")
    ap.add_argument("--video", type=Path, help="write an MP4 of the overview camera here (one run)")
    ap.add_argument("--camera", default="overview", help="scene camera to film (overview, top, closeup)")
    ap.add_argument("--size", type=int, nargs=2, default=(480, 360), metavar=("W", "H"), help="video size [px]")
    ap.add_argument("--fps", type=int, default=25)
    ap.add_argument("--seed", type=int, default=0, help="start layout, IK restarts and the trials' noise")
    ap.add_argument("--trials", type=int, help="run this many disturbed trials instead of one run")
    ap.add_argument("--noise", type=_noise, default=(0.0, 0.0), metavar="MM,DEG", help="target and grasp noise of the trials")
    ap.add_argument("--offset", type=float, default=0.0, metavar="MM", help="move every target this far in the table plane")
    ap.add_argument("--out", type=Path, help="write the report (or the trials) as JSON here")
    progress.add_arguments(ap)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    progress.start("robot_sim", args, argv)
    try:
        return progress.finish(_run(args))
    except (Sketch2PoseError, RobotError, OSError) as exc:
        message = " ".join(str(exc).split())[:300]
        print(f"robot_sim: error: {message}", file=sys.stderr)
        return progress.finish(2, message)
    except BaseException:
        progress.restore()
        raise


def _run(args) -> int:
    if args.trials is None and (args.noise != (0.0, 0.0) or args.offset):
        raise RobotError("--noise and --offset disturb trials: give --trials N with them")
    if args.trials is not None and args.video is not None:
        raise RobotError("--video films one run; leave it out with --trials")
    a = load_assembly(args.assembly)
    cfg = ExecutorConfig(fps=args.fps, video_size=tuple(args.size), camera=args.camera)
    if args.trials is not None:
        settings = TrialSettings(args.trials, *args.noise, offset_mm=args.offset, seed=args.seed)

        def show(k: int, row: dict) -> None:
            bad = [f"{p['name']}: {p['reason']}" for p in row["parts"][1:] if not p["assembled"]]
            print(
                f"trial {k + 1}/{settings.trials}: {row['success_rate']:.0%} assembled" + (f" ({'; '.join(bad)})" if bad else "")
            )

        r = run_trials(a, settings, args.out, cfg, on_trial=show)
        print(f"{a.name}: {r['assembled']}/{r['attempted']} parts assembled ({r['success_rate']:.1%}) over {r['trials']} trials")
        for name, d in r["parts"].items():
            print(f"  {name:<12} {d['assembled']:.0%}  {d['reasons'] or ''}")
        if args.out is not None:
            print(f"wrote {args.out}")
        return 0
    report = assemble(
        list(a.parts), a.assembled, seed=args.seed, fastened=a.fastened, video_path=args.video, progress=True, config=cfg
    )
    print(report.summary())
    if report.video_path is not None:
        print(f"video: {report.video_path}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"assembly": a.name, **report.to_dict()}, indent=1))
        print(f"wrote {args.out}")
    return 0 if report.success else 1


if __name__ == "__main__":
    sys.exit(main())
