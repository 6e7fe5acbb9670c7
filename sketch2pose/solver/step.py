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

from sketch2pose.drawing.scene import Scene
from sketch2pose.drawing.sketch import Sketch
from sketch2pose.envs.tasks import Task
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import shifted
from sketch2pose.problem import Problem
from sketch2pose.solver.coarse import coarse_starts, principal_alignments, principal_axes
from sketch2pose.solver.config import SolverConfig, StepResult
from sketch2pose.solver.depth import (
    CLEAN_SEAT,
    UNDETERMINED_DEPTH,
    choose_twin,
    mirror_twins,
    prefer_aligned,
    prefer_seated,
    prefer_square,
    settle_depth,
)
from sketch2pose.solver.mates import mate_starts
from sketch2pose.solver.occlusion import OFF_SQUARE_DEG, depth_interval
from sketch2pose.solver.refine import best_equivalent, finish, refine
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
    scorer = Scorer(scene, placed, step.adds, sketch.lines, sketch.raw)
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
        mates = mate_starts(scorer, scorer.shift_search, part, cam, placed_parts, cfg.max_hover * part.size, cfg.mates)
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
    T, rule, n_cand, unc = settle_depth(scorer, T, part, placed_parts, cam, cfg)
    if cfg.method != "agent" and placed and not rule.startswith(CLEAN_SEAT):
        found = (d_best, T, rule, n_cand, unc)
        T, rule, n_cand, unc = prefer_seated(scorer, found, candidates[1:], part, placed_parts, cam, cfg)
        T, rule, n_cand, unc = prefer_aligned(scorer, (T, rule, n_cand, unc), part, placed_parts, cam, cfg, aligned)
    if cfg.method != "agent" and placed:
        # The depth changes which lines are hidden, and so the in-plane optimum: polish once more
        # at the settled depth and settle again from there.
        _, T = refine(scorer, T, part, cam, cfg, 0.5)
        _, T = finish(scorer, best_equivalent(scorer, T, part), part, cam, cfg)
        T, rule, n_cand, unc = settle_depth(scorer, T, part, placed_parts, cam, cfg, hover=True)
        T, rule, n_cand, unc = prefer_square(scorer, (T, rule, n_cand, unc), part, placed_parts, cam, cfg, R_principal)
    elif cfg.method != "agent":
        _, T = finish(scorer, best_equivalent(scorer, T, part), part, cam, cfg)
    twins = mirror_twins(T, part, np.asarray(cam.view_dir)) if placed else []
    if twins:
        # A mirror twin draws the same wireframe; its hidden lines (at its own settled depth) decide.
        options = [(scorer.line_type_mismatch(T), T, rule, n_cand, unc, False)]
        for Tw in twins:
            # A twin hovering off a seat cannot outrank the pose's own seat: searched only where it has none.
            Tw, r_w, n_w, u_w = settle_depth(scorer, Tw, part, placed_parts, cam, cfg, hover=not rule.startswith("seat"))
            options.append((scorer.line_type_mismatch(Tw), Tw, r_w, n_w, u_w, True))
        log.info("mirror twins: %s", [(round(o[0], 4), o[2][:30]) for o in options])
        _, T, rule, n_cand, unc, was_twin, why = choose_twin(options, cfg.twin_margin)
        rule += f"; mirror twin {'chosen' if was_twin else 'rejected'} by {why} ({len(twins)} twin(s))"
    if placed and not rule.startswith(CLEAN_SEAT):
        # A part neither seated nor square rests on no contact: its depth is what the hidden lines allow.
        iv = depth_interval(scorer, T, part, placed_parts, cam, cfg, aligned)
        sr.depth_interval = [iv.lo, iv.hi]
        wide = iv.width > UNDETERMINED_DEPTH * part.size or iv.better is not None
        if iv.off_square_deg > OFF_SQUARE_DEG and wide:
            unc = max(unc, iv.width, abs(iv.better or 0.0))
            rule += (
                f"; {OFF_SQUARE} ({iv.off_square_deg:.1f} deg): the hidden lines allow {iv.lo:+.1f} to {iv.hi:+.1f} {part.units}"
                + (f", draw best at {iv.better:+.1f}" if iv.better is not None else "")
            )
    sr.distance_px = scorer(T)
    sr.evidence = scorer.evidence(T)
    sr.renders, sr.pose = scorer.renders, T
    sr.depth_rule, sr.depth_candidates, sr.depth_uncertainty = rule, n_cand, unc
    sr.undetermined = undetermined(unc, part.size, part.units, rule)


OFF_SQUARE = "off square to the placed parts"  # the depth rule's note where the part rests on no contact
CONVENTIONS = {
    "coaxial": "the exploded-view rule (on a placed part's axis)",
    "hovering": "the exploded-view rule (off a seat along its axis)",
}


def undetermined(spread: float, size: float, units: str, rule: str = "") -> str:
    """Why a step's pose is a guess ("" when it is not): the depths the hidden lines could not
    tell apart span more than UNDETERMINED_DEPTH of the part's size (the first part's depth, with
    nothing to rest on, is the problem's to give and is not counted). Where a convention (an
    exploded view's axis, `CONVENTIONS`) picked among them, it is named: `ok` never hides one."""
    if not np.isfinite(spread) or spread <= UNDETERMINED_DEPTH * size:
        return ""
    by = next((why for key, why in CONVENTIONS.items() if rule.startswith(key)), "the depth rule's pick")
    if OFF_SQUARE in rule:
        by = "the contact rule's pick, though a part off square rests on no contact"
    return f"depth along the view: poses {spread:.1f} {units} apart explain the drawing alike ({by} taken)"
