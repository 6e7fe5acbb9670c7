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
     `sketch2pose.solver.contact`, the hidden lines of the sketch choosing among them; with no contact
     in reach, the hidden lines alone along a depth grid;
  5. seat before shape: a pose that does not seat cleanly gives way to a near-equal drawing
     (another candidate, the pose turned end over end or tilted toward the viewer) that does.
The stop tests and choices use the drawings only, never ground truth.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from sketch2pose.drawing.distance import chamfer_distance
from sketch2pose.drawing.render import LineRenderer, LineStyle
from sketch2pose.drawing.scene import Scene
from sketch2pose.drawing.sketch import Sketch, canonical_lines
from sketch2pose.envs.tasks import Task
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import shifted
from sketch2pose.problem import Problem
from sketch2pose.solver.coarse import coarse_starts, principal_alignments, principal_axes
from sketch2pose.solver.config import DEFAULT_MODEL, METHODS, SolverConfig, SolveResult, StepResult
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
from sketch2pose.solver.refine import best_equivalent, finish, refine
from sketch2pose.solver.scoring import Scorer

__all__ = ["DEFAULT_MODEL", "METHODS", "SolveResult", "SolverConfig", "StepResult", "solve", "write_result"]
log = logging.getLogger(__name__)


CAMERA_KEYS = ("view_dir", "screen_right", "screen_up", "units_per_px", "image_size", "center_world")


def fit_step_camera(problem: Problem, k: int, poses: dict, sketch: Sketch, sr: StepResult, notes: list[str]) -> CameraSpec:
    """Step k's camera: the problem's when it names every key; else fitted (scale unless given,
    centre, roll) from the drawing of the parts placed before step k, at the sketch's size.
    What was given and what fitted is recorded in `sr`."""
    from sketch2pose.drawing.camera_fit import fit_camera

    unknown = problem.camera_unknown
    sr.camera_given = [c for c in CAMERA_KEYS if c not in unknown]
    sr.camera_read = [c for c in ("image_size",) if c in unknown]
    sr.sketch_box, sr.sketch_scale = sketch.box, sketch.scale
    guess = problem.step_camera(sketch)
    if not unknown:
        sr.camera = guess
        return guess
    placed = {n: T for n, T in poses.items() if n != problem.steps[k].adds}
    fixed = "units_per_px" not in unknown
    fit = fit_camera(problem.parts, placed, guess, sketch.lines, fixed_scale=fixed)
    cam = fit.camera
    sr.camera, sr.camera_fitted = cam, [*(() if fixed else ("units_per_px",)), "center_world", "roll_deg"]
    sr.camera_fit = {"roll_deg": fit.roll_deg, "residual_px": fit.residual_px, "renders": fit.renders, "seconds": fit.seconds}
    notes.append(
        f"step {k}: the camera spec gave no {' or '.join(unknown)}: fitted from the drawing of the placed parts "
        f"(units_per_px = {cam.units_per_px:.5g} {problem.units}"
        + (f" per sketch px, {cam.units_per_px * sketch.scale:.5g} per page px" if sketch.scale != 1.0 else "")
        + f", center_world = [{', '.join(f'{c:.4g}' for c in cam.center_world)}], roll {fit.roll_deg:+.2f} deg; "
        f"their lines lie {fit.residual_px:.2f} px from the sketch's on average)"
    )
    return cam


REFIT_SCALE = 0.005  # a refitted scale this far from the last one's solves the step again
REFIT_ROUNDS = 6  # most fits after the first


def refit_step(
    problem: Problem, k: int, poses: dict, scene: Scene, agent, cfg: SolverConfig, sr: StepResult, sketch: Sketch, notes: list
) -> Scene:
    """Where step k's scale was fitted, fit it again to the drawing of all the step's parts (the
    added one at its solved pose): the first fit saw the placed parts alone, and a small base
    part (a peg under the plate it goes into) fixes the scale loosely. While the scale moves by
    over REFIT_SCALE (at most REFIT_ROUNDS times), the step is solved again with the new camera
    and taken if all its parts then draw closer to the sketch (`chamfer_distance` of their
    lines, in the sketch's canonical form). Returns the scene, aimed with the step's camera."""
    from sketch2pose.drawing.camera_fit import fit_camera

    if "units_per_px" not in problem.camera_unknown or sr.pose is None:
        return scene
    name = problem.steps[k].adds
    placed = {n: T for n, T in poses.items() if n != name}
    upp0, best = sr.camera.units_per_px, all_parts_distance(scene, {**placed, name: sr.pose}, sketch)
    d0 = best
    for _ in range(REFIT_ROUNDS):
        fit = fit_camera(problem.parts, {**placed, name: sr.pose}, problem.step_camera(sketch), sketch.lines)
        if abs(fit.camera.units_per_px / sr.camera.units_per_px - 1.0) <= REFIT_SCALE:
            break
        again = replace(sr, camera=fit.camera)
        again.camera_fit = {"roll_deg": fit.roll_deg, "residual_px": fit.residual_px, "renders": fit.renders}
        again.camera_fit["seconds"] = fit.seconds
        scene = step_scene(scene, problem, fit.camera)
        solve_step(problem, k, poses, scene, agent, cfg, again, sketch, fit.camera)
        d = all_parts_distance(scene, {**placed, name: again.pose}, sketch)
        upp = (sr.camera.units_per_px, fit.camera.units_per_px)
        log.info("refit: units_per_px %.5g -> %.5g, parts %.3f -> %.3f px", *upp, best, d)
        if d >= best:
            sr.renders += again.renders
            break
        again.renders += sr.renders
        sr.__dict__.update(again.__dict__)
        best = d
    if sr.camera.units_per_px != upp0:
        notes.append(
            f"step {k}: the camera fitted again with {name} placed (units_per_px {upp0:.5g} -> "
            f"{sr.camera.units_per_px:.5g}) and the step solved there: its parts draw {d0:.2f} -> {best:.2f} px from the sketch"
        )
    return step_scene(scene, problem, sr.camera)


def all_parts_distance(scene: Scene, poses: dict, sketch: Sketch) -> float:
    """`chamfer_distance` [px] of the lines of the parts at `poses` to the sketch's, both in the
    sketch's canonical form (lines redrawn at one width)."""
    names = list(poses)
    scene.set_poses(poses)
    scene.set_visible(names)
    width = LineStyle.for_image(sketch.lines.shape[0]).visible_width_px
    return chamfer_distance(canonical_lines(LineRenderer(scene).draw(parts=names).lines, width)[0], sketch.lines)


def step_scene(scene: Scene | None, problem: Problem, cam: CameraSpec) -> Scene:
    """A scene drawing with `cam`: `scene` re-aimed when it has cam's view_dir and size, else a new one."""
    if scene is not None:
        if np.allclose(scene.camera.view_dir, cam.view_dir) and tuple(scene.camera.image_size) == tuple(cam.image_size):
            scene.set_camera(cam)
            return scene
        scene.close()
    return Scene(list(problem.parts), cam, problem.units)


def solve(problem: Problem, cfg: SolverConfig | None = None, progress: bool = True) -> SolveResult:
    """Solve every step; a failing step is reported (which and why) and the steps before kept."""
    cfg = cfg or SolverConfig()
    poses = dict(problem.known)
    result = SolveResult(poses={})
    full = not problem.camera_unknown
    result.camera = problem.camera if full else None
    agent = None
    if cfg.method != "refine":
        # Imported here: the agent needs torch and SB3 (seconds to import), the optimiser does not.
        from sketch2pose.solver.agent_runner import AgentRunner

        agent = AgentRunner(cfg.model, cfg.agent_lookahead, cfg.seed)
    # A full camera is one for every step; a fitted one is each step's own (step_scene).
    scene = Scene(list(problem.parts), problem.camera, problem.units) if full else None
    try:
        for k, step in enumerate(tqdm(problem.steps, desc="solve", disable=not progress)):
            t0 = time.perf_counter()
            sr = StepResult(index=k, part=step.adds)
            try:
                sketch = problem.load_sketch(k)
                cam = fit_step_camera(problem, k, poses, sketch, sr, result.notes)
                if result.camera is None:
                    result.camera = cam  # the first step's: every step's is in its StepResult
                scene = step_scene(scene, problem, cam)
                solve_step(problem, k, poses, scene, agent, cfg, sr, sketch, cam)
                scene = refit_step(problem, k, poses, scene, agent, cfg, sr, sketch, result.notes)
                poses[step.adds] = sr.pose
                result.poses[step.adds] = sr.pose
            except Sketch2PoseError as exc:
                sr.status, sr.error = "failed", str(exc)
                result.steps.append(sr)
                result.notes.append(f"step {k} ({step.adds}) failed: {exc}; the steps before it are kept")
                break
            sr.seconds = time.perf_counter() - t0
            result.steps.append(sr)
            if sr.undetermined:
                result.notes.append(f"step {k} ({step.adds}) is not determined by its drawing: {sr.undetermined}")
    finally:
        if scene is not None:
            scene.close()
        if agent is not None:
            agent.close()
    return result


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
    sr.distance_px = scorer(T)
    sr.renders, sr.pose = scorer.renders, T
    sr.depth_rule, sr.depth_candidates, sr.depth_uncertainty = rule, n_cand, unc
    sr.undetermined = undetermined(unc, part.size, part.units)


def undetermined(spread: float, size: float, units: str) -> str:
    """Why a step's pose is a guess ("" when it is not): the depths the hidden lines could not
    tell apart span more than UNDETERMINED_DEPTH of the part's size (the first part's depth, with
    nothing to rest on, is the problem's to give and is not counted)."""
    if not np.isfinite(spread) or spread <= UNDETERMINED_DEPTH * size:
        return ""
    return f"depth along the view: poses {spread:.1f} {units} apart explain the drawing alike (the depth rule's pick taken)"


def write_result(result: SolveResult, problem: Problem, out: Path, overlays: bool = True) -> Path:
    """RESULT.json and, beside it, RESULT_overlay_step_NN.png (sketch blue, found red, both black)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result.to_json(problem.units), indent=1, default=float))
    if overlays and result.poses:
        from sketch2pose.drawing.viz import overlay

        poses = {**problem.known, **result.poses}
        scene = None
        try:
            shown = list(problem.known)
            for s in result.steps:
                if s.pose is None:
                    break
                shown.append(s.part)
                # Each step's own camera (fitted per step when the file left keys out).
                scene = step_scene(scene, problem, s.camera or result.camera or problem.camera)
                d = LineRenderer(scene).draw({n: poses[n] for n in shown}, parts=shown)
                sketch = problem.load_sketch(s.index)
                path = out.parent / f"{out.stem}_overlay_step_{s.index:02d}.png"
                cv2.imwrite(str(path), overlay(sketch.lines, d.lines)[..., ::-1])
        finally:
            if scene is not None:
                scene.close()
    return out
