"""MatchSketchEnv: move one part until its drawing matches the goal sketch (thesis section 3.3).

Observation (Dict of uint8, channel first, 255 = line, 0 = paper):
    goal    (2, H, W): the goal sketch; the goal's lines no placed part explains
    current (2, H, W): the current drawing; the same split
    diff    (2, H, W): |goal - current| (only with `EnvConfig.diff`)
The second channel weighs the moved part: a whole-drawing comparison is dominated by the parts
that do not move. "Explained" means within `residual_px` of the drawing of the placed parts alone,
which the solver knows as well as the environment (those parts are fixed), so the observation is
the same at solve time, where only the manual's sketch is given.

Action: see `sketch2pose.envs.actions` (camera axes; continuous Box(-1, 1, (6,)) or Discrete(12)).

Reward: r_n = d(G, C_{n-1}) - d(G, C_n) - time_penalty (+ success_bonus on success, - fail_penalty
when the part leaves the view), with d the configured distance of the second channels [px].
"""

from __future__ import annotations

import zlib
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, ClassVar

import cv2
import gymnasium as gym
import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.drawing.distance import moved_part_distance, thesis_distance
from sketch2pose.drawing.render import LineRenderer, LineStyle
from sketch2pose.drawing.scene import Scene
from sketch2pose.envs.actions import (
    ActionScale,
    apply_action,
    discrete_to_continuous,
    expert_action,
    nearest_symmetric_goal,
)
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.observation import observe
from sketch2pose.envs.spaces import action_space, observation_space
from sketch2pose.envs.tasks import PROCEDURAL, Task, assembly_tasks, procedural_task
from sketch2pose.errors import Sketch2PoseError


@dataclass(frozen=True, eq=False)
class _View:
    obs: np.ndarray  # (2, H, W) uint8 channels
    lines: np.ndarray  # (H, W) bool, every line
    moved: np.ndarray  # (H, W) bool, the moved part's lines (the goal's: those no placed part explains)


@dataclass
class _SceneEntry:
    scene: Scene
    renderer: LineRenderer


class MatchSketchEnv(gym.Env):
    """Goal-conditioned sketch matching for one part (see the module docstring)."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, config: EnvConfig | dict | None = None, render_mode: str | None = None, **overrides: Any) -> None:
        cfg = config if isinstance(config, EnvConfig) else EnvConfig.from_dict(config)
        if overrides:
            cfg = EnvConfig.from_dict({**cfg.to_dict(), **overrides})
        self.config = cfg
        self.render_mode = render_mode
        self.observation_space = observation_space(cfg)
        self.action_space = action_space(cfg)
        self._fixed_tasks = assembly_tasks([s for s in cfg.sources if s != PROCEDURAL])
        self._procedural = PROCEDURAL in cfg.sources
        self._scenes: OrderedDict[str, _SceneEntry] = OrderedDict()
        self._style = LineStyle.for_image(cfg.render_size)
        self.task: Task | None = None
        self._entry: _SceneEntry | None = None
        self.T_current = np.eye(4)
        self.T_goal = np.eye(4)
        self._steps = self._drawings = 0
        self._repeats_left = 0
        self._last_distance = 0.0
        self._goal: _View | None = None
        self._goal_dt: np.ndarray | None = None
        self._placed_dt: np.ndarray | None = None
        self._current: _View | None = None

    # -- tasks and scenes -----------------------------------------------------------------------
    def _pick_task(self) -> Task:
        n_fixed = len(self._fixed_tasks)
        w = self.config.procedural_weight
        if w is not None and self._procedural and n_fixed:
            k = n_fixed if self.np_random.random() < w else int(self.np_random.integers(n_fixed))
        else:
            k = int(self.np_random.integers(n_fixed + (1 if self._procedural else 0)))
        if k < n_fixed:
            return self._fixed_tasks[k]
        index = int(self.np_random.integers(self.config.procedural_pool))
        return procedural_task(self.config.procedural_seed, index, self.config.procedural_mates)

    def set_task(self, task: Task) -> None:
        """Use this task from the next reset on (the solver and the evaluation pick tasks)."""
        self._forced_task = task

    @property
    def camera(self):
        """The camera of the current episode's scene (set by reset)."""
        return self._entry.scene.camera

    def _scene_for(self, task: Task) -> _SceneEntry:
        entry = self._scenes.pop(task.key, None)
        if entry is None:
            cam = task.camera(self.config.render_size, self.config.motion_range)
            scene = Scene(task.parts, cam, task.units)
            entry = _SceneEntry(scene, LineRenderer(scene, self._style))
            while len(self._scenes) >= self.config.scene_cache:
                _, old = self._scenes.popitem(last=False)
                old.scene.close()
        self._scenes[task.key] = entry
        return entry

    # -- drawing --------------------------------------------------------------------------------
    def _draw(self, T_moved: np.ndarray) -> _View:
        """The current drawing: observation channels, its lines and the moved part's lines."""
        entry, task = self._entry, self.task
        d = entry.renderer.draw({**task.placed_poses, task.moved.name: T_moved}, owners=True)
        lines = d.lines
        moved = d.owners == len(task.placed)
        return _View(self._channels(lines, moved), lines, moved)

    def _channels(self, lines: np.ndarray, moved: np.ndarray) -> np.ndarray:
        k = self.config.supersample
        return np.stack([observe(lines, k), observe(moved, k)])

    def _goal_view(self, lines: np.ndarray) -> _View:
        """A goal sketch: its lines and the lines no placed part explains (the moved part's)."""
        res = lines & (self._placed_dt > self.config.residual_px * self.config.px_scale)
        return _View(self._channels(lines, res), lines, res)

    def _distance(self, current: _View) -> float:
        """d(G, C) [px]. "chamfer": the mean of the pooled distances from the current drawing's
        moved-part lines to the goal's lines and from the goal's unexplained lines to the current
        drawing's lines (the moved part's lines weigh, the placed parts' cancel); "thesis": the
        thesis's d on the whole drawings. The image diagonal when the moved part draws no line."""
        goal = self._goal
        if self.config.distance == "thesis":
            if not current.moved.any():
                return float(np.hypot(*current.lines.shape))
            return thesis_distance(goal.lines, current.lines)
        return moved_part_distance(self._goal_dt, goal.moved, current.lines, current.moved)

    def _get_obs(self) -> dict[str, np.ndarray]:
        obs = {"goal": self._goal.obs.copy(), "current": self._current.obs.copy()}
        if self.config.diff:
            obs["diff"] = cv2.absdiff(self._goal.obs, self._current.obs)
        return obs

    # -- sampling -------------------------------------------------------------------------------
    def _offset(
        self,
        T: np.ndarray,
        trans: tuple[float, float],
        rot: tuple[float, float],
        depth: bool,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """T moved by random per-axis offsets along the camera axes, magnitudes in the ranges
        (random numbers from rng, by default the env's)."""
        rng = self.np_random if rng is None else rng
        size = self.task.moved.size
        signs = rng.choice([-1.0, 1.0], size=6)
        mags = np.concatenate([rng.uniform(trans[0], trans[1], 3) * size, np.radians(rng.uniform(rot[0], rot[1], 3))])
        d = signs * mags
        if not depth:
            d[2] = 0.0
        cam = self._entry.scene.camera
        axes = np.stack([cam.screen_right, cam.screen_up, cam.view_dir])
        centre = self.task.moved.centre
        R = Rotation.from_rotvec(d[3:] @ axes).as_matrix() @ T[:3, :3]
        c = T[:3, :3] @ centre + T[:3, 3] + d[:3] @ axes
        out = np.eye(4)
        out[:3, :3] = R
        out[:3, 3] = c - R @ centre
        return out

    def _centre_view(self, center: np.ndarray | None) -> None:
        """Centre the view box (jittered around the goal unless given) and draw the placed parts."""
        scene, cfg = self._entry.scene, self.config
        if center is None:
            cam = scene.camera
            jitter = self.np_random.uniform(-1.0, 1.0, 2) * cfg.view_jitter_frac * self.task.moved.size
            centre_goal = self.T_goal[:3, :3] @ self.task.moved.centre + self.T_goal[:3, 3]
            center = centre_goal + jitter[0] * np.asarray(cam.screen_right) + jitter[1] * np.asarray(cam.screen_up)
        scene.set_camera_center(center)
        placed = self._entry.renderer.draw(self.task.placed_poses, parts=[p.name for p in self.task.placed]).lines
        self._placed_dt = cv2.distanceTransform((~placed).astype(np.uint8), cv2.DIST_L2, 3)
        scene.set_visible(None)

    def _reference_goal(self) -> np.ndarray:
        """The goal drawn as a user's drawing reaches the agent in the solver (see EnvConfig)."""
        from sketch2pose.drawing.perturb import PERTURBATIONS, reference_goal

        names = list(PERTURBATIONS)
        nuance = PERTURBATIONS[names[int(self.np_random.integers(len(names)))]]
        lines = reference_goal(self.task, self.T_goal, self._entry.scene.camera, nuance, self.np_random)
        # A nuance may wipe a tiny part's lines out of the box: fall back to the direct drawing.
        return lines if lines.any() else self._draw(self.T_goal).lines

    def _sample_goal(self) -> np.ndarray:
        cfg = self.config
        if cfg.goal_mode == "assembled":
            return self.task.T_goal.copy()
        rng = None
        if cfg.goal_pool is not None:
            # The k-th fixed goal of this task: the same numbers in every run and process.
            k = int(self.np_random.integers(cfg.goal_pool))
            if k == 0:
                return self.task.T_goal.copy()
            rng = np.random.default_rng([cfg.goal_seed, zlib.crc32(self.task.key.encode()), k])
        return self._offset(self.task.T_goal, (0.0, cfg.goal_translation_frac), (0.0, cfg.goal_rotation_deg), False, rng)

    # -- gym API --------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        options = options or {}
        forced = options.get("task") or getattr(self, "_forced_task", None)
        if forced is not None:
            self.task = forced
        else:
            if seed is not None or self.task is None or self._repeats_left <= 0:
                self.task = self._pick_task()
                self._repeats_left = self.config.task_repeats
            self._repeats_left -= 1
        self._entry = self._scene_for(self.task)
        cfg = self.config
        self.T_goal = options["T_goal"] if "T_goal" in options else self._sample_goal()
        self._centre_view(options.get("view_center"))
        if "goal_sketch" in options:  # a given drawing (robustness tests, the solver)
            self._goal = self._goal_view(self._check_sketch(options["goal_sketch"]))
        elif cfg.reference_goal_weight > 0 and self.np_random.random() < cfg.reference_goal_weight:
            self._goal = self._goal_view(self._reference_goal())
        else:
            self._goal = self._goal_view(self._draw(self.T_goal).lines)
        self._goal_dt = cv2.distanceTransform((~self._goal.lines).astype(np.uint8), cv2.DIST_L2, 3)
        if "T_start" in options:
            self.T_current = np.asarray(options["T_start"], float).copy()
        else:
            depth = cfg.depth_offset and cfg.depth_action
            self.T_current = self._offset(self.T_goal, cfg.start_translation_frac, cfg.start_rotation_deg, depth)
        self._steps = 0
        self._drawings = 1
        self._current = self._draw(self.T_current)
        self._last_distance = self._distance(self._current)
        return self._get_obs(), self._info(self._last_distance)

    def _check_sketch(self, lines: np.ndarray) -> np.ndarray:
        lines = np.asarray(lines, bool)
        n = self.config.render_size
        if lines.shape != (n, n):
            raise Sketch2PoseError(f"goal sketch must be {n}x{n} px (the env's render_size), got {lines.shape}")
        if not lines.any():
            raise Sketch2PoseError("goal sketch is blank: it has no line pixels")
        return lines

    def _next_pose(self, action: np.ndarray | int) -> np.ndarray:
        cfg = self.config
        a = discrete_to_continuous(int(action)) if cfg.action_type == "discrete" else np.asarray(action, np.float32)
        if not cfg.depth_action:
            a = self.drop_depth(a)
        return apply_action(self.T_current, self.task.moved.centre, a, self._entry.scene.camera, self.action_scale)

    def preview(self, action: np.ndarray | int) -> float:
        """The drawing distance d(G, C') [px] that `action` would give, without taking it: no
        step counted, no reward, the pose unchanged. It needs only the goal sketch and the parts,
        as at solve time, so a controller may score moves by it (`sketch2pose.agents.lookahead`); each
        call is one more drawing (counted in info["drawings"])."""
        self._drawings += 1
        return self._distance(self._draw(self._next_pose(action)))

    def step(self, action: np.ndarray | int) -> tuple[dict, float, bool, bool, dict]:
        cfg = self.config
        self.T_current = self._next_pose(action)
        self._steps += 1
        self._drawings += 1
        self._current = self._draw(self.T_current)
        d = self._distance(self._current)
        reward, terms = self._get_reward(d)
        terminated = terms["success"] or terms["left_view"]
        truncated = not terminated and self._steps >= cfg.max_steps
        info = self._info(d)
        info.update(terms)
        return self._get_obs(), reward, terminated, truncated, info

    def _get_reward(self, d: float) -> tuple[float, dict]:
        cfg = self.config
        improvement = self._last_distance - d
        self._last_distance = d
        success = bool(d <= cfg.success_px * cfg.px_scale)
        left = not self._in_view()
        terminal = cfg.success_bonus if success else (-cfg.fail_penalty if left else 0.0)
        reward = improvement - cfg.time_penalty + terminal
        terms = {
            "reward_improvement": float(improvement),
            "reward_time": -cfg.time_penalty,
            "reward_terminal": float(terminal),
            "success": success,
            "left_view": left,
        }
        return float(reward), terms

    def _in_view(self) -> bool:
        c = self.T_current[:3, :3] @ self.task.moved.centre + self.T_current[:3, 3]
        return bool(self._entry.scene.camera.in_view(c[None])[0])

    @property
    def action_scale(self) -> ActionScale:
        cfg = self.config
        return ActionScale(cfg.max_translation_frac * self.task.moved.size, cfg.max_rotation_deg, cfg.action_frame)

    def pose_error(self) -> dict[str, float]:
        """True errors of the current pose (symmetry-aware): rotation [deg], centre translation in
        the drawing plane and along view_dir [units and fraction of the part size]."""
        part = self.task.moved
        goal = nearest_symmetric_goal(self.T_current, self.T_goal, part.symmetry)
        R = goal[:3, :3] @ self.T_current[:3, :3].T
        rot = float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))))
        delta = (goal[:3, :3] - self.T_current[:3, :3]) @ part.centre + goal[:3, 3] - self.T_current[:3, 3]
        v = np.asarray(self._entry.scene.camera.view_dir)
        along = float(delta @ v)
        plane = float(np.linalg.norm(delta - along * v))
        return {
            "rotation_error_deg": rot,
            "translation_error_plane": plane,
            "translation_error_view": abs(along),
            "translation_error_plane_frac": plane / part.size,
        }

    def _info(self, d: float) -> dict:
        info = {"distance": float(d), "steps": self._steps, "drawings": self._drawings, "task": self.task.key}
        return {**info, **self.pose_error()}

    def expert_action(self) -> np.ndarray | int:
        """The expert's action now (continuous, or the nearest discrete one)."""
        from sketch2pose.envs.actions import expert_discrete

        a = expert_action(
            self.T_current,
            self.T_goal,
            self.task.moved.centre,
            self.task.moved.symmetry,
            self._entry.scene.camera,
            self.action_scale,
        )
        if not self.config.depth_action:
            a = self.drop_depth(a)
        return expert_discrete(a) if self.config.action_type == "discrete" else a

    def drop_depth(self, a: np.ndarray) -> np.ndarray:
        """The action without its translation along view_dir: component 2 in camera axes; in
        world axes the translation's projection on view_dir (zeroing world z instead would leave
        the unobservable direction free and forbid a visible one)."""
        a = np.array(a, np.float32)
        if self.config.action_frame == "camera":
            a[2] = 0.0
        else:
            v = np.asarray(self._entry.scene.camera.view_dir, float)
            a[:3] = np.clip(a[:3] - (a[:3] @ v) * v, -1.0, 1.0)
        return a

    def render(self) -> np.ndarray | None:
        """RGB overlay: goal-only lines blue, current-only red, shared black."""
        if self.render_mode != "rgb_array":
            return None
        from sketch2pose.drawing.viz import overlay

        return overlay(self._goal.lines, self._current.lines)

    def close(self) -> None:
        for entry in self._scenes.values():
            entry.scene.close()
        self._scenes.clear()
        super().close()
