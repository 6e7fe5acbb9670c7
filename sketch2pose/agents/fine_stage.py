"""The fine stage: a second agent that takes over where the coarse agent's stop test fires and
reads the last degrees on a zoomed drawing.

Why: the coarse agent's view box is the part plus 0.6 x its size on every side, drawn at 64 px;
its stop test (0.25 px) accepts 5 deg errors in 70 % of poses and 8 deg in 20 %
(`benchmarks/stop_test.py`), and the coarse policy's steps near the goal are as coarse as the
drawing (median 6.5 deg at its stop). The fine agent (`training/configs/fine_stage.yaml`) is the same
network cloned on a box of the part plus 0.15 x its size, drawn at 128 px and averaged to 64, with
unit actions of 4 deg / 3 % of the size: errors look 3-4 x larger there.

The fine view is centred on the part where the coarse stage left it (at solve time the goal is
unknown; the part's current place is), the goal sketch drawn over that box. The fine stage keeps
the pose whose drawing came closest to the goal's in its own view (the start included): a
distance, not the true pose, picks it, as the solver could.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from sketch2pose.agents.rollout import EpisodeResult, play
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv

# The settings that make a fine agent's view and actions; the rest (tasks, goals, starts) come
# from the experiment's coarse configuration.
VIEW_SETTINGS = (
    "image_size",
    "supersample",
    "motion_range",
    "action_frame",
    "max_translation_frac",
    "max_rotation_deg",
    "max_steps",
)


@dataclass(frozen=True)
class FineStage:
    """A fine agent and its view.

    Attributes:
        agent: a trained model or a `sketch2pose.agents.lookahead.Lookahead` over one.
        view: the fine agent's training settings of `VIEW_SETTINGS` (a dict).
    """

    agent: object
    view: dict

    @classmethod
    def load(cls, model_path: Path, lookahead: int = 1) -> FineStage:
        """The fine agent saved at model_path with the `config.yaml` beside it."""
        from sketch2pose.agents.lookahead import Lookahead
        from sketch2pose.agents.models import load_agent

        saved = load_agent(model_path)
        spec = saved.config.get("env", {})
        defaults = EnvConfig()
        view = {k: spec.get(k, getattr(defaults, k)) for k in VIEW_SETTINGS}
        model = saved.model
        return cls(Lookahead(model, lookahead) if lookahead > 1 else model, view)

    def config(self, coarse: EnvConfig) -> EnvConfig:
        """The fine environment of an experiment: its tasks and goals, the fine agent's view."""
        return replace(coarse, **self.view, view_jitter_frac=0.0, reference_goal_weight=0.0)


def refine_episode(
    coarse_env: MatchSketchEnv,
    result: EpisodeResult,
    fine_env: MatchSketchEnv,
    act: Callable,
    seed: int,
    goal_sketch: Callable | None = None,
) -> EpisodeResult:
    """The fine stage after a coarse episode that ended in `coarse_env`: from the part's pose
    there, up to fine_env's max_steps steps of act(obs, state, start) -> (action, state), ending
    at its stop test or when the part leaves the fine view. Returns `result` with the errors of
    the fine stage's closest drawing (its start counts), its steps and drawings added.
    goal_sketch(camera) -> lines draws the goal at the fine view instead of the environment (a
    perturbed reference drawing)."""
    task, T = coarse_env.task, coarse_env.T_current.copy()
    options = {"task": task, "T_goal": coarse_env.T_goal, "T_start": T, "view_center": T[:3, :3] @ task.moved.centre + T[:3, 3]}
    if goal_sketch is not None:
        # The box is the fine view's: built by a first reset at the same centre.
        fine_env.reset(seed=seed, options=options)
        lines = goal_sketch(fine_env.camera)
        if not lines.any():  # the reference drawing shows nothing in the fine box: keep the coarse pose
            return replace(result, fine_success=False)
        options["goal_sketch"] = lines
    obs, info = fine_env.reset(seed=seed, options=options)
    run = play(fine_env, act, obs, info)
    info, best = run.info, run.best
    return replace(
        result,
        steps=result.steps + int(info["steps"]),
        rotation_error_deg=float(best["rotation_error_deg"]),
        translation_error_plane_frac=float(best["translation_error_plane_frac"]),
        translation_error_view=float(best["translation_error_view"]),
        drawings=result.drawings + int(info["drawings"]),
        fine_steps=int(info["steps"]),
        fine_success=bool(info["success"]),
    )


@dataclass(frozen=True)
class TwoStage:
    """The coarse agent (a model or a `Lookahead`) until its stop test fires, then `fine`."""

    coarse: object
    fine: FineStage


def split_agent(agent: object) -> tuple[object, FineStage | None]:
    """(the coarse agent, the fine stage or None) of an agent that may be a `TwoStage`."""
    return (agent.coarse, agent.fine) if isinstance(agent, TwoStage) else (agent, None)
