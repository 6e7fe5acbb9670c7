"""Algorithm 1 (thesis section 3.4): solve an assembly manual from its drawings, step by step.

For each step in order, with the parts placed so far fixed (one whole): the step's camera (the
problem's, or fitted to the drawing of the placed parts where the file leaves keys out), the
added part's pose up the escalation ladder (`solver.ladder`: the configured search of
`solver.step`, then wider ones while the final drawing does not explain the sketch by the
evidence test of `solver.evidence`), and, where the scale was fitted, the camera fitted again
with the part placed. A step is `ok` when its drawing explains the sketch, `doubtful` when no
rung's does, `failed` with the reason when it cannot be solved (the steps before it are kept).
The choices use the drawings only, never ground truth.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from sketch2pose.drawing.distance import chamfer_distance
from sketch2pose.drawing.render import LineRenderer, LineStyle
from sketch2pose.drawing.scene import Scene
from sketch2pose.drawing.sketch import Sketch, canonical_lines
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.problem import Problem
from sketch2pose.progress import Bar
from sketch2pose.solver.config import DEFAULT_MODEL, METHODS, SolverConfig, SolveResult, StepResult
from sketch2pose.solver.ladder import TRAIN_AGENT, Agents, climb
from sketch2pose.solver.subassembly import compound_part, joined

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
    problem: Problem,
    k: int,
    poses: dict,
    scene: Scene,
    agents: Agents,
    cfg: SolverConfig,
    sr: StepResult,
    sketch: Sketch,
    notes: list,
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
        climb(problem, k, poses, scene, agents, cfg, again, sketch, fit.camera, wider=False)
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
    """Solve every step; a failing step is reported (which and why) and the steps before kept.
    Sub-assemblies are solved first, each on its own, then joined as one body each
    (`solver.subassembly`)."""
    if not problem.subassemblies:
        return solve_steps(problem, cfg, progress)
    result = SolveResult(poses={})
    compounds, in_group = [], {}
    for g in problem.subassemblies:
        scope = problem.group_problem(g)
        part = solve_steps(scope, cfg, progress)
        result.steps += [replace(s, subassembly=g.name) for s in part.steps]
        result.notes += [f"subassembly {g.name}: {n}" for n in part.notes]
        in_group[g.name] = {**scope.known, **part.poses}
        result.scopes[g.name] = (scope, in_group[g.name])
        if len(part.poses) < len(g.steps):
            result.notes.append(f"subassembly {g.name} is not whole (a step failed): it is not joined")
            continue
        compounds.append(compound_part(g.name, [(problem.part(n), in_group[g.name][n]) for n in g.members], problem.units))
    members = {n for g in problem.subassemblies for n in g.members}
    main = replace(problem, parts=(*(p for p in problem.parts if p.name not in members), *compounds), subassemblies=())
    if len(compounds) < len(problem.subassemblies):
        whole = {c.name for c in compounds}
        cut = next(k for k, s in enumerate(main.steps) if problem.group(s.adds) is not None and s.adds not in whole)
        main = replace(main, steps=main.steps[:cut])  # the steps before the first unjoinable group are kept
    rest = solve_steps(main, cfg, progress)
    result.steps += rest.steps
    result.notes += rest.notes
    result.camera = rest.camera
    result.scopes[""] = (main, {**main.known, **rest.poses})
    for name, T in rest.poses.items():
        result.poses.update(joined(T, in_group[name]) if name in in_group else {name: T})
    return result


def inherit_open_depth(sr: StepResult, before: list[StepResult]) -> None:
    """A part put on the axis of a part whose own depth its step left open (`undetermined`) is no
    better placed along the view: the step says so. A collar slid onto an exploded shaft follows
    the shaft wherever the exploded-view rule put it."""
    if sr.undetermined or not sr.depth_from:
        return
    k = next((s.index for s in reversed(before) if s.part == sr.depth_from and s.undetermined), None)
    if k is not None:
        sr.undetermined = f"depth from {sr.depth_from}'s axis, whose own depth step {k} left open"


def solve_steps(problem: Problem, cfg: SolverConfig | None = None, progress: bool = True) -> SolveResult:
    """Solve the problem's steps in order (no sub-assemblies)."""
    cfg = cfg or SolverConfig()
    poses = dict(problem.known)
    result = SolveResult(poses={})
    full = not problem.camera_unknown
    result.camera = problem.camera if full else None
    agents = Agents(cfg)  # loaded when a rung first needs the agent
    if cfg.method != "refine" and agents.get() is None:
        raise Sketch2PoseError(f"{agents.missing}; {TRAIN_AGENT}")
    # A full camera is one for every step; a fitted one is each step's own (step_scene).
    scene = Scene(list(problem.parts), problem.camera, problem.units) if full else None
    bar = None
    try:
        bar = Bar(problem.steps, desc="solve", unit="step", enabled=progress)
        for k, step in enumerate(bar):
            bar.note(f"step {k}: {step.adds}")
            t0 = time.perf_counter()
            sr = StepResult(index=k, part=step.adds, group=step.group)
            try:
                sketch = problem.load_sketch(k)
                cam = fit_step_camera(problem, k, poses, sketch, sr, result.notes)
                if result.camera is None:
                    result.camera = cam  # the first step's: every step's is in its StepResult
                scene = step_scene(scene, problem, cam)
                # Where the scale is fitted, the ladder waits for the refit: a wrong scale leaves
                # every rung unexplained, and a wider search only finds a pose that fits it.
                refits = "units_per_px" in problem.camera_unknown
                climb(problem, k, poses, scene, agents, cfg, sr, sketch, cam, wider=not refits)
                scene = refit_step(problem, k, poses, scene, agents, cfg, sr, sketch, result.notes)
                if refits and sr.status == "doubtful" and cfg.ladder:
                    first = sr.rungs
                    climb(problem, k, poses, scene, agents, cfg, sr, sketch, sr.camera)
                    sr.rungs = first + sr.rungs[1:]
                poses[step.adds] = sr.pose
                result.poses[step.adds] = sr.pose
            except Sketch2PoseError as exc:
                sr.status, sr.error = "failed", str(exc)
                result.steps.append(sr)
                result.notes.append(f"step {k} ({step.adds}) failed: {exc}; the steps before it are kept")
                break
            sr.seconds = time.perf_counter() - t0
            inherit_open_depth(sr, result.steps)
            result.steps.append(sr)
            if sr.undetermined:
                result.notes.append(f"step {k} ({step.adds}) is not determined by its drawing: {sr.undetermined}")
            if sr.status == "doubtful":
                result.notes.append(
                    f"step {k} ({step.adds}) is doubtful: its drawing does not explain the sketch ({sr.evidence.why}); "
                    f"rungs tried: {', '.join(r['rung'] for r in sr.rungs)}; the best-explained pose is kept"
                )
    finally:
        if bar is not None:
            bar.close()  # a failed step leaves the loop early: the bar (and its last event) still ends
        if scene is not None:
            scene.close()
        agents.close()
    return result


def write_result(result: SolveResult, problem: Problem, out: Path, overlays: bool = True, images: list | None = None) -> Path:
    """RESULT.json and, beside it, RESULT_overlay_step_NN.png (sketch blue, found red, both black;
    a doubtful step's unexplained regions framed: magenta sketch lines no part explains, orange
    drawn lines the sketch lacks). `images`, where given, gets one dict a step drawn: the
    sketch as read, the solved drawing and the overlay (uint8 arrays), for the report."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    from sketch2pose.solver.instances import interchangeable

    data = result.to_json(problem.units)
    # Which parts a step's drawing cannot tell apart: each went where the drawing has one of them.
    data["interchangeable"] = [list(g) for g in interchangeable(problem)]
    out.write_text(json.dumps(data, indent=1, default=float))
    if not overlays or not result.poses:
        return out
    scopes = result.scopes or {"": (problem, {**problem.known, **result.poses})}
    for name, (scope, poses) in scopes.items():
        steps = [s for s in result.steps if s.subassembly == name]
        _overlays(
            scope,
            poses,
            steps,
            result.camera,
            out.parent / (f"{out.stem}_overlay_{name}" if name else f"{out.stem}_overlay"),
            images,
        )
    return out


def _overlays(problem: Problem, poses: dict, steps: list, camera, stem: Path, images: list | None) -> None:
    """STEM_step_NN.png of each step drawn (`write_result`), in one scope: the main assembly or a
    sub-assembly (its own problem and frame)."""
    from sketch2pose.drawing.viz import mark_regions, overlay

    scene = None
    try:
        shown = list(problem.known)
        for j, s in enumerate(steps):
            if s.pose is None:
                if images is not None:
                    images += [None] * (len(steps) - j)  # the report's pictures stay aligned with its steps
                break
            shown.append(s.part)
            # Each step's own camera (fitted per step when the file left keys out).
            scene = step_scene(scene, problem, s.camera or camera or problem.camera)
            # In the sketch's style: without hidden lines where it draws none.
            hidden = s.evidence.hidden_lines if s.evidence is not None else None
            d = LineRenderer(scene).draw({n: poses[n] for n in shown}, parts=shown, hidden=hidden)
            sketch = problem.load_sketch(s.index)
            path = stem.with_name(f"{stem.name}_step_{s.index:02d}.png")
            image = overlay(sketch.lines, d.lines)
            if s.status == "doubtful" and s.evidence is not None:
                # Where the drawing does not explain the sketch, framed: what a person should check.
                image = mark_regions(image, [(g.kind, g.box) for g in s.evidence.regions])
            cv2.imwrite(str(path), image[..., ::-1])
            if images is not None:
                images.append({"sketch": np.where(sketch.lines, 0, 255).astype(np.uint8), "drawing": d.image, "overlay": image})
    finally:
        if scene is not None:
            scene.close()
