"""One step of Algorithm 1: the added part's pose from its drawing, the placed parts fixed.

  1. coarse start: the quarter-turn orientations in world axes and in the known parts' frames
     (and, with `SolverConfig.grid`, rotations spread over SO(3)), each drawn alone and slid over
     the sketch to where its lines fit best (every pixel shift at once), the best `starts` kept,
     plus mate starts (the part's cylinders on the placed parts' free bores and shafts);
  2. agent (methods with "agent"): the trained policy moves the part from each start in a 64 px
     view box around it until its drawing matches the sketch;
  3. refinement: edge tracking (Levenberg-Marquardt on the sketch's centre lines) over the
     drawing-plane translation and the rotation, a short polish of the best few, then in full;
  4. depth: seats along view_dir, else contacts, the sketch's hidden lines choosing among them
     (`solver.depth.settle_depth`); exploded views on an axis (`solver.hover`);
  5. seat before shape, square turns, mirror twins by their hidden lines.
The choices use the drawings only, never ground truth. The step's `evidence` (`solver.evidence`)
says whether the final drawing explains the sketch; `solver.ladder` climbs to wider searches
when it does not.
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.drawing.scene import Scene
from sketch2pose.drawing.sketch import Sketch
from sketch2pose.envs.tasks import Task
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import shifted
from sketch2pose.problem import Problem
from sketch2pose.solver.coarse import coarse_starts, principal_alignments, principal_axes
from sketch2pose.solver.config import SolverConfig, StepResult
from sketch2pose.solver.decisions import CONVENTIONS, Depth
from sketch2pose.solver.depth import UNDETERMINED_DEPTH
from sketch2pose.solver.mates import mate_starts
from sketch2pose.solver.refine import refine
from sketch2pose.solver.rules import OFF_SQUARE, StepContext, settle
from sketch2pose.solver.scoring import Scorer

log = logging.getLogger(__name__)


def solve_step(
    problem: Problem,
    k: int,
    poses: dict,
    scene: Scene,
    agent,
    cfg: SolverConfig,
    sr: StepResult,
    sketch: Sketch | None = None,
    cam: CameraSpec | None = None,
) -> None:
    """Solve step k into `sr`; `scene` draws with `cam` (default: the problem's camera) and
    `sketch` is the step's (default: read)."""
    step = problem.steps[k]
    part = problem.part(step.adds)
    placed = [n for n in poses if n != step.adds]
    sketch = sketch if sketch is not None else problem.load_sketch(k)
    scene.set_poses({n: poses[n] for n in placed})
    scorer = Scorer(scene, placed, step.adds, sketch.lines, sketch.raw, hidden_lines=problem.hidden_lines)
    scorer.expect(len(step.pending))
    cam = cam if cam is not None else problem.camera
    placed_pts = [problem.part(n).mesh.vertices @ poses[n][:3, :3].T + poses[n][:3, 3] for n in placed]
    c_depth = np.concatenate(placed_pts).mean(0) if placed_pts else np.asarray(cam.center_world)
    R_frames = [np.eye(3), *(T[:3, :3] for T in problem.known.values())]
    # The placed parts' principal axes, as placed now (the known ones' and those solved before).
    R_principal = [np.eye(3), *(poses[n][:3, :3] @ principal_axes(problem.part(n)) for n in placed)]
    aligned = principal_alignments(principal_axes(part), R_principal)
    starts = coarse_starts(scorer, part, cam, c_depth, cfg.starts, R_frames, cfg.grid, aligned)
    placed_parts = [(problem.part(n), poses[n]) for n in placed]
    mates = []
    if cfg.mates and placed:
        mates = mate_starts(scorer, scorer.shift_search, part, cam, placed_parts, cfg.mate_reach * part.size, cfg.mates)
        log.info("mate starts: %s", [round(d, 3) for d, _ in mates])
    starts += mates
    task_placed = tuple(problem.part(n) for n in placed)
    candidates = []
    for d_start, T in starts:
        if agent is not None:
            task = Task(f"solve/{k}", task_placed, {n: poses[n] for n in placed}, part, T, problem.units)
            T_agent, n = agent.run(task, sketch.centre_lines, cam, T, cfg.agent_steps)
            # Depth is not the agent's to choose (the drawing hardly shows it): keep the start's.
            v = np.asarray(cam.view_dir)
            c_start, c_agent = T[:3, :3] @ part.centre + T[:3, 3], T_agent[:3, :3] @ part.centre + T_agent[:3, 3]
            T_agent = shifted(T_agent, ((c_start - c_agent) @ v) * v)
            sr.agent_steps += n
            scorer.agent_drawings += n * cfg.agent_lookahead  # one 64 px drawing per candidate per step
            candidates.append((scorer(T_agent), T_agent))
            if cfg.method == "agent":
                continue
        # With refinement the start itself stays a candidate too: the drawing distance, not the
        # agent, has the last word (drawn in full where it competes with the agent's poses).
        candidates.append((scorer(T) if agent is not None else d_start, T))
    if cfg.method != "agent":
        # A short polish of the best few first: a start that is wrong end to end (a symmetric
        # silhouette) only shows once the in-plane fit is close.
        candidates.sort(key=lambda x: x[0])
        # The mate starts get a polish of their own: they do not take the coarse starts' turns.
        polish = cfg.polish + len(mates)
        head = [refine(scorer, T, part, cam, cfg, 0.25) for _, T in candidates[:polish]]
        log.debug("polished: %s -> %s", [round(d, 3) for d, _ in candidates[:polish]], [round(d, 3) for d, _ in head])
        candidates = head + candidates[polish:]
    candidates.sort(key=lambda x: x[0])
    d_best, T = candidates[0]
    if cfg.method != "agent":
        d_best, T = refine(scorer, T, part, cam, cfg)
    quarter = Rotation.create_group("O").as_matrix()
    square = np.concatenate([aligned, *(R @ quarter for R in R_frames)])
    ctx = StepContext(scorer, part, placed_parts, cam, cfg, aligned, R_principal, d_best, candidates[1:], square)
    depth, decisions = settle(ctx, T)
    T = depth.T
    if ctx.interval is not None:
        sr.depth_interval = [ctx.interval.lo, ctx.interval.hi]
    sr.distance_px = scorer(T)
    sr.evidence = scorer.evidence(T)
    sr.renders, sr.pose = scorer.renders, T
    sr.depth_rule, sr.depth_candidates, sr.depth_uncertainty = depth.text, depth.candidates, depth.spread
    sr.decisions = [d.to_json() for d in decisions]
    sr.undetermined = undetermined(depth.spread, part.size, part.units, depth)
    sr.depth_from = depth.partner
    if not sr.undetermined and sr.evidence.on_placed >= ON_PLACED_MAX:
        sr.undetermined = (
            f"{100 * sr.evidence.on_placed:.0f} % of its lines lie on the placed parts' lines: the drawing does not show "
            "where it is among places that look alike"
        )


# A part whose drawn lines lie this much on the placed parts' lines is not located by its drawing.
ON_PLACED_MAX = 0.8


def undetermined(spread: float, size: float, units: str, depth: Depth | None = None) -> str:
    """Why a step's pose is a guess ("" when it is not): the depths the hidden lines could not
    tell apart span more than UNDETERMINED_DEPTH of the part's size (the first part's depth, with
    nothing to rest on, is the problem's to give and is not counted). Where a convention (an
    exploded view's axis, `decisions.CONVENTIONS`) or a contact a part off square cannot rest on
    picked among them, it is named: `ok` never hides one."""
    if not np.isfinite(spread) or spread <= UNDETERMINED_DEPTH * size:
        return ""
    by = "the depth rule's pick"
    if depth is not None:
        by = CONVENTIONS.get(depth.kind, by)
        if OFF_SQUARE in depth.text:
            by = "the contact rule's pick, though a part off square rests on no contact"
    return f"depth along the view: poses {spread:.1f} {units} apart explain the drawing alike ({by} taken)"
