"""`sketch2pose evaluate`: the thesis's experiments on our assemblies (section 4), written as JSON,
a markdown table and PNG plots under results/.

  table1      mean trajectory length and success of DQN, PPO discrete, PPO continuous, PPO-LSTM
              (and the warm-start ablations) on the seen assemblies with new goals
  fig7        trajectory length per training episode (TensorBoard charts/episode_length)
  fig8        generalisation across goal configurations (new positions / orientations / both)
  fig8_sweep  new goals against the number of trained goals (runs/fig8_goals_*: 1, 4, 16 fixed
              goals per seen pair or a new goal every episode; scripts/train_fig8_sweep.sh)
  fig9        generalisation across work pieces (seen, new procedural pairs of the default and of the
              slot and under mates, unseen assemblies)
  sec45       the 10 seen assemblies with new goals; the 2 unseen assemblies
  step_error  the first action's error relative to the expert's, |a - e| / |e|, at start offsets of
              3, 6, 12 and 24 deg / % per axis (seen assemblies): repeated steps converge only
              where it is below 1, so this says how close the agent can bring a part
  robustness  nuances of the reference drawing (line width, salt noise, gaps, JPEG), drawn at
              224 px and read as the solver reads a user's drawing (`reference_goal`)
  freecad     the FreeCAD-drawn problems solved end to end (agent + refinement, and the optimiser alone)
Figures 8 and 9 run at reduced scale (the shipped model on every setting; the sweep over the number
of trained goals with small warm starts); the results say so.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml

from sketch2pose.env import EnvConfig, MatchSketchEnv
from sketch2pose.fine import FineStage, TwoStage, refine_episode, split_agent
from sketch2pose.lookahead import Lookahead, actor_for
from sketch2pose.nuances import PERTURBATIONS, redraw, reference_sketch
from sketch2pose.partgen import DEFAULT_MATES
from sketch2pose.rollout import POSE_OK_DEG, POSE_OK_PLANE, EpisodeResult, model_actor, run_episode, summarise

log = logging.getLogger(__name__)
EXPERIMENTS = ("table1", "ablation", "fig7", "fig8", "fig8_sweep", "fig9", "sec45", "step_error", "robustness", "freecad")
STEP_ERROR_OFFSETS = (3.0, 6.0, 12.0, 24.0)
SWEEP_GOALS = ("1", "4", "16", "all")
BASELINE_RUNS = ("dqn", "ppo_discrete", "ppo", "ppo_lstm_scratch", "ppo_lstm_seen", "ppo_lstm_proc_small")
BENCH_START = {"start_translation_frac": (0.3, 0.3), "start_rotation_deg": (30.0, 30.0)}
NEW_GOALS = {"goal_mode": "sampled", "goal_translation_frac": 0.2, "goal_rotation_deg": 30.0}


def _env_config(model_dir: Path, **overrides) -> EnvConfig:
    import yaml

    spec = yaml.safe_load((model_dir / "config.yaml").read_text()).get("env", {})
    action_type = spec.get("action_type", "continuous")
    if yaml.safe_load((model_dir / "config.yaml").read_text())["algo"] == "dqn":
        action_type = "discrete"
    # The experiment, not the training config, says where the goals are: assembled unless the
    # setting samples them (a model trained on sampled goals would otherwise be tested on them);
    # every episode draws its own task (task_repeats is a training-data setting).
    base = {"action_type": action_type, "max_steps": 60, "goal_mode": "assembled", "task_repeats": 1}
    return EnvConfig.from_dict({**spec, **base, **overrides})


def episodes(
    model,
    cfg: EnvConfig,
    n: int,
    seed: int = 50_000,
    goal_transform: Callable | None = None,
) -> list[EpisodeResult]:
    """n episodes, reproducible under `seed`, of a model's deterministic policy or of a
    `Lookahead` over it; goal_transform(lines, rng) -> lines perturbs the reference drawing (see
    `reference_goal`); with a `TwoStage` model the episodes whose stop test fired go on with its
    fine stage (`sketch2pose.fine`), its goal read from the same reference drawing."""
    model, fine = split_agent(model)
    env = MatchSketchEnv(cfg)
    fine_env = MatchSketchEnv(fine.config(cfg)) if fine is not None else None
    out = []
    try:
        for i in range(n):
            act = actor_for(model, env, seed + i)
            options, sketch = None, None
            if goal_transform is not None:
                env.reset(seed=seed + i)
                rng = np.random.default_rng(seed + i)
                cam = env._entry.scene.camera
                options = {"task": env.task, "T_goal": env.T_goal, "T_start": env.T_current, "view_center": cam.center_world}
                sketch = reference_sketch(env.task, env.T_goal, cam, goal_transform, rng)
                options["goal_sketch"] = redraw(sketch, cam)
            result = run_episode(env, act, seed + i, options)
            if fine_env is not None and result.success:
                draw = (lambda view, s=sketch: redraw(s, view)) if sketch is not None else None
                result = refine_episode(env, result, fine_env, actor_for(fine.agent, fine_env, seed + i), seed + i, draw)
            out.append(result)
    finally:
        env.close()
        if fine_env is not None:
            fine_env.close()
    return out


# -- experiments ----------------------------------------------------------------------------------
def _load(path: Path):
    from sketch2pose.train import load_model

    return load_model(path)


def run_table1(main_model: Path, runs_dir: Path, n: int) -> dict:
    rows = {}
    candidates = [(name, runs_dir / name / "model.zip") for name in BASELINE_RUNS] + [("ppo_lstm (shipped)", main_model)]
    for name, path in candidates:
        if not path.is_file():
            rows[name] = {"missing": str(path)}
            continue
        model = _load(path)
        cfg = _env_config(path.parent, sources=("seen",), **BENCH_START, **NEW_GOALS)
        rows[name] = summarise(episodes(model, cfg, n))
        summary = path.parent / "summary.json"
        if summary.is_file():
            s = json.loads(summary.read_text())
            rows[name]["train_timesteps"] = s.get("timesteps")
            rows[name]["train_wall_seconds"] = s.get("wall_seconds_total")
            first = path.parent / "init_from" / "summary.json"
            if first.is_file():  # a shipped two-stage training: count both stages
                f = json.loads(first.read_text())
                rows[name]["train_timesteps"] = (s.get("timesteps") or 0) + (f.get("timesteps") or 0)
                rows[name]["train_wall_seconds"] = (s.get("wall_seconds_total") or 0.0) + (f.get("wall_seconds_total") or 0.0)
                rows[name]["train_stages"] = [f.get("name"), s.get("name")]
    return rows


def run_ablation(main_model: Path, runs_dir: Path, n: int) -> dict:
    """Warm start or not (ppo_lstm vs ppo_lstm_scratch, same RL steps); seen pairs vs procedural
    parts for the warm start (ppo_lstm_seen vs ppo_lstm_proc_small, same samples); each on the
    seen assemblies with new goals and on the unseen assemblies."""
    runs = {
        "with warm start (shipped ppo_lstm)": main_model,
        "without warm start (ppo_lstm_scratch)": runs_dir / "ppo_lstm_scratch" / "model.zip",
        "warm start on seen pairs only (ppo_lstm_seen)": runs_dir / "ppo_lstm_seen" / "model.zip",
        "warm start on procedural + seen (ppo_lstm_proc_small)": runs_dir / "ppo_lstm_proc_small" / "model.zip",
    }
    rows = {}
    for name, path in runs.items():
        if not path.is_file():
            rows[name] = {"missing": str(path)}
            continue
        model = _load(path)
        for split, extra in (("seen, new goals", NEW_GOALS), ("unseen", {})):
            cfg = _env_config(path.parent, sources=(split.split(",")[0],), **BENCH_START, **extra)
            rows[f"{name}; {split}"] = summarise(episodes(model, cfg, n))
    return rows


def run_fig7(main_model: Path, runs_dir: Path, out: Path) -> dict:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    curves = {}
    dirs = [(name, runs_dir / name) for name in BASELINE_RUNS]
    shipped_cfg = main_model.parent / "config.yaml"
    if shipped_cfg.is_file():
        # the shipped agent's own run folder, named by its config (e.g. runs/ppo_lstm_v10)
        spec = yaml.safe_load(shipped_cfg.read_text())
        shipped = spec.get("name", "ppo_lstm")
        dirs.append((f"{shipped} (shipped)", runs_dir / shipped))
        parts = Path(spec.get("init_from") or "").parts
        if len(parts) > 2 and parts[0] == "runs":  # the stage it started from (its RL, if any)
            dirs.append((f"{parts[1]} (shipped agent's first stage)", runs_dir / parts[1]))
    for name, d in dirs:
        series = []
        for ev in sorted((d / "tb").glob("**/events.out.tfevents.*")):
            acc = EventAccumulator(str(ev.parent))
            acc.Reload()
            if "charts/episode_length" in acc.Tags().get("scalars", []):
                series += [(e.step, e.value) for e in acc.Scalars("charts/episode_length")]
        if series:
            curves[name] = sorted(set(series))
    if curves:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 3.5))
        for name, s in curves.items():
            x, y = zip(*s)
            ax.plot(x, y, label=name)
        ax.set_xlabel("training step")
        ax.set_ylabel("mean episode length [steps]")
        ax.set_title("Fig. 7: trajectory length during training")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "fig7_training.png", dpi=120)
        plt.close(fig)
    return {k: [list(p) for p in v] for k, v in curves.items()}


def _bar_plot(data: dict, title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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


def run_fig8(model, model_dir: Path, n: int, out: Path) -> dict:
    settings = {
        "training goal (assembled)": {},
        "same orientation, new positions": {"goal_mode": "sampled", "goal_translation_frac": 0.2, "goal_rotation_deg": 0.0},
        "new orientations, same position": {"goal_mode": "sampled", "goal_translation_frac": 0.0, "goal_rotation_deg": 30.0},
        "new positions and orientations": NEW_GOALS,
    }
    res = {
        k: summarise(episodes(model, _env_config(model_dir, sources=("seen",), **BENCH_START, **v), n))
        for k, v in settings.items()
    }
    _bar_plot(res, "Fig. 8: new goal configurations (seen assemblies)", out / "fig8_goals.png")
    return res


def run_fig8_sweep(runs_dir: Path, n: int, out: Path) -> dict:
    """Each run of the sweep (runs/fig8_goals_K) on its own training goals and on new goals
    (sampled afresh every episode, NEW_GOALS), the seen assemblies, benchmark starts."""
    import yaml

    rows: dict = {}
    for k in SWEEP_GOALS:
        path = runs_dir / f"fig8_goals_{k}" / "model.zip"
        if not path.is_file():
            rows[_sweep_label(None if k == "all" else int(k))] = {"missing": str(path)}
            continue
        model = _load(path)
        pool = yaml.safe_load((path.parent / "config.yaml").read_text())["env"].get("goal_pool")
        own = {**NEW_GOALS, "goal_pool": pool}
        label = _sweep_label(pool)
        for setting, extra in (("training goals", own), ("new goals", {**NEW_GOALS, "goal_pool": None})):
            rows[f"{label}; {setting}"] = summarise(
                episodes(model, _env_config(path.parent, sources=("seen",), **BENCH_START, **extra), n)
            )
    done = [k for k in rows if "success_rate" in rows[k]]
    if done:
        _sweep_plot(rows, out / "fig8_sweep.png")
    return rows


def _sweep_label(pool: int | None) -> str:
    return "a new goal per episode" if pool is None else f"{pool} goal{'s' if pool != 1 else ''}"


def _sweep_plot(rows: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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


def run_fig9(model, model_dir: Path, n: int, out: Path) -> dict:
    settings = {
        "seen assemblies": {"sources": ("seen",)},
        "procedural, training pool": {"sources": ("procedural",)},
        # the default mates whatever the model trained on, so that every model meets the same pairs
        "procedural, new pool (both parts new)": {
            "sources": ("procedural",),
            "procedural_seed": 777,
            "procedural_mates": DEFAULT_MATES,
        },
        "procedural, new pool, slot and under mates": {
            "sources": ("procedural",),
            "procedural_seed": 777,
            "procedural_mates": ("slot", "under"),
        },
        "unseen assemblies (both parts new)": {"sources": ("unseen",)},
        "table and gearbox steps": {"sources": ("multi",)},
    }
    res = {k: summarise(episodes(model, _env_config(model_dir, **BENCH_START, **v), n)) for k, v in settings.items()}
    _bar_plot(res, "Fig. 9: work pieces", out / "fig9_workpieces.png")
    return res


def run_sec45(model, model_dir: Path, n: int) -> dict:
    """The seen assemblies with new goals and the unseen ones; the unseen row also split by step
    task ("unseen: knob_stud/stud"), as two pairs behind one rate hide which of them fails."""
    unseen = episodes(model, _env_config(model_dir, sources=("unseen",), **BENCH_START), n)
    rows = {
        "seen, new goals": summarise(episodes(model, _env_config(model_dir, sources=("seen",), **BENCH_START, **NEW_GOALS), n)),
        "unseen, assembled goals": summarise(unseen),
    }
    for task in sorted({r.task for r in unseen}):
        rows[f"unseen: {task}"] = summarise([r for r in unseen if r.task == task])
    return rows


def step_errors(model, cfg: EnvConfig, n: int, seed: int = 7000) -> dict[str, float]:
    """Medians over n episodes of the first action's error relative to the expert's: all of it,
    its rotation part and its drawing-plane translation part, each |a - e| / |e| (the expert's
    depth component is zero without a depth action, and the agent's is dropped the same way). The
    policy's own action, also under a `Lookahead`: this measures the network."""
    env = MatchSketchEnv(cfg)
    model = split_agent(model)[0]
    act = model_actor(model.model if isinstance(model, Lookahead) else model)
    rel: dict[str, list[float]] = {"all": [], "rotation": [], "translation": []}
    try:
        for i in range(n):
            obs, _ = env.reset(seed=seed + i)
            e = np.asarray(env.expert_action(), float)
            a, _ = act(obs, None, np.ones((1,), bool))
            a = np.asarray(env._drop_depth(np.asarray(a, np.float32)), float)
            for key, sl in (("all", slice(0, 6)), ("rotation", slice(3, 6)), ("translation", slice(0, 3))):
                rel[key].append(float(np.linalg.norm(a[sl] - e[sl]) / max(np.linalg.norm(e[sl]), 1e-9)))
    finally:
        env.close()
    return {f"median_relative_error_{k}": float(np.median(v)) for k, v in rel.items()} | {"episodes": n}


def run_step_error(model, model_dir: Path, n: int) -> dict:
    rows = {}
    for off in STEP_ERROR_OFFSETS:
        cfg = _env_config(
            model_dir, sources=("seen",), start_translation_frac=(off / 100, off / 100), start_rotation_deg=(off, off)
        )
        rows[f"{off:g} deg / {off:g} % per axis"] = step_errors(model, cfg, n)
    return rows


def run_robustness(model, model_dir: Path, n: int, out: Path) -> dict:
    cfg = _env_config(model_dir, sources=("seen",), **BENCH_START)
    res = {k: summarise(episodes(model, cfg, n, goal_transform=f)) for k, f in PERTURBATIONS.items()}
    _bar_plot(res, "Robustness to the reference drawing (seen assemblies)", out / "robustness.png")
    return res


def run_freecad(problems_dir: Path, model: Path) -> dict:
    from sketch2pose.poses import pose_errors
    from sketch2pose.problem import load_poses, load_problem
    from sketch2pose.solve import SolverConfig, solve

    out = {}
    for method in ("agent+refine", "refine"):
        rows = []
        for f in sorted(problems_dir.glob("*.json")):
            if f.name.endswith(".truth.json"):
                continue
            problem = load_problem(f)
            result = solve(problem, SolverConfig(method=method, model=model), progress=False)
            truth = load_poses(f.with_suffix(".truth.json"))
            for s in result.steps:
                part = problem.part(s.part)
                e = pose_errors(
                    s.pose, truth[s.part], part.mesh.vertices, symmetry=part.symmetry, units_per_px=problem.camera.units_per_px
                )
                rows.append(
                    {
                        "problem": f.stem,
                        "seconds": s.seconds,
                        "renders": s.renders,
                        "agent_steps": s.agent_steps,
                        "depth_rule": s.depth_rule,
                        **e.as_dict(),
                        "adds_ok": bool(e.adds < 0.1 * e.diameter),
                    }
                )
        out[method] = {"problems": rows, "adds_pass": sum(r["adds_ok"] for r in rows), "n": len(rows)}
    return out


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def _markdown(results: dict) -> str:
    lines = ["# Evaluation", ""]
    if results.get("lookahead", 1) > 1:
        lines.extend(
            [
                f"The model's experiments ran its policy with a lookahead of {results['lookahead']} candidates per step "
                "(`sketch2pose.lookahead`: the mean action and samples of the policy's Gaussian, each drawn, the one "
                "closest to the goal sketch taken); Table 1 and the ablation compare the policies alone.",
                "",
            ]
        )
    if results.get("fine"):
        f = results["fine"]
        lines.extend(
            [
                f"Where the stop test fired, the fine stage `{f['model']}` (lookahead {f['lookahead']}) took over on its zoomed "
                "view (`sketch2pose.fine`); the errors are those of its closest drawing, steps and drawings include it "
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
                stages = f", stages {' + '.join(v['train_stages'])}" if v.get("train_stages") else ""
                k = f"{k} ({v['train_timesteps']} RL steps, {wall / 60:.0f} min training{stages})"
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


MODEL_FREE = ("fig8_sweep",)  # experiments whose models are their own runs, not --model


def evaluate(
    model_path: Path,
    out: Path,
    experiments: tuple[str, ...] = EXPERIMENTS,
    n: int = 50,
    runs_dir: Path = Path("runs"),
    freecad_dir: Path | None = None,
    lookahead: int = 1,
    fine_model: Path | None = None,
    fine_lookahead: int = 1,
) -> dict:
    """Run `experiments` with `n` episodes per setting into `out`. With lookahead k > 1 the
    model's experiments (fig8, fig9, sec45, robustness) run its policy under a `Lookahead` of k
    candidates per step, and with `fine_model` its fine stage (`sketch2pose.fine`, with
    `fine_lookahead` candidates per step) takes over where the stop test fires; table1 and
    ablation compare the trained policies as they are."""
    from tqdm import tqdm

    out.mkdir(parents=True, exist_ok=True)
    model = _load(model_path)
    if lookahead > 1:
        model = Lookahead(model, lookahead)
    if fine_model is not None:
        model = TwoStage(model, FineStage.load(fine_model, fine_lookahead))
    model_dir = model_path.parent
    import hashlib

    digest = hashlib.sha256(Path(model_path).read_bytes()).hexdigest()
    results: dict = {"model": str(model_path), "model_sha256": digest, "episodes_per_setting": n, "lookahead": lookahead}
    results["fine"] = None
    if fine_model is not None:
        fine_digest = hashlib.sha256(Path(fine_model).read_bytes()).hexdigest()
        results["fine"] = {"model": str(fine_model), "model_sha256": fine_digest, "lookahead": fine_lookahead}
    path = out / "evaluation.json"
    if path.is_file():
        # The same model file (by content) and episode count: the experiments not rerun keep
        # their earlier results; anything else (another model, an unreadable file) starts afresh.
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("episodes_per_setting") == n:
            same_fine = old.get("fine") == results["fine"]
            if old.get("model_sha256") == digest and old.get("lookahead", 1) == lookahead and same_fine:
                results = {**old, **results}
            else:  # the fine-tunes of Fig. 8's sweep are their own models: another --model keeps them
                results.update({k: old[k] for k in MODEL_FREE if k in old})
    for exp in tqdm(experiments, desc="evaluate"):
        if exp == "table1":
            results[exp] = run_table1(model_path, runs_dir, n)
        elif exp == "ablation":
            results[exp] = run_ablation(model_path, runs_dir, n)
        elif exp == "fig7":
            results[exp] = run_fig7(model_path, runs_dir, out)
        elif exp == "fig8":
            results[exp] = run_fig8(model, model_dir, n, out)
        elif exp == "fig8_sweep":
            results[exp] = run_fig8_sweep(runs_dir, n, out)
        elif exp == "fig9":
            results[exp] = run_fig9(model, model_dir, n, out)
        elif exp == "sec45":
            results[exp] = run_sec45(model, model_dir, n)
        elif exp == "step_error":
            results[exp] = run_step_error(model, model_dir, n)
        elif exp == "robustness":
            results[exp] = run_robustness(model, model_dir, n, out)
        elif exp == "freecad" and freecad_dir is not None and freecad_dir.is_dir():
            results[exp] = run_freecad(freecad_dir, model_path)
        path.write_text(json.dumps(results, indent=1, default=float))  # keep what is done
    path.write_text(json.dumps(results, indent=1, default=float))  # also with no experiment run: as the markdown
    (out / "evaluation.md").write_text(_markdown(results))
    return results
