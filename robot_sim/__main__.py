"""Assemble a bundled assembly (or an assembly file) at its true poses with the arm.

    python -m robot_sim table --video out/table.mp4 --json results/assemble_table.json

Prints the per-part report; exits 1 when a part is not placed within tolerance.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from robot_sim.executor import ExecutorConfig, assemble
from sketch2pose.cad.library import load_assembly


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m robot_sim", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("assembly", help="bundled assembly name (e.g. table, plate_peg) or assembly.yaml path")
    ap.add_argument("--video", type=Path, help="write an MP4 of the overview camera here")
    ap.add_argument("--camera", default="overview", help="scene camera to film (overview, top, closeup)")
    ap.add_argument("--size", type=int, nargs=2, default=(480, 360), metavar=("W", "H"), help="video size [px]")
    ap.add_argument("--fps", type=int, default=25)
    ap.add_argument("--seed", type=int, default=0, help="start layout yaws and IK restarts")
    ap.add_argument("--json", type=Path, help="write the report as JSON here")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    a = load_assembly(args.assembly)
    cfg = ExecutorConfig(fps=args.fps, video_size=tuple(args.size), camera=args.camera)
    report = assemble(list(a.parts), a.assembled, seed=args.seed, video_path=args.video, progress=not args.quiet, config=cfg)
    print(report.summary())
    if report.video_path is not None:
        print(f"video: {report.video_path}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"assembly": a.name, **report.to_dict()}, indent=1))
        print(f"wrote {args.json}")
    return 0 if report.success else 1


if __name__ == "__main__":
    sys.exit(main())
