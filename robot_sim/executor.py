"""Algorithm 1 in MuJoCo physics: pick every part in manual order and place it at its target.

The assembly frame is put on the table by robot_sim.layout.choose_assembly_frame (at
layout.ASSEMBLY_SPOT = (0.50, 0.20) m in the world, with the axis direction up that lets every
part be lowered into place, lifted to rest 1 mm above the table) unless T_world_assembly is
given. Parts start laid out in rows in front of the robot (layout.start_poses). Position
servos track the planned joint trajectories with mj_step; each command leads the reference by
(kv/kp) * qdot_ref, which makes the position servo (force = kp (u - q) - kv qdot) a PD on the
position and velocity errors.

Nothing is welded but declared fastenings. The base is loaded into the vise
(robot_sim.fixture) at its target; every other part is picked by a friction grasp (the fingers
close under their force limit), carried, pushed home under force control (robot_sim.insertion)
and released, then rests by contact. A part that cannot be lowered into place (the gearbox's
shaft along its housing's bore) is lowered beside its target and pushed in sideways
(robot_sim.ways_in); one with no way in at all is reported so, not attempted. The place moves are planned after the grasp from the
measured tcp-to-part pose, so small shifts of the part while it is picked do not reach the
placement. A part named in `fastened` (a nut, a bolt: threads are not simulated) is welded to
the base once seated; `active_welds` lists what is welded at the end. Before the arm starts,
every target is checked against the parts placed before it (robot_sim.feasibility): one that
overlaps them by more than the contact tolerance is `infeasible`, with the depth.

Reported per part (robot_sim.outcome): assembled or why not (jammed at a depth with a force,
slipped in the grasp, collided on the way, came to rest off), judged 1 s after release against
the true pose (within 1 mm / 2 deg, touching a part placed before it); the pose error of the
part's file frame (position in metres and in the part's units, rotation in degrees); the
insertion's force trace summary; every contact of an arm geom with the table, floor or another
part during its pick and place; and its time.
When a waypoint has no IK solution the report names the part, the waypoint and why; the parts
placed before it stay placed and the later ones are not attempted.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from robot_sim.arm import Cell, metric_part
from robot_sim.assets import SCENE_XML, home_q
from robot_sim.errors import GraspError, PlanningError, RobotError
from robot_sim.feasibility import overlaps
from robot_sim.fixture import Vise
from robot_sim.insertion import InsertionConfig, insert
from robot_sim.kinematics import ArmKinematics
from robot_sim.layout import choose_assembly_frame, start_poses, transform, world_mesh
from robot_sim.outcome import disturbance, is_infeasible, judged, why_not
from robot_sim.planner import (
    PlannerConfig,
    Waypoint,
    plan_trajectory,
    release_waypoints,
)
from robot_sim.plots import plot_insertions
from robot_sim.pushing import push_home
from robot_sim.reports import Contact, ExecutionReport, PartReport
from robot_sim.runner import Runner
from robot_sim.sequence import plan_all, plan_place
from robot_sim.video import Video
from robot_sim.ways_in import ways_in
from sketch2pose.cad.parts import Part
from sketch2pose.geometry.poses import as_pose
from sketch2pose.progress import Bar

__all__ = ["Contact", "ExecutionReport", "ExecutorConfig", "PartReport", "assemble"]
log = logging.getLogger(__name__)
INFEASIBLE_DEPTH = 0.0005  # a target overlapping a placed part by more than this is infeasible [m]


@dataclass(frozen=True)
class ExecutorConfig:
    """How an assembly is executed and filmed.

    Attributes:
        tol_pos: an assembled part rests this near its target [m].
        tol_rot_deg: ... and this near in rotation [deg].
        settle_start: time the parts are left to settle on the table before the arm moves [s].
        settle_after: time after a release before the part is judged [s].
        fps: video frame rate [1/s].
        video_size: video width and height [px].
        close_size: the close-up video's width and height [px] (it follows the part in the hand,
            with the insertion force drawn as a strip chart).
        camera: the scene camera filmed.
        return_home: move the arm home after the last part.
        planner: pick-and-place settings.
        insertion: force-controlled insertion settings.
    """

    tol_pos: float = 0.001
    tol_rot_deg: float = 2.0
    settle_start: float = 0.3
    settle_after: float = 1.0
    fps: int = 25
    video_size: tuple[int, int] = (480, 360)
    close_size: tuple[int, int] = (320, 240)
    camera: str = "overview"
    return_home: bool = True
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    insertion: InsertionConfig = field(default_factory=InsertionConfig)


def assemble(
    parts: Sequence[Part],
    T_target: Mapping[str, np.ndarray],
    *,
    T_check: Mapping[str, np.ndarray] | None = None,
    T_world_assembly: np.ndarray | None = None,
    seed: int = 0,
    grasp_noise: tuple[float, float] = (0.0, 0.0),
    fastened: Collection[str] = (),
    video_path: str | Path | None = None,
    progress: bool = True,
    config: ExecutorConfig | None = None,
    scene_xml: Path = SCENE_XML,
) -> ExecutionReport:
    """Assemble `parts` (manual order; parts[0] is the base, held by the vise) at T_target
    (name -> 4x4 T_assembly_part, translation in each part's units) with the arm, in MuJoCo physics.

    T_check: the poses the parts are judged against (default T_target; trials give the true
    poses while T_target is disturbed). T_world_assembly: where to build [m] (default:
    robot_sim.layout.choose_assembly_frame). seed: the start layout's yaws, the IK restarts and
    the grasp noise. grasp_noise: (position [m], rotation [rad]) standard deviations of the error
    in the tcp-to-part pose the arm believes after each grasp. fastened: parts welded to the base
    once seated (fasteners; threads are not simulated). video_path: write an MP4 there.
    Never raises for a part that fails: the report says which and why.
    """
    cfg = config or ExecutorConfig()
    pcfg = cfg.planner
    wall0 = time.perf_counter()
    if not parts:
        raise RobotError("assemble needs at least one part")
    names = [p.name for p in parts]
    if len(set(names)) != len(names):
        raise RobotError(f"part names must be unique, got {names}")
    missing = [n for n in names if n not in T_target]
    if missing:
        raise RobotError(f"no target pose for parts {missing}; T_target has {sorted(T_target)}")
    if T_check is not None and any(n not in T_check for n in names):
        raise RobotError(f"no pose to judge parts {[n for n in names if n not in T_check]} by; T_check has {sorted(T_check)}")
    unknown = sorted(set(fastened) - set(names[1:]))
    if unknown:
        raise RobotError(f"fastened names parts that are not assembled after the base: {unknown}; the parts are {names}")
    mparts = [metric_part(p) for p in parts]
    T_ap = {p.name: _metric(T_target[p.name], p, "target") for p in mparts}
    T_chk = T_ap if T_check is None else {p.name: _metric(T_check[p.name], p, "check") for p in mparts}
    if T_world_assembly is None:
        frame = choose_assembly_frame([p.mesh for p in mparts], [T_chk[p.name] for p in mparts])
        T_wa, flipped = frame.T_world_assembly, frame.flipped
    else:
        T_wa, flipped = as_pose(T_world_assembly, "T_world_assembly"), False
    T_wt = {n: T_wa @ T for n, T in T_ap.items()}
    T_wc = {n: T_wa @ T for n, T in T_chk.items()}
    # A part that cannot be lowered into place from above in the chosen build (the gearbox's shaft
    # goes in along y after its housing along z) is pushed in sideways; one that has no way in at
    # all is reported so at once, not jammed after minutes.
    ways = dict(zip(names[1:], ways_in([world_mesh(p.mesh, T_wc[p.name]) for p in mparts])))
    no_way_in = {n: w.blocked for n, w in ways.items() if not w.possible}
    rng = np.random.default_rng(seed)
    base = mparts[0]
    T_start = {base.name: T_wc[base.name]} | start_poses({p.name: p.mesh for p in mparts[1:]}, T_wt, rng)
    vise = Vise.around(transform(T_wc[base.name], base.mesh.vertices))
    cell = Cell(mparts, T_start, scene_xml, fixture=vise)
    cell.holding(False)
    infeasible = overlaps(cell, [p.name for p in mparts], T_wt, INFEASIBLE_DEPTH)
    cell.reset()
    # A target inside a placed part blocks the way in too: that one is tried, jams and is infeasible.
    no_way_in = {n: d for n, d in no_way_in.items() if n not in infeasible}
    kin = ArmKinematics()
    q_home = home_q(Path(scene_xml))
    video = close = None
    if video_path is not None:
        video = Video(cell.model, Path(video_path), cfg.video_size, cfg.fps, cfg.camera)
        close = Video(
            cell.model, close_up_path(video_path), cfg.close_size, cfg.fps, cfg.camera, follow=lambda d: _look_at(cell, runner)
        )
    bar = Bar(total=None, unit="sim s", enabled=progress, desc="assembling", bar_format="{desc}: {n:.1f} sim s {postfix}")
    runner = Runner(cell, video, cfg.fps, bar, close)
    plan_time = 0.0
    reports: dict[str, PartReport] = {base.name: judged(cell, base, T_wa, T_chk, cfg, [], fixtured=True)}
    try:
        cell.clamp()
        runner.hold(cfg.settle_start, q_home, 0.1)
        t0 = time.perf_counter()
        dry = plan_all(kin, cell, mparts, T_wt, q_home, pcfg, seed, ways)
        plan_time += time.perf_counter() - t0
        # {total} without a format spec: tqdm sets total to None once n passes it.
        bar.set_total(
            round(cell.data.time + sum(d[1] for d in dry if d[1] is not None) + 4.0 * len(mparts), 1),
            "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total} sim s [{elapsed}<{remaining}]{postfix}",
        )
        placed_meshes = [world_mesh(base.mesh, T_wc[base.name])]
        placed_names = [base.name]
        q_cmd = q_home.copy()
        for p, (pick, _, err) in zip(mparts[1:], dry[1:]):
            if p.name in no_way_in:
                reports[p.name] = not_placed(
                    p, "pre_insert",
                    f"no way in: lowered into place it would pass {1e3 * no_way_in[p.name]:.1f} mm through the parts "
                    "before it, and no stroke along the table's axes from beside its target is free (the arm's tool points down)",
                )  # fmt: skip
                continue
            if err is not None:
                reports[p.name] = not_placed(p, err.waypoint, err.reason)
                continue
            way = ways[p.name]
            bar.note(p.name)
            t_part, w_part = cell.data.time, time.perf_counter()
            t0 = time.perf_counter()
            try:
                grasp, traj = pick(cell.data.time, cell.part_pose(p.name), q_cmd)
            except (PlanningError, GraspError) as exc:
                reports[p.name] = not_placed(p, getattr(exc, "waypoint", "grasp"), getattr(exc, "reason", str(exc)))
                continue
            plan_time += time.perf_counter() - t0
            cell.holding(True)
            runner.run(traj, p.name)
            q_cmd = traj.q_end
            T_tcp_part = np.linalg.inv(cell.tcp_pose()) @ cell.part_pose(p.name)
            belief = T_tcp_part @ disturbance(rng, *grasp_noise)
            measured = replace(grasp, T_part_tcp=np.linalg.inv(belief))
            t0 = time.perf_counter()
            try:
                others = [world_mesh(m.mesh, cell.part_pose(m.name)) for m in mparts if m.name != p.name]
                traj2 = plan_place(kin, p, measured, traj, T_wt[p.name], placed_meshes, others, cell.data.time, pcfg, seed, way)
            except PlanningError as exc:
                cell.holding(False)
                runner.hold(cfg.settle_after, q_cmd, grasp.open_width, "release")
                reports[p.name] = not_placed(p, exc.waypoint, exc.reason)
                continue
            plan_time += time.perf_counter() - t0
            runner.run(traj2, p.name)
            slip = float(np.linalg.norm((np.linalg.inv(cell.tcp_pose()) @ cell.part_pose(p.name))[:3, 3] - T_tcp_part[:3, 3]))
            collided = runner.take_part_contacts()
            T_goal = T_wt[p.name] @ measured.T_part_tcp
            if grasp.stage > 0.0:
                top = float(transform(T_wt[p.name], p.mesh.vertices)[:, 2].max())
                ins, q_cmd = push_home(cell, kin, runner, T_goal, q_cmd, measured, p.name, top, cfg.insertion, pcfg, seed)
            elif way.sideways:  # nothing may stop the part at its target: not pushed past it
                icfg = replace(cfg.insertion, overtravel=0.0)
                ins, q_cmd = insert(cell, kin, runner, T_goal, q_cmd, grasp.width, p.name, icfg, axis=way.axis)
            else:
                ins, q_cmd = insert(cell, kin, runner, T_goal, q_cmd, grasp.width, p.name, cfg.insertion)
            if ins.seated and p.name in fastened:
                cell.fasten(p.name)
            t_release = cell.data.time
            cell.holding(False)
            t0 = time.perf_counter()
            try:
                traj3 = plan_trajectory(
                    kin, release_waypoints(grasp, cell.tcp_pose(), pcfg), q_cmd, part=p.name, t_start=cell.data.time,
                    config=pcfg, seed=seed,
                )  # fmt: skip
                runner.run(traj3, p.name)
                q_cmd = traj3.q_end
            except PlanningError as exc:  # the retreat is straight up from a reached pose: logged, never seen
                log.warning("retreat after %s: %s", p.name, exc)
            plan_time += time.perf_counter() - t0
            runner.hold(max(0.0, t_release + cfg.settle_after - cell.data.time), q_cmd, grasp.open_width, "settle")
            r = judged(cell, p, T_wa, T_chk, cfg, placed_names)
            reason = why_not(r, ins, slip, collided, infeasible.get(p.name), cfg)
            status = "assembled" if reason is None else ("infeasible" if is_infeasible(ins, infeasible.get(p.name)) else "failed")
            reports[p.name] = replace(
                r,
                placed=True,
                status=status,
                failure_waypoint=None if reason is None else "insert",
                failure_reason=reason,
                contacts=runner.take_contacts(),
                sim_time=cell.data.time - t_part,
                wall_time=time.perf_counter() - w_part,
                grasp_overlap=grasp.overlap,
                pushed_from=grasp.stage,
                slip=slip,
                insertion=ins,
                penetration=infeasible.get(p.name, ("", 0.0))[1],
            )
            placed_meshes.append(world_mesh(p.mesh, cell.part_pose(p.name)))
            placed_names.append(p.name)
        home_contacts: tuple[Contact, ...] = ()
        if cfg.return_home:
            home = plan_trajectory(
                kin, [Waypoint("home", None, 0.1, "joint", q=q_home)], q_cmd, part="-", t_start=cell.data.time, config=pcfg
            )
            runner.run(home, None)
            home_contacts = runner.take_contacts()
        runner.hold(0.2, q_home if cfg.return_home else q_cmd, 0.1, "home")
        # The base last: after everything went in, is it still where the vise was to hold it?
        reports[base.name] = judged(cell, base, T_wa, T_chk, cfg, [], fixtured=True)
    finally:
        bar.close()
        for v in (video, close):
            if v is not None:
                v.close()
    out = tuple(reports[n] for n in names)
    report = ExecutionReport(
        parts=out,
        T_world_assembly=T_wa,
        flipped=flipped,
        success=all(r.status in ("assembled", "fixtured") for r in out),
        sim_time=float(cell.data.time),
        wall_time=time.perf_counter() - wall0,
        plan_time=plan_time,
        video_path=None if video is None else video.path,
        close_up_path=None if close is None else close.path,
        frames=0 if video is None else video.frames,
        home_contacts=home_contacts,
        active_welds=tuple(cell.active_welds()),
    )
    if video_path is not None:
        plot_insertions(report, Path(video_path).with_name(f"{Path(video_path).stem}_forces.png"))
    return report


def close_up_path(video_path: str | Path) -> Path:
    """Where the close-up of the insertions goes: beside the video, `<name>_insertion.mp4`."""
    p = Path(video_path)
    return p.with_name(f"{p.stem}_insertion{p.suffix or '.mp4'}")


def _look_at(cell: Cell, runner: Runner) -> np.ndarray:
    """The close-up camera's target: the part in the hand (or last inserted), else the base."""
    name = runner.held or cell.part_names[0]
    return cell.data.xipos[cell.part_body[name]].copy()


def _metric(T, p, what: str) -> np.ndarray:
    T = as_pose(T, f"{what} pose of part '{p.name}'").copy()
    T[:3, 3] *= p.to_m
    return T


def not_placed(p, waypoint: str | None, reason: str | None) -> PartReport:
    """The report of a part not (yet) placed: errors NaN, the failed waypoint and why."""
    return PartReport(p.name, False, np.nan, np.nan, p.units, np.nan, False, failure_waypoint=waypoint, failure_reason=reason)
