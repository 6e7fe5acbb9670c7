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
from dataclasses import dataclass
from pathlib import Path

from sketch2pose.agents.fine_stage import FineStage, TwoStage
from sketch2pose.agents.lookahead import Lookahead
from sketch2pose.agents.models import load_model, read_config, sha256
from sketch2pose.agents.rollout import summarise
from sketch2pose.cad.partgen import DEFAULT_MATES
from sketch2pose.distributed import Pool
from sketch2pose.drawing.perturb import PERTURBATIONS
from sketch2pose.errors import Sketch2PoseError, choices_message
from sketch2pose.experiments.protocol import (
    BENCH_START,
    FREECAD_SAMPLE,
    NEW_GOALS,
    STEP_ERROR_OFFSETS,
    display_path,
    env_config,
    episodes,
    step_errors,
)
from sketch2pose.experiments.report import bar_plot, markdown, plt_agg, sweep_label, sweep_plot
from sketch2pose.geometry.poses import pose_errors
from sketch2pose.problem import load_poses, load_problem
from sketch2pose.progress import Bar

log = logging.getLogger(__name__)
SWEEP_GOALS = ("1", "4", "16", "all")
BASELINE_RUNS = ("dqn", "ppo_discrete", "ppo", "ppo_lstm_scratch")  # Table 1: same budget, no warm start
MODEL_FREE = ("fig8_sweep",)  # experiments whose models are their own runs, not --model
__all__ = ["EXPERIMENTS", "FREECAD_SAMPLE", "Run", "evaluate"]


@dataclass(frozen=True)
class Run:
    """What every experiment is handed.

    Attributes:
        model: the agent under test: a model, a `Lookahead` over one or a `TwoStage`.
        model_path: its model.zip (the config.yaml beside it gives its environment).
        runs_dir: where the baselines' and sweeps' training runs are (runs/<config name>).
        n: episodes per setting.
        out: the folder plots are written to.
        freecad_dir: the FreeCAD-drawn problems, or None.
        pool: where the episodes run (`sketch2pose.distributed.Pool`; None: this process).
    """

    model: object
    model_path: Path
    runs_dir: Path
    n: int
    out: Path
    freecad_dir: Path | None
    pool: Pool | None = None


def training_budget(model_path: Path) -> dict:
    """What training a saved agent took, from the records beside it (and in `init_from/` for a
    shipped two-stage agent): RL steps, expert-labelled warm-start states, wall time [s], stages."""
    stages = [d for d in (model_path.parent / "init_from", model_path.parent) if (d / "summary.json").is_file()]
    if not stages:
        return {}
    out: dict = {"train_timesteps": 0, "train_expert_states": 0, "train_wall_seconds": 0.0, "train_stages": []}
    for d in stages:
        s = json.loads((d / "summary.json").read_text())
        ws = (read_config(d / "model.zip").get("warm_start") or {}) if (d / "config.yaml").is_file() else {}
        out["train_timesteps"] += s.get("timesteps") or 0
        out["train_expert_states"] += int(ws.get("steps_per_round", 0)) * int(ws.get("rounds", 0))
        out["train_wall_seconds"] += s.get("wall_seconds_total") or 0.0
        out["train_stages"].append(s.get("name"))
    return out


def table1(run: Run) -> dict:
    """The thesis's Table 1: the baselines (runs/<name>) and the shipped agent on the seen assemblies, new goals."""
    main_model, runs_dir, n = run.model_path, run.runs_dir, run.n
    rows = {}
    candidates = [(name, runs_dir / name / "model.zip") for name in BASELINE_RUNS] + [("ppo_lstm (shipped)", main_model)]
    for name, path in candidates:
        if not path.is_file():
            rows[name] = {"missing": display_path(path)}
            continue
        model = load_model(path)
        cfg = env_config(path, sources=("seen",), **BENCH_START, **NEW_GOALS)
        rows[name] = summarise(episodes(model, cfg, n, pool=run.pool))
        rows[name].update(training_budget(path))
    return rows


def ablation(run: Run) -> dict:
    """Warm start or not (ppo_lstm vs ppo_lstm_scratch, same RL steps); seen pairs vs procedural
    parts for the warm start (ppo_lstm_seen vs ppo_lstm_proc_small, same samples); each on the
    seen assemblies with new goals and on the unseen assemblies."""
    main_model, runs_dir, n = run.model_path, run.runs_dir, run.n
    runs = {
        "with warm start (shipped ppo_lstm)": main_model,
        "without warm start (ppo_lstm_scratch)": runs_dir / "ppo_lstm_scratch" / "model.zip",
        "warm start on seen pairs only (ppo_lstm_seen)": runs_dir / "ppo_lstm_seen" / "model.zip",
        "warm start on procedural + seen (ppo_lstm_proc_small)": runs_dir / "ppo_lstm_proc_small" / "model.zip",
    }
    rows = {}
    for name, path in runs.items():
        if not path.is_file():
            rows[name] = {"missing": display_path(path)}
            continue
        model = load_model(path)
        for split, extra in (("seen, new goals", NEW_GOALS), ("unseen", {})):
            cfg = env_config(path, sources=(split.split(",")[0],), **BENCH_START, **extra)
            rows[f"{name}; {split}"] = summarise(episodes(model, cfg, n, pool=run.pool))
    return rows


def fig7(run: Run) -> dict:
    """Trajectory length per training episode (TensorBoard charts/episode_length): the baselines, the shipped agent's stages."""
    main_model, runs_dir, out = run.model_path, run.runs_dir, run.out
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    curves = {}
    dirs = [(name, runs_dir / name) for name in BASELINE_RUNS]
    shipped_cfg = main_model.parent / "config.yaml"
    if shipped_cfg.is_file():
        # the shipped agent's own run folder, named by its config (e.g. runs/agent_stage2)
        spec = read_config(main_model)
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
        plt = plt_agg()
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


def fig8(run: Run) -> dict:
    """Fig. 8: new goal configurations (positions, orientations, both) on the seen assemblies."""
    model, n, out = run.model, run.n, run.out
    settings = {
        "training goal (assembled)": {},
        "same orientation, new positions": {"goal_mode": "sampled", "goal_translation_frac": 0.2, "goal_rotation_deg": 0.0},
        "new orientations, same position": {"goal_mode": "sampled", "goal_translation_frac": 0.0, "goal_rotation_deg": 30.0},
        "new positions and orientations": NEW_GOALS,
    }
    res = {
        k: summarise(episodes(model, env_config(run.model_path, sources=("seen",), **BENCH_START, **v), n, pool=run.pool))
        for k, v in settings.items()
    }
    bar_plot(res, "Fig. 8: new goal configurations (seen assemblies)", out / "fig8_goals.png")
    return res


def fig8_sweep(run: Run) -> dict:
    """Each run of the sweep (runs/fig8_goals_K) on its own training goals and on new goals
    (sampled afresh every episode, NEW_GOALS), the seen assemblies, benchmark starts."""
    runs_dir, n, out = run.runs_dir, run.n, run.out
    rows: dict = {}
    for k in SWEEP_GOALS:
        path = runs_dir / f"fig8_goals_{k}" / "model.zip"
        if not path.is_file():
            rows[sweep_label(None if k == "all" else int(k))] = {"missing": display_path(path)}
            continue
        model = load_model(path)
        pool = read_config(path)["env"].get("goal_pool")
        own = {**NEW_GOALS, "goal_pool": pool}
        label = sweep_label(pool)
        for setting, extra in (("training goals", own), ("new goals", {**NEW_GOALS, "goal_pool": None})):
            rows[f"{label}; {setting}"] = summarise(
                episodes(model, env_config(path, sources=("seen",), **BENCH_START, **extra), n, pool=run.pool)
            )
    done = [k for k in rows if "success_rate" in rows[k]]
    if done:
        sweep_plot(rows, out / "fig8_sweep.png")
    return rows


def fig9(run: Run) -> dict:
    """Fig. 9: work pieces (seen, procedural pools, unseen assemblies, multi-step)."""
    model, n, out = run.model, run.n, run.out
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
    res = {
        k: summarise(episodes(model, env_config(run.model_path, **BENCH_START, **v), n, pool=run.pool))
        for k, v in settings.items()
    }
    bar_plot(res, "Fig. 9: work pieces", out / "fig9_workpieces.png")
    return res


def sec45(run: Run) -> dict:
    """The seen assemblies with new goals and the unseen ones; the unseen row also split by step
    task ("unseen: knob_stud/stud"), as two pairs behind one rate hide which of them fails."""
    model, n = run.model, run.n
    unseen = episodes(model, env_config(run.model_path, sources=("unseen",), **BENCH_START), n, pool=run.pool)
    rows = {
        "seen, new goals": summarise(
            episodes(model, env_config(run.model_path, sources=("seen",), **BENCH_START, **NEW_GOALS), n, pool=run.pool)
        ),
        "unseen, assembled goals": summarise(unseen),
    }
    for task in sorted({r.task for r in unseen}):
        rows[f"unseen: {task}"] = summarise([r for r in unseen if r.task == task])
    return rows


def step_error(run: Run) -> dict:
    """The first action's error relative to the expert's at growing start offsets (`step_errors`)."""
    model, n = run.model, run.n
    rows = {}
    for off in STEP_ERROR_OFFSETS:
        cfg = env_config(
            run.model_path, sources=("seen",), start_translation_frac=(off / 100, off / 100), start_rotation_deg=(off, off)
        )
        rows[f"{off:g} deg / {off:g} % per axis"] = step_errors(model, cfg, n)
    return rows


def robustness(run: Run) -> dict:
    """Nuances of the reference drawing (`sketch2pose.drawing.perturb.PERTURBATIONS`), seen assemblies."""
    model, n, out = run.model, run.n, run.out
    cfg = env_config(run.model_path, sources=("seen",), **BENCH_START)
    res = {k: summarise(episodes(model, cfg, n, goal_transform=f, pool=run.pool)) for k, f in PERTURBATIONS.items()}
    bar_plot(res, "Robustness to the reference drawing (seen assemblies)", out / "robustness.png")
    return res


def freecad(run: Run) -> dict | None:
    """The FreeCAD-drawn problems solved end to end, by agent + refinement and by the optimiser alone."""
    problems_dir, model = run.freecad_dir, run.model_path
    if problems_dir is None or not problems_dir.is_dir():
        return None
    from sketch2pose.solver.solve import SolverConfig, solve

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
                    s.pose, truth[s.part], part.mesh.vertices, symmetry=part.symmetry, surface=part.mesh,
                    units_per_px=problem.camera.units_per_px,
                )  # fmt: skip
                rows.append(
                    {
                        "problem": f.stem,
                        "seconds": s.seconds,
                        "renders": s.renders,
                        "agent_steps": s.agent_steps,
                        "depth_rule": s.depth_rule,
                        **e.as_dict(),
                        "adds_ok": e.within(),
                    }
                )
        out[method] = {"problems": rows, "adds_pass": sum(r["adds_ok"] for r in rows), "n": len(rows)}
    return out


EXPERIMENTS: dict[str, Callable[[Run], dict | None]] = {
    "table1": table1,
    "ablation": ablation,
    "fig7": fig7,
    "fig8": fig8,
    "fig8_sweep": fig8_sweep,
    "fig9": fig9,
    "sec45": sec45,
    "step_error": step_error,
    "robustness": robustness,
    "freecad": freecad,
}


def evaluate(
    model_path: Path,
    out: Path,
    experiments: tuple[str, ...] | None = None,
    n: int = 50,
    runs_dir: Path = Path("runs"),
    freecad_dir: Path | None = None,
    lookahead: int = 1,
    fine_model: Path | None = None,
    fine_lookahead: int = 1,
    pool: Pool | None = None,
) -> dict:
    """Run `experiments` with `n` episodes per setting into `out`. With lookahead k > 1 the
    model's experiments (fig8, fig9, sec45, robustness) run its policy under a `Lookahead` of k
    candidates per step, and with `fine_model` its fine stage (`sketch2pose.agents.fine_stage`, with
    `fine_lookahead` candidates per step) takes over where the stop test fires; table1 and
    ablation compare the trained policies as they are. With a `pool` on Ray the episodes of each
    setting are spread over its workers; the tables are those of one process (seeds per episode)."""
    experiments = tuple(EXPERIMENTS) if experiments is None else experiments
    out.mkdir(parents=True, exist_ok=True)
    model = load_model(model_path)
    if lookahead > 1:
        model = Lookahead(model, lookahead)
    if fine_model is not None:
        model = TwoStage(model, FineStage.load(fine_model, fine_lookahead))
    digest = sha256(model_path)
    results: dict = {"model": display_path(model_path), "model_sha256": digest, "episodes_per_setting": n, "lookahead": lookahead}
    results["fine"] = None
    if fine_model is not None:
        results["fine"] = {"model": display_path(fine_model), "model_sha256": sha256(fine_model), "lookahead": fine_lookahead}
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
    bad = [e for e in experiments if e not in EXPERIMENTS]
    if bad:
        raise Sketch2PoseError(choices_message("experiment", bad[0], tuple(EXPERIMENTS)))
    pool = pool or Pool()
    run = Run(model, Path(model_path), Path(runs_dir), n, out, freecad_dir, pool)
    with pool:
        bar = Bar(experiments, desc="evaluate", unit="experiment")
        for exp in bar:
            bar.note(exp)
            rows = EXPERIMENTS[exp](run)
            if rows is not None:
                results[exp] = rows
            path.write_text(json.dumps(results, indent=1, default=float))  # keep what is done
    path.write_text(json.dumps(results, indent=1, default=float))  # also with no experiment run: as the markdown
    (out / "evaluation.md").write_text(markdown(results))
    return results
