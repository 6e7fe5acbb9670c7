"""How strict is the environment's stop test? The drawing distance of the moved part (the env's
reward distance) at known pose errors, on the seen and unseen assemblies' steps.

For each error magnitude the part starts at its goal turned by that angle about a random axis
(or moved by that fraction of its size in a random direction of the drawing plane); the table
gives the median distance [px at 64 px] and the share of poses the stop test (d <= success_px)
would accept. A stop test that accepts 8 deg errors cannot certify a 3 deg target.

    python benchmarks/stop_test.py [--sizes 64 128] [--n 40] [--out results/stop_test.json]
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np
from scipy.spatial.transform import Rotation

import sketch2pose  # noqa: F401
from sketch2pose import progress
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.progress import Bar

ROTATIONS_DEG = (1.0, 2.0, 3.0, 5.0, 8.0, 12.0)
SHIFTS_FRAC = (0.01, 0.02, 0.03, 0.05, 0.08)


def _moved(T_goal: np.ndarray, centre: np.ndarray, rotvec: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """T_goal turned by rotvec [rad] about the part's centre and shifted by shift [units]."""
    R = Rotation.from_rotvec(rotvec).as_matrix()
    out = np.eye(4)
    out[:3, :3] = R @ T_goal[:3, :3]
    c = T_goal[:3, :3] @ centre + T_goal[:3, 3]
    out[:3, 3] = c + shift - out[:3, :3] @ centre
    return out


def distances(cfg: EnvConfig, n: int, kind: str, magnitude: float, seed: int = 900) -> np.ndarray:
    """Distances [px at 64 px] of n seeded episodes' goals moved by one error magnitude:
    kind "rotation" [deg] or "shift" [fraction of the part's size, in the drawing plane]."""
    env = MatchSketchEnv(cfg)
    rng = np.random.default_rng(seed)
    out = []
    try:
        for i in range(n):
            env.reset(seed=seed + i)
            part, cam = env.task.moved, env._entry.scene.camera
            rotvec, shift = np.zeros(3), np.zeros(3)
            if kind == "rotation":
                axis = rng.normal(size=3)
                rotvec = np.radians(magnitude) * axis / np.linalg.norm(axis)
            else:
                phi = rng.uniform(0, 2 * np.pi)
                shift = (
                    magnitude * part.size * (np.cos(phi) * np.asarray(cam.screen_right) + np.sin(phi) * np.asarray(cam.screen_up))
                )
            T = _moved(env.T_goal, part.centre, rotvec, shift)
            # The same seed again: the same task, goal and view box, started at T.
            _, info = env.reset(seed=seed + i, options={"task": env.task, "T_goal": env.T_goal, "T_start": T})
            out.append(info["distance"] / cfg.px_scale)
    finally:
        env.close()
    return np.asarray(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 128])
    ap.add_argument("--n", type=int, default=40, help="episodes per magnitude and split")
    ap.add_argument("--out", type=Path, default=Path("results/stop_test.json"))
    progress.add_arguments(ap)
    args = ap.parse_args()
    progress.start("benchmarks/stop_test.py", args, None, at_exit=True)
    results: dict = {"episodes": args.n, "rows": []}
    jobs = [
        (s, split, k, m)
        for s in args.sizes
        for split in ("seen", "unseen")
        for k, ms in (("rotation", ROTATIONS_DEG), ("shift", SHIFTS_FRAC))
        for m in ms
    ]
    for size, split, kind, mag in Bar(jobs, desc="stop test"):
        cfg = EnvConfig(sources=(split,), image_size=size)
        d = distances(cfg, args.n, kind, mag)
        row = {
            "image_size": size,
            "split": split,
            "error": kind,
            "magnitude": mag,
            "median_distance_px64": float(np.median(d)),
            "accepted": float(np.mean(d <= cfg.success_px)),
        }
        results["rows"].append(row)
    results["success_px"] = EnvConfig().success_px
    print(f"stop test: d <= {results['success_px']} px (at 64 px; scaled with the image size), {args.n} episodes per row")
    print("size split   error     magnitude  median d [px@64]  accepted")
    for r in results["rows"]:
        unit = "deg" if r["error"] == "rotation" else "size"
        print(
            f"{r['image_size']:4d} {r['split']:7s} {r['error']:9s} {r['magnitude']:6.2f} {unit:4s} "
            f"{r['median_distance_px64']:10.3f} {r['accepted']:12.2f}"
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
