"""The agent stage of a solve: the trained policy moves the part from a start in its view box."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from sketch2pose.agents.lookahead import Lookahead, actor_for
from sketch2pose.agents.models import load_agent
from sketch2pose.agents.rollout import play
from sketch2pose.drawing.render import LineStyle
from sketch2pose.drawing.resample import resample_lines
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.envs.tasks import Task
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.geometry.camera import CameraSpec


class AgentRunner:
    """Runs the trained policy on one step's part from a start; one environment for the solve."""

    def __init__(self, model_path: Path, lookahead: int = 1, seed: int = 0) -> None:
        model_path = Path(model_path)
        if not model_path.is_file():
            raise Sketch2PoseError(
                f"agent model not found: {model_path}; train the shipped recipe with `sketch2pose train agent_stage1` "
                "then `sketch2pose train agent_stage2 --ship assets/models/ppo_lstm`, or solve with --method refine"
            )
        saved = load_agent(model_path)
        self.env = MatchSketchEnv(saved.env_config(max_steps=10_000))
        self.model = saved.model
        self.lookahead, self.seed = lookahead, seed

    def run(
        self, task: Task, sketch_centre: np.ndarray, cam: CameraSpec, T_start: np.ndarray, steps: int
    ) -> tuple[np.ndarray, int]:
        env, cfg = self.env, self.env.config
        view = task.camera(cfg.render_size, cfg.motion_range)
        c = T_start[:3, :3] @ task.moved.centre + T_start[:3, 3]
        view = replace(view, center_world=tuple(float(x) for x in c))
        goal = resample_lines(sketch_centre, cam, view, LineStyle.for_image(cfg.render_size).visible_width_px)
        if not goal.any():
            return T_start, 0
        obs, info = env.reset(
            seed=0, options={"task": task, "T_goal": T_start, "T_start": T_start, "goal_sketch": goal, "view_center": c}
        )
        agent = Lookahead(self.model, self.lookahead) if self.lookahead > 1 else self.model
        run = play(env, actor_for(agent, env, self.seed), obs, info, max_steps=steps)
        return run.T_best, run.steps

    def close(self) -> None:
        self.env.close()
