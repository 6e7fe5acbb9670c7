"""Running a trained agent (or the expert) for episodes and summarising them."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sketch2pose.envs.match_sketch import MatchSketchEnv


@dataclass(frozen=True)
class EpisodeResult:
    """One episode.

    Attributes:
        task: the task key.
        success: the drawing distance fell under the threshold.
        steps: agent steps taken.
        distance: final drawing distance [px].
        rotation_error_deg: final rotation error (symmetry-aware) [deg].
        translation_error_plane_frac: final centre error in the drawing plane [fraction of size].
        translation_error_view: final centre error along view_dir [units].
        return_: sum of rewards.
        drawings: drawings of the moved part rendered: the start's, one per step, and the
            candidates a lookahead tried (`sketch2pose.agents.lookahead`).
        fine_steps: steps of a fine stage (`sketch2pose.agents.fine_stage`; included in `steps`).
        fine_success: its stop test fired; None where no fine stage ran. With a fine stage the
            errors are those of its closest drawing and `distance` stays the coarse stage's.
    """

    task: str
    success: bool
    steps: int
    distance: float
    rotation_error_deg: float
    translation_error_plane_frac: float
    translation_error_view: float
    return_: float
    drawings: int = 0
    fine_steps: int = 0
    fine_success: bool | None = None


def is_recurrent(model: object) -> bool:
    return bool(getattr(model, "recurrent", False)) or type(model).__name__ == "RecurrentPPO"


@dataclass(frozen=True, eq=False)
class Playback:
    """What `play` saw.

    Attributes:
        info: the last step's info (the reset's when no step ran).
        best: the info of the closest drawing to the goal (the start counts; steps where the part
            left the view do not).
        T_best: the moved part's pose at `best` [4x4, local to world].
        return_: sum of rewards.
        steps: steps taken.
    """

    info: dict
    best: dict
    T_best: np.ndarray
    return_: float
    steps: int


def play(env: MatchSketchEnv, act: Callable, obs: dict, info: dict, max_steps: int | None = None) -> Playback:
    """The episode loop: from a reset's (obs, info), act(obs, state, episode_start) -> (action,
    state) until the environment ends the episode or `max_steps` steps have run."""
    state, start, total, n = None, np.ones((1,), bool), 0.0, 0
    best, T_best = info, env.T_current.copy()
    while max_steps is None or n < max_steps:
        action, state = act(obs, state, start)
        obs, r, term, trunc, info = env.step(action)
        n, total, start = n + 1, total + float(r), np.zeros((1,), bool)
        if info["distance"] < best["distance"] and not info["left_view"]:
            best, T_best = info, env.T_current.copy()
        if term or trunc:
            break
    return Playback(info, best, T_best, total, n)


def run_episode(env: MatchSketchEnv, act: Callable, seed: int | None, options: dict | None = None) -> EpisodeResult:
    """One episode with act(obs, state, episode_start) -> (action, state)."""
    obs, info = env.reset(seed=seed, options=options)
    run = play(env, act, obs, info)
    info = run.info
    return EpisodeResult(
        info["task"],
        bool(info["success"]),
        int(info["steps"]),
        float(info["distance"]),
        float(info["rotation_error_deg"]),
        float(info["translation_error_plane_frac"]),
        float(info["translation_error_view"]),
        run.return_,
        int(info["drawings"]),
    )


def model_actor(model: object, deterministic: bool = True) -> Callable:
    """act() for an SB3 / sb3-contrib model (LSTM state carried for RecurrentPPO)."""
    recurrent = is_recurrent(model)

    def act(obs, state, start):
        if recurrent:
            a, state = model.predict(obs, state=state, episode_start=start, deterministic=deterministic)
        else:
            a, _ = model.predict(obs, deterministic=deterministic)
        return (int(a) if np.ndim(a) == 0 else a), state

    return act


def expert_actor(env: MatchSketchEnv) -> Callable:
    return lambda obs, state, start: (env.expert_action(), None)


POSE_OK_DEG, POSE_OK_PLANE = 5.0, 0.05


def pose_ok(r: EpisodeResult) -> bool:
    """The true pose at the episode's end is right whether or not the stop test fired:
    rotation error <= POSE_OK_DEG [deg] and drawing-plane error <= POSE_OK_PLANE [size]. Under a
    perturbed goal drawing the distance cannot fall to the stop threshold; this still says
    whether the agent brought the part where the drawing shows it."""
    return r.rotation_error_deg <= POSE_OK_DEG and r.translation_error_plane_frac <= POSE_OK_PLANE


def summarise(results: list[EpisodeResult]) -> dict[str, float]:
    """Success rate (the stop test fired), pose-ok rate (`pose_ok`), mean steps (all episodes and
    successful ones), mean drawings rendered per episode and median errors; with a fine stage,
    the episodes it ran on and the share of them where its stop test fired."""
    if not results:
        return {"episodes": 0}
    ok = [r for r in results if r.success]
    fine = [r for r in results if r.fine_success is not None]
    extra = {"fine_runs": len(fine), "fine_stop_rate": float(np.mean([r.fine_success for r in fine]))} if fine else {}
    return {
        "episodes": len(results),
        "success_rate": len(ok) / len(results),
        "pose_ok_rate": float(np.mean([pose_ok(r) for r in results])),
        "mean_steps": float(np.mean([r.steps for r in results])),
        "mean_steps_success": float(np.mean([r.steps for r in ok])) if ok else float("nan"),
        "mean_drawings": float(np.mean([r.drawings for r in results])),
        "median_rotation_error_deg": float(np.median([r.rotation_error_deg for r in results])),
        "median_translation_error_plane_frac": float(np.median([r.translation_error_plane_frac for r in results])),
        "median_translation_error_view": float(np.median([r.translation_error_view for r in results])),
        "mean_return": float(np.mean([r.return_ for r in results])),
        **extra,
    }


def summary_line(row: dict[str, float]) -> str:
    """One line of a `summarise` row for benchmark printouts: success, pose ok, mean steps, mean
    drawings, median rotation [deg] and median drawing-plane error [% of the size]."""
    return (
        f"success {row['success_rate']:.2f}  pose ok {row['pose_ok_rate']:.2f}  steps {row['mean_steps']:5.1f}  "
        f"drawings {row['mean_drawings']:6.0f}  rot {row['median_rotation_error_deg']:5.2f} deg  "
        f"plane {100 * row['median_translation_error_plane_frac']:.2f} %"
    )
