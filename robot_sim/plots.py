"""Pictures of a run: the wrist force and the depth left during each insertion."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robot_sim.reports import ExecutionReport


def plot_insertions(report: ExecutionReport, path: str | Path) -> Path | None:
    """One row per inserted part: axial force [N] and height above the target [mm] against the
    insertion's time [s], the seat (or the failure) marked. Writes a PNG; None when nothing was inserted."""
    rows = [p for p in report.parts if p.insertion is not None and len(p.insertion.times)]
    if not rows:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(rows), 1, figsize=(7.0, 1.9 * len(rows) + 0.4), squeeze=False, sharex=False)
    for ax, p in zip(axes[:, 0], rows):
        ins = p.insertion
        ax.plot(ins.times, ins.forces, color="tab:orange", lw=1.2, label="axial force [N]")
        ax.set_ylabel("force [N]")
        ax2 = ax.twinx()
        ax2.plot(ins.times, 1e3 * ins.depths, color="tab:blue", lw=1.0, label="above target [mm]")
        ax2.set_ylabel("above target [mm]")
        if ins.seated:
            ax.axvline(ins.duration, color="tab:green", ls="--", lw=1)
        note = f"seated in {ins.duration:.2f} s" if ins.seated else (ins.reason or "not seated")
        ax.set_title(f"{p.name}: {p.status}; peak {ins.peak_force:.1f} N; {note}; {ins.searches} search(es)", fontsize=8)
        ax.set_ylim(bottom=min(0.0, float(np.min(ins.forces))))
    axes[-1, 0].set_xlabel("time since the insertion began [s]")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
