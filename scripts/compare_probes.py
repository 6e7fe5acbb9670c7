"""Side by side: the closed-loop figures of bc_probe.py result files.

python scripts/compare_probes.py results/bc_probe_seen_sampled_goals_64.json results/bc_probe_*fuse2.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", type=Path)
    args = ap.parse_args()
    for f in args.files:
        try:
            r = json.loads(f.read_text())
            r["action_mse_by_epoch"], r["step_error"], r["closed_loop_30_steps"]
        except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
            raise SystemExit(f"{f}: not a result file of scripts/bc_probe.py ({e!r})") from None
        mse = r["action_mse_by_epoch"][-1]
        steps = " ".join(f"{v:.2f}" for v in r["step_error"].values())
        print(f"{f.name}: final action mse {mse:.4f}, step error 3/6/12/24: {steps}, fit {r['seconds']['fit'] / 60:.1f} min")
        for name, m in r["closed_loop_30_steps"].items():
            print(
                f"  {name:15s} success {m['success']:4.0%}  pose ok {m['pose_ok']:4.0%}  steps {m['mean_steps']:5.1f}"
                f"  rot {m['median_rotation_error_deg']:5.1f} deg  plane {m['median_translation_error_plane_frac']:5.1%}"
            )


if __name__ == "__main__":
    main()
