"""How far a step task's drawing moves when its moved part turns away from the goal.

For each task, image size, world axis and angle: the environment's drawing distance between the
goal drawing and the drawing of the moved part turned by that angle about that axis through its
goal centre, in px at 64 px (the unit of `EnvConfig.success_px`), and the symmetry-aware
rotation error of that pose. A turn whose distance stays under the stop threshold cannot be told
from the goal at that size; a distance that falls again far from the goal is a false minimum an
agent following the drawing can end in.

python scripts/distance_profile.py                      # the unseen assemblies, 64 / 128 / 224 px
python scripts/distance_profile.py --tasks seen --sizes 64
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.envs.tasks import assembly_tasks
from sketch2pose.errors import Sketch2PoseError

ANGLES_DEG = (3.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0, 90.0, 100.0, 135.0, 180.0)


def turned(T_goal: np.ndarray, centre: np.ndarray, axis: str, deg: float) -> np.ndarray:
    """T_world_part turned by `deg` [deg] about world `axis` through `centre` [units]."""
    R = Rotation.from_euler(axis, deg, degrees=True).as_matrix()
    T = T_goal.copy()
    T[:3, :3] = R @ T_goal[:3, :3]
    T[:3, 3] = R @ (T_goal[:3, 3] - centre) + centre
    return T


def profile(tasks: list[str], sizes: list[int], angles: tuple[float, ...]) -> dict:
    out: dict = {}
    for size in sizes:
        env = MatchSketchEnv({"sources": tuple(tasks), "image_size": size})
        threshold = env.config.success_px
        try:
            for task in assembly_tasks(tasks):
                rows: dict = {}
                for axis in "xyz":
                    env.reset(seed=0, options={"task": task, "T_goal": task.T_goal, "T_start": task.T_goal})
                    cells = []
                    for deg in angles:
                        env.T_current = turned(task.T_goal, task.goal_centre, axis, deg)
                        d = env._distance(env._draw(env.T_current)) / env.config.px_scale
                        rot = env.pose_error()["rotation_error_deg"]
                        cells.append({"deg": deg, "distance_px64": d, "rotation_error_deg": rot, "passes": d < threshold})
                    rows[axis] = cells
                out.setdefault(task.key, {})[f"{size}px"] = rows
        finally:
            env.close()
    return {"threshold_px64": threshold, "tasks": out}


def _cell(c: dict) -> str:
    return f"{c['deg']:g}:{c['distance_px64']:.2f}{'*' if c['passes'] else ''}({c['rotation_error_deg']:.0f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", nargs="+", default=["unseen"], help="assembly names or splits")
    ap.add_argument("--sizes", nargs="+", type=int, default=[64, 128, 224], help="image sizes [px]")
    ap.add_argument("--out", type=Path, default=Path("results/distance_profile.json"))
    args = ap.parse_args()
    try:
        res = profile(args.tasks, args.sizes, ANGLES_DEG)
    except Sketch2PoseError as e:  # an unknown assembly or split, a bad size: say so, no traceback
        raise SystemExit(f"distance_profile: {e}") from None
    print(f"drawing distance [px at 64 px] of the moved part turned about a world axis; stop threshold {res['threshold_px64']}")
    print("(* under the threshold: the stop test would fire; in brackets the symmetry-aware rotation error [deg])")
    for key, by_size in res["tasks"].items():
        for size, rows in by_size.items():
            print(f"{key} at {size}")
            for axis, cells in rows.items():
                print(f"  {axis}  {'  '.join(map(_cell, cells))}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(res, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
