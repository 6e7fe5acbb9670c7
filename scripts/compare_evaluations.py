"""Side by side: the episode figures of `sketch2pose evaluate` result folders, setting by setting.

python scripts/compare_evaluations.py results/eval_model results/eval_lookahead/k8
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

COLUMNS = (
    ("success_rate", "success", "{:4.0%}"),
    ("pose_ok_rate", "pose ok", "{:4.0%}"),
    ("mean_steps", "steps", "{:5.1f}"),
    ("median_rotation_error_deg", "rot [deg]", "{:5.1f}"),
    ("median_translation_error_plane_frac", "plane", "{:5.1%}"),
)


def rows(folder: Path) -> dict[str, dict]:
    """{"experiment: setting": figures} of an evaluation.json (episode summaries only)."""
    f = folder / "evaluation.json"
    if not f.is_file():
        raise SystemExit(f"{f} not found: give folders written by `sketch2pose evaluate --out`")
    data = json.loads(f.read_text())
    out = {}
    for exp, settings in data.items():
        if not isinstance(settings, dict):
            continue
        for name, fig in settings.items():
            if isinstance(fig, dict) and "success_rate" in fig:
                out[f"{exp}: {name}"] = fig
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", type=Path)
    args = ap.parse_args()
    tables = {f: rows(f) for f in args.folders}
    keys = list(dict.fromkeys(k for t in tables.values() for k in t))
    for key in keys:
        print(key)
        for folder, table in tables.items():
            fig = table.get(key)
            cells = "  ".join(f"{label} {fmt.format(fig[k])}" for k, label, fmt in COLUMNS) if fig else "(not run)"
            print(f"  {folder.name:20s} {cells}")


if __name__ == "__main__":
    main()
