"""Evaluation reports: the markdown tables and the plots of `sketch2pose evaluate`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sketch2pose.agents.rollout import POSE_OK_DEG, POSE_OK_PLANE


def plt_agg():
    """matplotlib.pyplot on the Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def bar_plot(data: dict, title: str, path: Path) -> None:
    plt = plt_agg()
    names = list(data)
    fig, ax = plt.subplots(figsize=(max(6.5, 0.6 * len(names)), 3.6 if len(names) <= 7 else 4.6))
    x = np.arange(len(names))
    ax.bar(x - 0.2, [data[k].get("success_rate", 0) for k in names], 0.4, color="#4a7ab5", label="success (stop test)")
    ax.bar(x + 0.2, [data[k].get("pose_ok_rate", 0) for k in names], 0.4, color="#9cc08a", label="pose ok (true error)")
    ax.set_xticks(x, names)
    ax.set_ylim(0, 1.1)
    ax.set_ylabel("rate")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(title)
    for i, k in enumerate(names):
        ax.text(
            i, data[k].get("success_rate", 0) + 0.02, f"{data[k].get('mean_steps', float('nan')):.1f} st", ha="center", fontsize=7
        )
    plt.setp(ax.get_xticklabels(), rotation=15 if len(names) <= 7 else 35, ha="right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def sweep_label(pool: int | None) -> str:
    return "a new goal per episode" if pool is None else f"{pool} goal{'s' if pool != 1 else ''}"


def sweep_plot(rows: dict, path: Path) -> None:
    plt = plt_agg()
    labels = [k.split(";")[0] for k in rows if k.endswith("new goals") and "success_rate" in rows[k]]
    x = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    for setting, style in (("training goals", "--"), ("new goals", "-")):
        for metric, color in (("success_rate", "#4a7ab5"), ("pose_ok_rate", "#6b9c55")):
            y = [rows[f"{lab}; {setting}"][metric] for lab in labels]
            ax.plot(x, y, style, color=color, marker="o", label=f"{metric.split('_')[0].replace('pose', 'pose ok')}, {setting}")
    ax.set_xticks(x, labels)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel("goals per seen pair during training")
    ax.set_ylabel("rate")
    ax.set_title("Fig. 8 (reduced scale): new goals against the number of trained goals")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def markdown(results: dict) -> str:
    lines = ["# Evaluation", ""]
    if results.get("lookahead", 1) > 1:
        lines.extend(
            [
                f"The model's experiments ran its policy with a lookahead of {results['lookahead']} candidates per step "
                "(`sketch2pose.agents.lookahead`: the mean action and samples of the policy's Gaussian, each drawn, the one "
                "closest to the goal sketch taken); Table 1 and the ablation compare the policies alone.",
                "",
            ]
        )
    if results.get("fine"):
        f = results["fine"]
        lines.extend(
            [
                f"Where the stop test fired, the fine stage `{f['model']}` (lookahead {f['lookahead']}) took over on its zoomed "
                "view (`sketch2pose.agents.fine_stage`); the errors are those of its closest drawing, steps and drawings "
                "include it "
                "(Table 1 and the ablation: the policies alone).",
                "",
            ]
        )

    def table(title: str, rows: dict) -> None:
        lines.extend(
            [
                f"## {title}",
                "",
                "| setting | success | pose ok | mean steps | mean drawings | median rot [deg] | median plane err [size] "
                "| median depth err |",
                "|---|---|---|---|---|---|---|---|",
            ]
        )
        for k, v in rows.items():
            if "success_rate" not in v:
                lines.append(f"| {k} | (not trained) | | | | | | |")
                continue
            if v.get("train_timesteps") is not None:
                wall = v.get("train_wall_seconds") or 0.0
                stages = f", stages {' + '.join(v['train_stages'])}" if len(v.get("train_stages") or []) > 1 else ""
                expert = f" + {v['train_expert_states']} expert-labelled states" if v.get("train_expert_states") else ""
                k = f"{k} ({v['train_timesteps']} RL steps{expert}, {wall / 60:.0f} min training{stages})"
            drawings = f"{v['mean_drawings']:.0f}" if "mean_drawings" in v else "-"
            lines.append(
                f"| {k} | {v['success_rate']:.2f} | {_fmt(v.get('pose_ok_rate'))} | {v['mean_steps']:.1f} | {drawings} | "
                f"{v['median_rotation_error_deg']:.2f} | "
                f"{v['median_translation_error_plane_frac']:.3f} | {v['median_translation_error_view']:.2f} |"
            )
        n_eps = sorted({v["episodes"] for v in rows.values() if "episodes" in v})
        if n_eps:
            lines.append(f"Episodes per row: {', '.join(map(str, n_eps))}.")
            lines.append(
                "Success: the stop test (drawing distance under the threshold) fired; pose ok: the final pose within "
                f"{POSE_OK_DEG:g} deg and {POSE_OK_PLANE:g} of the size in the drawing plane, stop test or not."
            )
        lines.append("")

    for key, title in (
        ("table1", "Table 1: agents on the seen assemblies, new goals"),
        ("ablation", "Ablations: warm start, training parts"),
        ("sec45", "Section 4.5"),
        ("fig8", "Fig. 8: goal configurations"),
        ("fig8_sweep", "Fig. 8: new goals against the number of trained goals (short fine-tunes, seen pairs)"),
        ("fig9", "Fig. 9: work pieces"),
        ("robustness", "Robustness of the reference drawing"),
    ):
        if key in results:
            table(title, results[key])
    if "step_error" in results:
        lines.extend(
            [
                "## Step error near the goal",
                "",
                "| start offset | median relative error | its rotation part | its translation part |",
                "|---|---|---|---|",
            ]
        )
        for k, v in results["step_error"].items():
            lines.append(
                f"| {k} | {v['median_relative_error_all']:.2f} | {v['median_relative_error_rotation']:.2f} | "
                f"{v['median_relative_error_translation']:.2f} |"
            )
        lines.append(
            "Relative error: norm(a - e) / norm(e), a the agent's first action, e the expert's; "
            "repeated steps converge where it is below 1."
        )
        lines.append("")
    if "freecad" in results:
        lines.extend(
            [
                "## FreeCAD-drawn problems (solver)",
                "",
                "| method | ADD-S < 0.1 d | median seconds | median renders |",
                "|---|---|---|---|",
            ]
        )
        for m, v in results["freecad"].items():
            rows = v["problems"]
            secs, renders = np.median([r["seconds"] for r in rows]), np.median([r["renders"] for r in rows])
            lines.append(f"| {m} | {v['adds_pass']}/{v['n']} | {secs:.1f} | {renders:.0f} |")
        lines.append("")
    lines.append(
        "Figures 8 and 9 are at reduced scale: the shipped model evaluated on each setting; the sweep over "
        "the number of trained goals uses short fine-tunes (10k expert states, 3 epochs, no RL) on the 10 seen pairs "
        "of the agent their configs' init_from named when they were trained (runs/fig8_goals_*/config.yaml)."
    )
    return "\n".join(lines) + "\n"
