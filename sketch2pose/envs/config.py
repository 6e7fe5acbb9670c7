"""EnvConfig: the settings of MatchSketchEnv, validated once where they enter."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from sketch2pose import schema
from sketch2pose.cad.partgen import DEFAULT_MATES, MATES
from sketch2pose.envs.actions import FRAMES
from sketch2pose.errors import Sketch2PoseError, choices_message

DISTANCES = ("chamfer", "thesis")
ACTION_TYPES = ("continuous", "discrete")
GOAL_MODES = ("assembled", "sampled")


# Types and ranges of the settings read from configs (validated where they enter, `from_dict`).
_INTS = {
    "procedural_pool": (1, 10**6), "procedural_seed": (0, 2**32 - 1), "image_size": (32, 512), "supersample": (1, 8),
    "goal_pool": (1, 10**6), "goal_seed": (0, 2**32 - 1), "max_steps": (1, 10**6), "scene_cache": (1, 1000),
    "task_repeats": (1, 10**6),
}  # fmt: skip
_FLOATS = {
    "procedural_weight": (0.0, 1.0), "max_translation_frac": (0.0, 10.0), "max_rotation_deg": (0.0, 180.0),
    "goal_translation_frac": (0.0, 10.0), "goal_rotation_deg": (0.0, 180.0), "success_px": (0.0, 1e3),
    "time_penalty": (-1e6, 1e6), "success_bonus": (-1e6, 1e6), "fail_penalty": (-1e6, 1e6), "residual_px": (0.0, 1e3),
    "motion_range": (0.0, 100.0), "view_jitter_frac": (0.0, 10.0), "reference_goal_weight": (0.0, 1.0),
}  # fmt: skip
_PAIRS = {"start_translation_frac": (0.0, 10.0), "start_rotation_deg": (0.0, 180.0)}
_NAMES = ("sources", "procedural_mates")
_NULLABLE = ("procedural_weight", "goal_pool")


def _checked(key: str, value: Any) -> Any:
    """A setting's value in the type the dataclass holds; Sketch2PoseError naming `env.key` otherwise."""
    where = f"env setting {key}"
    if value is None and key in _NULLABLE:
        return None
    if key in _INTS:
        return schema.integer(value, where, Sketch2PoseError, lo=_INTS[key][0], hi=_INTS[key][1])
    if key in _FLOATS:
        return schema.number(value, where, Sketch2PoseError, lo=_FLOATS[key][0], hi=_FLOATS[key][1])
    if key in _PAIRS:
        lo, hi = _PAIRS[key]
        pair = schema.vector(value, where, Sketch2PoseError, n=2, max_abs=hi)
        if not lo <= pair[0] <= pair[1]:
            raise Sketch2PoseError(f"{where} must be [low, high] with {lo:g} <= low <= high <= {hi:g}, got {list(pair)}")
        return pair
    if key in _NAMES:
        items = [value] if isinstance(value, str) else value
        if not isinstance(items, (list, tuple)) or not all(isinstance(x, str) for x in items):
            raise Sketch2PoseError(f"{where} must be a name or a list of names, got {value!r}"[:200])
        return tuple(items)
    if isinstance(getattr(EnvConfig, key, None), bool) and not isinstance(value, bool):
        raise Sketch2PoseError(f"{where} must be true or false, got {value!r}"[:200])
    if isinstance(getattr(EnvConfig, key, None), str) and not isinstance(value, str):
        raise Sketch2PoseError(f"{where} must be a string, got {value!r}"[:200])
    return value


@dataclass(frozen=True)
class EnvConfig:
    """Settings of MatchSketchEnv.

    Attributes:
        sources: task sources: assembly names, splits ("seen", "unseen", "multi") or "procedural".
        procedural_pool: number of procedural pairs drawn from [0, pool).
        procedural_weight: share of the episodes drawn from the procedural pool when the sources
            mix named tasks and "procedural" (None: the pool counts as one task among the named
            ones, so with the 10 seen pairs only 1 episode in 11 is procedural).
        procedural_seed: seed of the procedural pool.
        procedural_mates: how a procedural pair's moved part meets its base (`partgen.MATES`:
            "hole", "top", "slot", "under"); the default two keep the pool of agents trained
            before the other mates existed.
        image_size: drawing side [px]. 64 by default: the CNN's cost grows with the pixel count and
            PPO-LSTM on 2 CPU cores needs thousands of steps per minute; 224 works.
        supersample: the environment draws, compares and tests success at image_size x this
            (`render_size`) and hands the agent the drawings averaged down to image_size (lines
            widened by one observation pixel first): grey levels keep where a line lies within a
            pixel. At 64 px binary, 3 deg moves the part's lines by a median 0.14 px
            (`benchmarks/stop_test.py`), mostly not at all, and the agent's step near the goal is
            noise (step error 1.8 x the expert's step at 3 deg). 1: binary drawings at image_size.
        action_type: "continuous" (Box(-1, 1, (6,))) or "discrete" (Discrete(12)).
        action_frame: "camera" (right, up, view_dir: in-plane moves are what the drawing shows) or
            "world" (x, y, z, as in the thesis).
        max_translation_frac: translation of a unit action [fraction of the moved part's size].
        max_rotation_deg: rotation of a unit action [deg].
        start_translation_frac: (lo, hi) per-axis start offset magnitude [fraction of size].
        start_rotation_deg: (lo, hi) per-axis start rotation magnitude [deg].
        depth_offset: also offset the start along view_dir (only with depth_action).
        depth_action: the third action component moves the part along view_dir. Off by default:
            the drawing shows depth only through hidden lines, so an agent acting on it drifts;
            the part then moves in the drawing plane and the solver settles depth by contact.
        goal_mode: "assembled" (the assembled pose) or "sampled" (around it within the ranges).
        goal_translation_frac: per-axis goal offset from the assembled pose [fraction of size].
        goal_rotation_deg: per-axis goal rotation from the assembled pose [deg].
        goal_pool: with goal_mode "sampled", draw each task's goal from this many fixed goals
            instead of a new one per episode: the assembled pose and goal_pool - 1 sampled ones
            (seeded by `goal_seed` and the task, the same in every run); the number of trained
            goals of Fig. 8. None: a new goal every episode.
        goal_seed: seed of the fixed goals.
        distance: "chamfer" or "thesis" (the thesis's d), on the moved part's lines.
        success_px: success when the distance falls under this [px at 64 px; scales with size].
        time_penalty: subtracted every step.
        success_bonus: added on success.
        fail_penalty: subtracted when the part leaves the view.
        max_steps: truncation.
        diff: add the difference image to the observation.
        residual_px: a line within this of a placed part's line is that part's [px at 64 px].
        motion_range: view box margin around the moved part at its goal [fraction of its size].
        view_jitter_frac: per-axis random shift of the view box centre from the goal's centre in
            the drawing plane [fraction of size] (at solve time the box is centred on an estimate).
        scene_cache: scenes kept open (each holds a GL context).
        task_repeats: draw a new task every this many resets; the resets between keep the task
            (and its scene) and draw a new goal, start and view jitter. Building a procedural
            pair's scene costs ~80 ms against ~17 ms for the rest of a reset, so with a pool far
            larger than `scene_cache` nearly every reset builds one; repeats cut that cost for
            data that wants many independent states (`BCConfig.independent_rounds`).
        reference_goal_weight: share of episodes whose goal is drawn the way the solver reads a
            user's drawing into the agent's view: at 224 px over the view box, with a random
            nuance (`perturb.PERTURBATIONS`, "clean" included), read by `load_sketch` and
            redrawn (`perturb.reference_goal`); the rest draw the goal directly at render_size.
            The agent trained on direct drawings only reads the redrawn ones worse (65 % -> 30 %
            success on the seen assemblies).
    """

    sources: tuple[str, ...] = ("procedural",)
    procedural_pool: int = 2000
    procedural_weight: float | None = None
    procedural_seed: int = 0
    procedural_mates: tuple[str, ...] = DEFAULT_MATES
    image_size: int = 64
    supersample: int = 1
    action_type: str = "continuous"
    action_frame: str = "camera"
    max_translation_frac: float = 0.15
    max_rotation_deg: float = 15.0
    start_translation_frac: tuple[float, float] = (0.0, 0.3)
    start_rotation_deg: tuple[float, float] = (0.0, 30.0)
    depth_offset: bool = True
    depth_action: bool = False
    goal_mode: str = "assembled"
    goal_translation_frac: float = 0.2
    goal_rotation_deg: float = 30.0
    goal_pool: int | None = None
    goal_seed: int = 0
    distance: str = "chamfer"
    success_px: float = 0.25
    time_penalty: float = 0.05
    success_bonus: float = 5.0
    fail_penalty: float = 5.0
    max_steps: int = 200
    diff: bool = False
    residual_px: float = 1.5
    motion_range: float = 0.6
    view_jitter_frac: float = 0.15
    scene_cache: int = 24
    task_repeats: int = 1
    reference_goal_weight: float = 0.0

    def __post_init__(self) -> None:
        for name, value, valid in (
            ("action_type", self.action_type, ACTION_TYPES),
            ("distance", self.distance, DISTANCES),
            ("goal_mode", self.goal_mode, GOAL_MODES),
            ("action_frame", self.action_frame, FRAMES),
        ):
            if value not in valid:
                raise Sketch2PoseError(choices_message(name, value, valid))
        if not self.sources:
            raise Sketch2PoseError("EnvConfig.sources is empty; give assembly names, splits or 'procedural'")
        bad_mates = [m for m in self.procedural_mates if m not in MATES]
        if not self.procedural_mates:
            raise Sketch2PoseError(f"procedural_mates is empty; valid choices: {', '.join(map(repr, MATES))}")
        if bad_mates:
            raise Sketch2PoseError(choices_message("procedural mate", bad_mates[0], MATES))
        if self.procedural_weight is not None and not 0.0 <= self.procedural_weight <= 1.0:
            raise Sketch2PoseError(f"procedural_weight must lie in [0, 1], got {self.procedural_weight}")
        if not 0.0 <= self.reference_goal_weight <= 1.0:
            raise Sketch2PoseError(f"reference_goal_weight must lie in [0, 1], got {self.reference_goal_weight}")
        if self.goal_pool is not None and self.goal_pool < 1:
            raise Sketch2PoseError(f"goal_pool must be at least 1 (or null for a new goal every episode), got {self.goal_pool}")
        if not isinstance(self.supersample, int) or not 1 <= self.supersample <= 8:
            raise Sketch2PoseError(f"supersample must be an integer in [1, 8], got {self.supersample}")
        if not isinstance(self.task_repeats, int) or self.task_repeats < 1:
            raise Sketch2PoseError(f"task_repeats must be a positive integer, got {self.task_repeats}")
        if self.image_size < 32:
            raise Sketch2PoseError(f"image_size must be at least 32 px, got {self.image_size}")

    @classmethod
    def from_dict(cls, spec: dict | None) -> EnvConfig:
        """Settings from a config's `env` mapping, each checked for its type and range."""
        if spec is not None and not isinstance(spec, dict):
            raise Sketch2PoseError(f"env settings must be a mapping of setting: value, got {spec!r}"[:200])
        spec = dict(spec or {})
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(spec) - names)
        if unknown:
            raise Sketch2PoseError(f"unknown env settings {unknown}; valid settings: {', '.join(sorted(names))}")
        return cls(**{k: _checked(k, v) for k, v in spec.items()})

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @property
    def render_size(self) -> int:
        """Side of the drawings the environment makes and compares [px]."""
        return self.image_size * self.supersample

    @property
    def px_scale(self) -> float:
        """Pixel thresholds are set for 64 px; this scales them to render_size."""
        return self.render_size / 64.0


def make_config(**overrides: Any) -> EnvConfig:
    """EnvConfig with overrides (a shorthand for scripts)."""
    return replace(EnvConfig(), **overrides)
