"""Algorithm 1 (thesis section 3.4): solve an assembly manual from its drawings.

For each step in order, with the parts placed so far fixed (one whole):
  1. coarse start: the quarter-turn orientations in world axes and in the known parts' frames,
     each drawn alone and slid over the sketch to where its lines fit best (every pixel shift at
     once), the best `starts` that look different kept;
  2. agent: the trained policy moves the part from each start in a 64 px view box around it
     until its drawing matches the step's sketch (the environment's stop test: drawings only);
  3. refinement: Nelder-Mead on the full-size drawing distance over the drawing-plane translation
     and the rotation (depth is not seen there);
  4. depth: seats along view_dir (the part fits into a placed part: a dip of the overlap
     profile), else contact positions (no penetration, touching a placed part), both from
     `sketch2pose.contact`, the hidden lines of the sketch choosing among them; with no contact
     in reach, the hidden lines alone along a depth grid;
  5. seat before shape: a pose that does not seat cleanly gives way to a near-equal drawing
     (another candidate, the pose turned end over end or tilted toward the viewer) that does.
The stop tests and choices use the drawings only, never ground truth.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation
from skimage.morphology import skeletonize
from tqdm import tqdm

from sketch2pose.camera import CameraSpec
from sketch2pose.distance import chamfer_distance, distance_to_lines, moved_part_distance, shifted_moved_distance
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.library import ASSETS_DIR
from sketch2pose.poses import pose_to_dict
from sketch2pose.problem import Problem
from sketch2pose.render import LineRenderer, LineStyle, _stamp
from sketch2pose.scene import Scene
from sketch2pose.sketch import canonical_lines, despeckle, split_dashed
from sketch2pose.tasks import Task

log = logging.getLogger(__name__)
DEFAULT_MODEL = ASSETS_DIR / "models" / "ppo_lstm" / "model.zip"
METHODS = ("agent+refine", "agent", "refine")


@dataclass(frozen=True)
class SolverConfig:
    """Settings of the solver.

    Attributes:
        method: "agent+refine" (default), "agent" (no refinement) or "refine" (the training-free
            baseline: the optimiser alone from the coarse multi-start).
        model: the agent's model.zip.
        starts: coarse starts handed to the agent / optimiser.
        agent_steps: most agent steps per start.
        agent_lookahead: candidates per agent step (`sketch2pose.lookahead`: the policy's mean
            action and samples of its Gaussian, each drawn in the agent's view box, the closest
            to the sketch taken); 1: the policy alone.
        refine_renders: most drawings of the main Nelder-Mead run; the short polish of each
            candidate gets a quarter, the polish at the settled depth and each seat alternative half.
        polish: how many of the candidates (agent results and starts, best drawn first) get the
            short polish; the rest stay alternatives for the seat rule.
        depth_samples: surface samples per part for the contact rule.
        clearance_px: interpenetration the contact rule tolerates (the in-plane uncertainty) [px].
        twin_margin: how much lower a mirror twin's line-type mismatch must be to replace the pose.
        seat_margin_px: how much worse [px] another candidate pose may draw and still replace the
            best one because it seats (fits into a placed part) where the best one only touches.
        seed: seed of the sampling.
    """

    method: str = "agent+refine"
    model: Path = DEFAULT_MODEL
    starts: int = 3
    agent_steps: int = 30
    agent_lookahead: int = 1
    refine_renders: int = 120
    polish: int = 3
    depth_samples: int = 800
    clearance_px: float = 2.0
    twin_margin: float = 0.03
    seat_margin_px: float = 0.2
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            from sketch2pose.errors import choices_message

            raise Sketch2PoseError(choices_message("method", self.method, METHODS))
        if self.agent_lookahead < 1:
            raise Sketch2PoseError(
                f"SolverConfig.agent_lookahead must be >= 1 (1 = the policy alone), got {self.agent_lookahead}"
            )
        if self.polish < 1 or self.starts < 1:
            raise Sketch2PoseError(f"SolverConfig.starts and .polish must be >= 1, got {self.starts} and {self.polish}")
        if self.refine_renders < 4:
            raise Sketch2PoseError(
                f"SolverConfig.refine_renders must be >= 4 (a quarter goes to each short polish), got {self.refine_renders}"
            )
        for name in ("twin_margin", "seat_margin_px", "clearance_px"):
            if getattr(self, name) < 0:
                raise Sketch2PoseError(f"SolverConfig.{name} must be >= 0, got {getattr(self, name)}")


@dataclass
class StepResult:
    """What one step of the solve did (units: the problem's)."""

    index: int
    part: str
    status: str = "ok"
    error: str | None = None
    agent_steps: int = 0
    renders: int = 0
    distance_px: float = float("nan")
    seconds: float = 0.0
    depth_rule: str = ""
    depth_candidates: int = 0
    depth_uncertainty: float = 0.0
    pose: np.ndarray | None = None


@dataclass
class SolveResult:
    poses: dict[str, np.ndarray]
    steps: list[StepResult] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    camera: CameraSpec | None = None  # the camera used (fitted when the problem gave no scale)

    def to_json(self, units: str) -> dict:
        steps = []
        for s in self.steps:
            d = {k: v for k, v in asdict(s).items() if k != "pose"}
            steps.append(d)
        return {
            "units": units,
            "parts": {name: pose_to_dict(T) for name, T in self.poses.items()},
            "steps": steps,
            "notes": self.notes,
            "camera": self.camera.to_dict() if self.camera is not None else None,
        }


class _Scorer:
    """Full-size drawings of the step's parts and their distance to the step's sketch."""

    def __init__(self, scene: Scene, placed: list[str], moved: str, sketch_lines: np.ndarray) -> None:
        self.scene, self.moved = scene, moved
        self.renderer = LineRenderer(scene)
        self.renders = 0
        names = [*placed, moved]
        scene.set_visible(placed)
        width = LineStyle.for_image(sketch_lines.shape[0]).visible_width_px
        placed_lines = np.zeros_like(sketch_lines)
        if placed:
            placed_lines = canonical_lines(self.renderer.draw(parts=placed).lines, width)[0]
        placed_dt = distance_to_lines(placed_lines)
        self.placed_dt = placed_dt if placed else None
        scene.set_visible(names)
        self.names = names
        self.width = width
        self.sketch = sketch_lines
        self.residual = sketch_lines & (placed_dt > 1.5 * width)
        self.sketch_dt = distance_to_lines(sketch_lines)
        self.index = [p.name for p in scene.parts].index(moved)
        self.solid, self.dashed = split_dashed(skeletonize(sketch_lines))
        self.dt_solid, self.dt_dashed = distance_to_lines(self.solid), distance_to_lines(self.dashed)

    def draw(self, T: np.ndarray):
        self.renders += 1
        return self.renderer.draw({self.moved: T}, parts=self.names, owners=True)

    def draw_alone(self, T: np.ndarray) -> np.ndarray:
        """The moved part's canonical lines at T, drawn without the placed parts."""
        self.renders += 1
        return canonical_lines(self.renderer.draw({self.moved: T}, parts=[self.moved]).lines, self.width)[0]

    def canonical(self, d) -> tuple[np.ndarray, np.ndarray]:
        """(all lines, the moved part's lines) of a drawing in the sketch's canonical form
        (centre lines redrawn at one width, as `load_sketch` does): like is compared with like,
        so the true pose scores 0 on our own drawings, where the raw render's 1-px hidden and 2-px
        visible lines leave a bias that grows with line density (a small gear's teeth)."""
        lines = canonical_lines(d.lines, self.width)[0]
        moved = canonical_lines(d.lines & (d.owners == self.index), self.width)[0] & lines
        return lines, moved

    def score(self, d) -> float:
        """`moved_part_distance` of a drawing to the sketch [px]."""
        return moved_part_distance(self.sketch_dt, self.residual, *self.canonical(d))

    def __call__(self, T: np.ndarray) -> float:
        return self.score(self.draw(T))

    def line_type_mismatch(self, T: np.ndarray) -> float:
        """Disagreement of line types between the drawing at T and the sketch, both split into
        solid and dashed the same way (`split_dashed` on their centre lines, so that the split's
        own errors, such as dashes merged into a solid line they touch, cancel): over the centre
        pixels of either within 3 px of the other, the fraction whose nearest line in the other
        is of the other type. The hidden-line evidence that settles depth and mirror twins.
        The drawing takes the sketch's own path first (specks dropped, lines redrawn at one
        width, as `load_sketch` does): redrawn, a dash one pixel from a solid line joins it, and
        a raw render compared with the redrawn sketch put the gear-and-shaft's true depth behind
        a wrong one (0.018 against 0.003)."""
        d = self.draw(T)
        redrawn = canonical_lines(despeckle(d.lines), self.width)[0]
        solid, dashed = split_dashed(skeletonize(redrawn))
        dt_solid, dt_dashed = distance_to_lines(solid), distance_to_lines(dashed)
        bad = total = 0
        for (s_mine, d_mine), (dt_s, dt_d) in (
            ((solid, dashed), (self.dt_solid, self.dt_dashed)),
            ((self.solid, self.dashed), (dt_solid, dt_dashed)),
        ):
            near = np.minimum(dt_s, dt_d) <= 3.0
            to_dash = dt_d < dt_s
            bad += int((s_mine & near & to_dash).sum() + (d_mine & near & ~to_dash).sum())
            total += int(((s_mine | d_mine) & near).sum())
        return float(bad / max(total, 1))


def _pixel_to_plane(cam: CameraSpec, cols: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """World points on the plane through center_world drawn at (col, row) [units]."""
    w, h = cam.image_size
    x = (cols + 0.5 - w / 2) * cam.units_per_px
    y = -(rows + 0.5 - h / 2) * cam.units_per_px
    return np.asarray(cam.center_world) + x[:, None] * np.asarray(cam.screen_right) + y[:, None] * np.asarray(cam.screen_up)


def resample_lines(centre_lines: np.ndarray, src: CameraSpec, dst: CameraSpec, width_px: int) -> np.ndarray:
    """A sketch's one-pixel centre lines redrawn in another view box (same view direction) at
    the canonical width of the destination."""
    rows, cols = np.nonzero(centre_lines)
    pts = _pixel_to_plane(src, cols.astype(float), rows.astype(float))
    # Densify: one source pixel spans several destination pixels when zooming in.
    k = max(1, int(np.ceil(src.units_per_px / dst.units_per_px)))
    if k > 1:
        offs = (np.arange(k) - (k - 1) / 2) / k * src.units_per_px
        r, u = np.asarray(src.screen_right), np.asarray(src.screen_up)
        pts = (pts[:, None, None, :] + offs[None, :, None, None] * r + offs[None, None, :, None] * u).reshape(-1, 3)
    p = dst.project(pts)
    return _stamp((dst.image_size[1], dst.image_size[0]), p[:, 0], p[:, 1], width_px)


def _place(T: np.ndarray, centre: np.ndarray, R_world: np.ndarray, c_world: np.ndarray) -> np.ndarray:
    """The pose with rotation R_world whose part centre sits at c_world."""
    out = np.eye(4)
    out[:3, :3] = R_world
    out[:3, 3] = c_world - R_world @ centre
    return out


def coarse_orientations(R_frames: list[np.ndarray]) -> list[np.ndarray]:
    """The 24 quarter-turn orientations in each frame (world and the known parts' frames), the
    repeats dropped: CAD parts are mostly placed at quarter turns of the product, whose frame the
    known base part gives even when the drawing does not look along the product's axes."""
    out: list[np.ndarray] = []
    for R_f in R_frames:
        for R in Rotation.create_group("O").as_matrix():
            R_w = R_f @ R
            if all(_angle_deg(R_w, Q) > 1.0 for Q in out):
                out.append(R_w)
    return out


def _coarse_starts(
    scorer: _Scorer, part, cam: CameraSpec, c_depth: np.ndarray, n: int, R_frames: list[np.ndarray] | None = None
) -> list[tuple[float, np.ndarray]]:
    """The n best of the quarter-turn orientations (`coarse_orientations`), each at its best place in the drawing
    plane: drawn alone once at the unexplained lines' centroid, its lines are slid over the
    sketch (`shifted_moved_distance`, every pixel shift at once) and drawn again, with the parts
    placed, where they fit best. The centroid alone misplaces a part whose lines are mostly
    hidden in or coincide with the placed parts' (a shaft in its bore: only its ends are left)."""
    rows, cols = np.nonzero(scorer.residual if scorer.residual.any() else scorer.sketch)
    c_plane = _pixel_to_plane(cam, np.array([cols.mean()]), np.array([rows.mean()]))[0]
    v = np.asarray(cam.view_dir)
    c = c_plane + v * (v @ (c_depth - c_plane))
    right, up = np.asarray(cam.screen_right, float), np.asarray(cam.screen_up, float)
    scored = []
    for R in coarse_orientations(R_frames or [np.eye(3)]):
        T = _place(np.eye(4), part.centre, R, c)
        alone = scorer.draw_alone(T)
        if alone.any():
            _, (dr, dc) = shifted_moved_distance(scorer.sketch_dt, scorer.residual, alone, scorer.placed_dt, top=3)[0]
            T = _shift(T, cam.units_per_px * (dc * right - dr * up))
        lines, moved = scorer.canonical(scorer.draw(T))
        scored.append((moved_part_distance(scorer.sketch_dt, scorer.residual, lines, moved), T, moved))
    scored.sort(key=lambda x: x[0])
    # Distinct starts only: orientations a symmetry makes look alike draw the same lines.
    kept: list = []
    for d, T, moved in scored:
        if all(chamfer_distance(moved, m) > 1.0 for _, _, m in kept):
            kept.append((d, T, moved))
        if len(kept) == n:
            break
    return [(d, T) for d, T, _ in kept]


class _Agent:
    def __init__(self, model_path: Path, lookahead: int = 1, seed: int = 0) -> None:
        from sketch2pose.env import EnvConfig, MatchSketchEnv
        from sketch2pose.train import load_model

        model_path = Path(model_path)
        if not model_path.is_file():
            raise Sketch2PoseError(
                f"agent model not found: {model_path}; train the shipped recipe with `sketch2pose train ppo_lstm_v10` "
                "then `sketch2pose train ppo_lstm_v15 --ship assets/models/ppo_lstm`"
            )
        cfg_file = model_path.parent / "config.yaml"
        env_spec = yaml.safe_load(cfg_file.read_text()).get("env", {}) if cfg_file.is_file() else {}
        self.env = MatchSketchEnv(EnvConfig.from_dict({**env_spec, "max_steps": 10_000}))
        self.model = load_model(model_path)
        self.lookahead, self.seed = lookahead, seed

    def run(
        self, task: Task, sketch_centre: np.ndarray, cam: CameraSpec, T_start: np.ndarray, steps: int
    ) -> tuple[np.ndarray, int]:
        from sketch2pose.lookahead import Lookahead, actor_for

        env, cfg = self.env, self.env.config
        view = task.camera(cfg.render_size, cfg.motion_range)
        c = T_start[:3, :3] @ task.moved.centre + T_start[:3, 3]
        from dataclasses import replace

        view = replace(view, center_world=tuple(float(x) for x in c))
        goal = resample_lines(sketch_centre, cam, view, LineStyle.for_image(cfg.render_size).visible_width_px)
        if not goal.any():
            return T_start, 0
        obs, info = env.reset(
            seed=0, options={"task": task, "T_goal": T_start, "T_start": T_start, "goal_sketch": goal, "view_center": c}
        )
        agent = Lookahead(self.model, self.lookahead) if self.lookahead > 1 else self.model
        act = actor_for(agent, env, self.seed)
        state, start = None, np.ones((1,), bool)
        best = (info["distance"], T_start.copy())
        n = 0
        for k in range(1, steps + 1):
            n = k
            a, state = act(obs, state, start)
            obs, _, _, _, info = env.step(a)
            start = np.zeros((1,), bool)
            if info["distance"] < best[0]:
                best = (info["distance"], env.T_current.copy())
            if info["success"] or info["left_view"]:
                break
        return best[1], n

    def close(self) -> None:
        self.env.close()


def _refine(scorer: _Scorer, T0: np.ndarray, part, cam: CameraSpec, renders: int) -> tuple[float, np.ndarray]:
    """Nelder-Mead over (right, up) translation [units] and the rotation vector [rad] in camera
    axes, applied about the part centre; depth stays."""
    axes = np.stack([cam.screen_right, cam.screen_up, cam.view_dir]).astype(float)
    s_t, s_r = 0.05 * part.size, np.radians(5.0)
    c0 = T0[:3, :3] @ part.centre + T0[:3, 3]

    def pose(x: np.ndarray) -> np.ndarray:
        R = Rotation.from_rotvec((x[2:] * s_r) @ axes).as_matrix() @ T0[:3, :3]
        return _place(T0, part.centre, R, c0 + (x[0] * s_t) * axes[0] + (x[1] * s_t) * axes[1])

    res = minimize(
        lambda x: scorer(pose(x)),
        np.zeros(5),
        method="Nelder-Mead",
        options={"maxfev": renders, "xatol": 0.01, "fatol": 1e-3, "initial_simplex": np.vstack([np.zeros(5), np.eye(5)])},
    )
    return float(res.fun), pose(res.x)


_MIRRORS: dict[int, list[np.ndarray]] = {}


def mirror_symmetries(part, tolerance: float = 0.005) -> list[np.ndarray]:
    """Reflections S (3x3, about the bounding-box centre, across the part frame's coordinate
    planes) that map the part's surface onto itself within `tolerance` x its size."""
    key = id(part.mesh)
    if key not in _MIRRORS:
        mesh = part.physics_mesh(5000)
        pts = np.asarray(mesh.sample(1000, seed=0))
        c = part.centre
        found = []
        for k in range(3):
            S = np.eye(3)
            S[k, k] = -1.0
            _, d, _ = mesh.nearest.on_surface((pts - c) @ S + c)
            if np.percentile(d, 99) < 4 * tolerance * part.size and d.mean() < tolerance * part.size:
                found.append(S)
        _MIRRORS[key] = found
    return _MIRRORS[key]


def mirror_twins(T: np.ndarray, part, view_dir: np.ndarray) -> list[np.ndarray]:
    """Poses that draw the same wireframe as T: reflected through the drawing plane (through the
    part's centre) and back onto the part by one of its mirror symmetries, R' = M R S with
    M = I - 2 v v^T. Only their hidden lines differ."""
    v = np.asarray(view_dir, float)
    M = np.eye(3) - 2.0 * np.outer(v, v)
    c = T[:3, :3] @ part.centre + T[:3, 3]
    out = []
    for S in mirror_symmetries(part):
        R = M @ T[:3, :3] @ S
        out.append(_place(T, part.centre, R, c))
    return out


def _shift(T: np.ndarray, dt: np.ndarray) -> np.ndarray:
    out = T.copy()
    out[:3, 3] += dt
    return out


def _settle_depth(
    scorer: _Scorer, T: np.ndarray, part, placed: list, cam: CameraSpec, cfg: SolverConfig
) -> tuple[np.ndarray, str, int, float]:
    """Depth along view_dir by what an assembly means (see the module docstring), in order:
    seats first (a V-shaped dip of the overlap profile: the part fits into another; a clean one,
    free of penetration, is taken at once; one that still overlaps, as a pose a fraction of a
    degree off does in a tight socket, only when the hidden lines agree with it as well as with the
    best contact: such dips also occur where parts pass through each other), else contacts (the
    ends of the penetration-free intervals: the part touches a placed part); the sketch's hidden
    lines choose among several, ties going to the depth nearest the placed parts; with no contact
    in reach, the hidden lines alone along a depth grid. Returns the pose, the rule, the number of
    candidates and the spread of the depths the evidence could not tell apart [units]."""
    from sketch2pose.contact import depth_candidates, seats

    v = np.asarray(cam.view_dir, float)
    if not placed:
        return T, "none (first part: nothing to rest on; depth kept)", 0, float("inf")
    reach = part.size + max(p.size for p, _ in placed)
    clearance = cfg.clearance_px * cam.units_per_px
    cands = depth_candidates(part, T, placed, v, reach, samples=cfg.depth_samples, clearance=clearance, seed=cfg.seed)
    found = seats(cands, 0.05 * part.size)
    clean = [st.t for st in found if st.clean]
    loose = [st.t for st in found if not st.clean]
    contacts = [float(t) for t in cands.contacts]
    overlap = max((st.overlap for st in found if not st.clean), default=0.0)
    seat_rule = f"{_CLEAN_SEAT}{clearance:.2f} {part.units})"
    loose_rule = f"seat (mean overlap {overlap:.2f} {part.units} left: pose slightly off"
    if clean:
        ts, rule = clean, seat_rule
    elif loose and contacts:
        scores = np.asarray([scorer.line_type_mismatch(_shift(T, t * v)) for t in loose + contacts])
        if scores[: len(loose)].min() <= scores[len(loose) :].min() + 0.005:
            ts, rule = loose, loose_rule + "; confirmed by hidden lines)"
        else:
            ts, rule = contacts, "contact (a seat found was refuted by the hidden lines)"
    elif loose:
        ts, rule = loose, loose_rule + ")"
    elif contacts:
        ts, rule = contacts, "contact"
    else:
        ts = list(np.linspace(-reach, reach, 41))
        rule = "hidden lines (no contact within reach)"
    ts_a = np.asarray(ts)
    if len(ts) > 1:
        scores = np.asarray([scorer.line_type_mismatch(_shift(T, t * v)) for t in ts])
        tie = scores <= scores.min() + 0.01
        # Still tied: the depth closest to the placed parts (an assembly is compact).
        centre = np.mean([Tp[:3, :3] @ p.centre + Tp[:3, 3] for p, Tp in placed], axis=0)
        c0 = T[:3, :3] @ part.centre + T[:3, 3]
        gap = np.abs((c0 - centre) @ v + ts_a)
        best = int(np.flatnonzero(tie)[np.argmin(gap[tie])])
        rule += f"; hidden lines chose among {len(ts)} ({int(tie.sum())} tied)"
    else:
        tie, best = np.ones(1, bool), 0
    T_out = T.copy()
    T_out[:3, 3] += ts[best] * v
    return T_out, rule, len(ts), float(ts_a[tie].max() - ts_a[tie].min())


_CLEAN_SEAT = "seat (clearance "


def _prefer_seated(scorer: _Scorer, best: tuple, others: list, part, placed: list, cam: CameraSpec, cfg: SolverConfig):
    """Among poses the drawing hardly tells apart (a leg the right way up or upside down, where
    only a small tenon differs), the one that seats in a placed part is what the assembly means:
    the best-drawn pose only touching (or seating with overlap left) is replaced by another
    candidate of a different orientation within `seat_margin_px` that, polished, still draws
    within the margin and seats better (cleanly; or at all where the best one only touches)."""
    d_best, T_best = best[0], best[1]
    tried: list[np.ndarray] = [T_best[:3, :3]]
    # The best pose turned end over end about its own axes (through its centre) draws nearly the
    # same outline: those flips are candidates too, polished like the others.
    c = T_best[:3, :3] @ part.centre + T_best[:3, 3]
    flips = []
    for axis in np.eye(3):
        R = T_best[:3, :3] @ Rotation.from_rotvec(np.pi * axis).as_matrix()
        T_f = np.eye(4)
        T_f[:3, :3], T_f[:3, 3] = R, c - R @ part.centre
        flips.append((scorer(T_f), T_f))
    # Tilted toward or away from the viewer (about the drawing plane's axes) the outline hardly
    # changes either, so the polish may stop a few degrees off, where the part cannot seat.
    for axis in (cam.screen_right, cam.screen_up):
        for sign in (-1.0, 1.0):
            R = Rotation.from_rotvec(np.radians(6.0) * sign * np.asarray(axis, float)).as_matrix() @ T_best[:3, :3]
            T_f = np.eye(4)
            T_f[:3, :3], T_f[:3, 3] = R, c - R @ part.centre
            flips.append((scorer(T_f), T_f))
    # The turned and tilted best pose first (what the drawing cannot tell apart), then the others.
    for d, T in [*sorted(flips, key=lambda x: x[0]), *others]:
        if d > d_best + cfg.seat_margin_px or min(_angle_deg(T[:3, :3], R) for R in tried) < 3.0:
            continue
        if len(tried) > 5:  # the render budget: five alternatives polished at most
            break
        tried.append(T[:3, :3])
        d, T = _refine(scorer, T, part, cam, cfg.refine_renders // 2)
        if d > d_best + cfg.seat_margin_px:
            log.info("seat alternative: polished to %.3f px, beyond the margin", d)
            continue
        T_s, rule, n_cand, unc = _settle_depth(scorer, T, part, placed, cam, cfg)
        log.info("seat alternative: %.3f px, %s", d, rule)
        if rule.startswith(_CLEAN_SEAT) or (rule.startswith("seat") and not best[2].startswith("seat")):
            how = "seated with overlap" if best[2].startswith("seat") else "only touched"
            note = f"; seated orientation chosen over the best-drawn one (+{d - d_best:.3f} px), which {how}"
            return T_s, rule + note, n_cand, unc
    return best[1:]


def _angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(Ra.T @ Rb) - 1) / 2, -1, 1))))


def fit_problem_camera(problem: Problem, notes: list[str]) -> Problem:
    """The problem with units_per_px / center_world fitted from the placed parts' drawing."""
    from dataclasses import replace

    from sketch2pose.camera_fit import fit_camera

    cam, residual = fit_camera(problem.parts, problem.known, problem.camera, problem.load_sketch(0).lines)
    notes.append(
        f"the camera spec gave no {' or '.join(problem.camera_unknown)}: fitted from the drawing of the placed parts "
        f"(units_per_px = {cam.units_per_px:.5g} {problem.units}, center_world = "
        f"[{', '.join(f'{c:.4g}' for c in cam.center_world)}]; their lines lie {residual:.2f} px from the sketch's on average)"
    )
    return replace(problem, camera=cam, camera_unknown=())


def solve(problem: Problem, cfg: SolverConfig | None = None, progress: bool = True) -> SolveResult:
    """Solve every step; a failing step is reported (which and why) and the steps before kept."""
    cfg = cfg or SolverConfig()
    poses = dict(problem.known)
    result = SolveResult(poses={})
    if problem.camera_unknown:
        problem = fit_problem_camera(problem, result.notes)
    result.camera = problem.camera
    agent = _Agent(cfg.model, cfg.agent_lookahead, cfg.seed) if cfg.method != "refine" else None
    scene = Scene(list(problem.parts), problem.camera, problem.units)
    try:
        for k, step in enumerate(tqdm(problem.steps, desc="solve", disable=not progress)):
            t0 = time.perf_counter()
            sr = StepResult(index=k, part=step.adds)
            try:
                _solve_step(problem, k, poses, scene, agent, cfg, sr)
                poses[step.adds] = sr.pose
                result.poses[step.adds] = sr.pose
            except Sketch2PoseError as exc:
                sr.status, sr.error = "failed", str(exc)
                result.steps.append(sr)
                result.notes.append(f"step {k} ({step.adds}) failed: {exc}; the steps before it are kept")
                break
            sr.seconds = time.perf_counter() - t0
            result.steps.append(sr)
    finally:
        scene.close()
        if agent is not None:
            agent.close()
    return result


def _solve_step(
    problem: Problem, k: int, poses: dict, scene: Scene, agent: _Agent | None, cfg: SolverConfig, sr: StepResult
) -> None:
    step = problem.steps[k]
    part = problem.part(step.adds)
    placed = [n for n in poses if n != step.adds]
    sketch = problem.load_sketch(k)
    scene.set_poses({n: poses[n] for n in placed})
    scorer = _Scorer(scene, placed, step.adds, sketch.lines)
    cam = problem.camera
    placed_pts = [problem.part(n).mesh.vertices @ poses[n][:3, :3].T + poses[n][:3, 3] for n in placed]
    c_depth = np.concatenate(placed_pts).mean(0) if placed_pts else np.asarray(cam.center_world)
    R_frames = [np.eye(3), *(T[:3, :3] for T in problem.known.values())]
    starts = _coarse_starts(scorer, part, cam, c_depth, cfg.starts, R_frames)
    task_placed = tuple(problem.part(n) for n in placed)
    candidates = []
    for _, T in starts:
        if agent is not None:
            task = Task(f"solve/{k}", task_placed, {n: poses[n] for n in placed}, part, T, problem.units)
            T_agent, n = agent.run(task, sketch.centre_lines, cam, T, cfg.agent_steps)
            # Depth is not the agent's to choose (the drawing hardly shows it): keep the start's.
            v = np.asarray(cam.view_dir)
            c_start, c_agent = T[:3, :3] @ part.centre + T[:3, 3], T_agent[:3, :3] @ part.centre + T_agent[:3, 3]
            T_agent = _shift(T_agent, ((c_start - c_agent) @ v) * v)
            sr.agent_steps += n
            candidates.append((scorer(T_agent), T_agent))
            if cfg.method == "agent":
                continue
        # With refinement the start itself stays a candidate too: the drawing distance, not the
        # agent, has the last word.
        candidates.append((scorer(T), T))
    if cfg.method != "agent":
        # A short polish of the best few first: a start that is wrong end to end (a symmetric
        # silhouette) only shows once the in-plane fit is close.
        candidates.sort(key=lambda x: x[0])
        head = [_refine(scorer, T, part, cam, cfg.refine_renders // 4) for _, T in candidates[: cfg.polish]]
        candidates = head + candidates[cfg.polish :]
    candidates.sort(key=lambda x: x[0])
    d_best, T = candidates[0]
    if cfg.method != "agent":
        d_best, T = _refine(scorer, T, part, cam, cfg.refine_renders)
    placed_parts = [(problem.part(n), poses[n]) for n in placed]
    T, rule, n_cand, unc = _settle_depth(scorer, T, part, placed_parts, cam, cfg)
    if cfg.method != "agent" and placed and not rule.startswith(_CLEAN_SEAT):
        found = (d_best, T, rule, n_cand, unc)
        T, rule, n_cand, unc = _prefer_seated(scorer, found, candidates[1:], part, placed_parts, cam, cfg)
    if cfg.method != "agent" and placed:
        # The depth changes which lines are hidden, and so the in-plane optimum: polish once more
        # at the settled depth and settle again from there.
        _, T = _refine(scorer, T, part, cam, cfg.refine_renders // 2)
        T, rule, n_cand, unc = _settle_depth(scorer, T, part, placed_parts, cam, cfg)
    twins = mirror_twins(T, part, np.asarray(cam.view_dir)) if placed else []
    if twins:
        # A mirror twin draws the same wireframe; its hidden lines (at its own settled depth) decide.
        options = [(scorer.line_type_mismatch(T), T, rule, n_cand, unc, False)]
        for Tw in twins:
            Tw, r_w, n_w, u_w = _settle_depth(scorer, Tw, part, placed_parts, cam, cfg)
            options.append((scorer.line_type_mismatch(Tw), Tw, r_w, n_w, u_w, True))
        # A twin must be clearly better: hidden lines of other CAD programs differ in detail.
        best = min(options, key=lambda o: o[0] + (cfg.twin_margin if o[5] else 0.0))
        log.info("mirror twins: %s", [round(o[0], 4) for o in options])
        _, T, rule, n_cand, unc, was_twin = best
        rule += f"; mirror twin {'chosen' if was_twin else 'rejected'} by hidden lines ({len(twins)} twin(s))"
    sr.distance_px = scorer(T)
    sr.renders, sr.pose = scorer.renders, T
    sr.depth_rule, sr.depth_candidates, sr.depth_uncertainty = rule, n_cand, unc


def write_result(result: SolveResult, problem: Problem, out: Path, overlays: bool = True) -> Path:
    """RESULT.json and, beside it, overlay_step_NN.png (sketch blue, found red, both black)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result.to_json(problem.units), indent=1, default=float))
    if overlays and result.poses:
        from dataclasses import replace

        from sketch2pose.viz import overlay

        if result.camera is not None:
            problem = replace(problem, camera=result.camera, camera_unknown=())

        poses = {**problem.known, **result.poses}
        with Scene(list(problem.parts), problem.camera, problem.units) as scene:
            r = LineRenderer(scene)
            shown = list(problem.known)
            for s in result.steps:
                if s.pose is None:
                    break
                shown.append(s.part)
                d = r.draw({n: poses[n] for n in shown}, parts=shown)
                sketch = problem.load_sketch(s.index)
                path = out.parent / f"{out.stem}_overlay_step_{s.index:02d}.png"
                cv2.imwrite(str(path), overlay(sketch.lines, d.lines)[..., ::-1])
    return out
