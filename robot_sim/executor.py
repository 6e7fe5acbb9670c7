"""Algorithm 1 in MuJoCo physics: pick every part in manual order and place it at its target.

The assembly frame is put on the table by robot_sim.layout.choose_assembly_frame (at
layout.ASSEMBLY_SPOT = (0.50, 0.20) m in the world, upright or upside down, lifted to rest 1 mm
above the table) unless T_world_assembly is given. Parts start laid out in rows in front of the
robot (layout.start_poses). Position servos track the planned joint trajectories with
mj_step; each command leads the reference by (kv/kp) * qdot_ref, which makes the position
servo (force = kp (u - q) - kv qdot) a PD on the position and velocity errors.

Grasp and release: at the grasp pose a weld between gripper and part turns on at their
current relative pose, then the fingers close, for show: the weld holds. The place moves are
planned after the grasp from the measured tcp-to-part pose, so small shifts of the part while
it is picked do not reach the placement. At release the part is welded to the world where it
is (and the grasp weld dropped), so placed parts stay put while the next ones are inserted.

Reported per part: the pose error of the part's file frame against the commanded target at the
end of the run (position in metres and in the part's units, rotation in degrees), every contact
of an arm geom with the table, floor or another part during its pick and place, and its time.
When a waypoint has no IK solution the report names the part, the waypoint and why; the parts
placed before it stay placed and the later ones are not attempted.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from robot_sim.arm import Cell, metric_part
from robot_sim.assets import SCENE_XML, home_q
from robot_sim.errors import GraspError, PlanningError, RobotError
from robot_sim.kinematics import ArmKinematics
from robot_sim.layout import choose_assembly_frame, start_poses, world_mesh
from robot_sim.planner import (
    PlannerConfig,
    Trajectory,
    Waypoint,
    pick_waypoints,
    place_waypoints,
    plan_grasp,
    plan_trajectory,
)
from sketch2pose.cad.parts import Part
from sketch2pose.geometry.poses import as_pose

log = logging.getLogger(__name__)

import mujoco  # noqa: E402  (robot_sim.arm has set MUJOCO_GL)


@dataclass(frozen=True)
class ExecutorConfig:
    """How an assembly is executed and filmed.

    Attributes:
        tol_pos: placement tolerance on position [m].
        tol_rot_deg: placement tolerance on rotation [deg].
        settle_start: time the parts are left to settle on the table before the arm moves [s].
        fps: video frame rate [1/s].
        video_size: video width and height [px].
        camera: the scene camera filmed.
        return_home: move the arm home after the last part.
        planner: pick-and-place settings.
    """

    tol_pos: float = 0.002
    tol_rot_deg: float = 2.0
    settle_start: float = 0.3
    fps: int = 25
    video_size: tuple[int, int] = (480, 360)
    camera: str = "overview"
    return_home: bool = True
    planner: PlannerConfig = field(default_factory=PlannerConfig)


@dataclass(frozen=True)
class Contact:
    """An arm geom touching something during a motion.

    Attributes:
        arm_geom: the arm's geom.
        other_geom: the table, floor or a part's geom.
        waypoint: the waypoint being moved to or held at.
        time: first sim time the pair touched in that waypoint [s].
    """

    arm_geom: str
    other_geom: str
    waypoint: str
    time: float


@dataclass(frozen=True)
class PartReport:
    """How one part went.

    Attributes:
        name: the part.
        placed: it was released at its place pose.
        error_pos: |t_achieved - t_target| in the assembly frame [m] (NaN if not placed).
        error_pos_units: the same in the part's units.
        units: the part's units.
        error_rot_deg: rotation angle between achieved and target orientation [deg].
        within_tolerance: placed and both errors within the executor's tolerances.
        contacts: contacts of arm geoms with the table or parts during its pick and place.
        sim_time: simulated time of its pick and place [s].
        wall_time: wall-clock time of its pick and place, video included [s].
        failure_waypoint: the waypoint that could not be planned (None when planned).
        failure_reason: why (None when planned).
        T_assembly_part: the achieved pose in the assembly frame [part units] (None if not placed).
        grasp_overlap: how far the pads reached over the part [m].
    """

    name: str
    placed: bool
    error_pos: float
    error_pos_units: float
    units: str
    error_rot_deg: float
    within_tolerance: bool
    contacts: tuple[Contact, ...] = ()
    sim_time: float = 0.0
    wall_time: float = 0.0
    failure_waypoint: str | None = None
    failure_reason: str | None = None
    T_assembly_part: np.ndarray | None = None
    grasp_overlap: float = float("nan")


@dataclass(frozen=True)
class ExecutionReport:
    """The whole run.

    Attributes:
        parts: one report per part, in manual order.
        T_world_assembly: where the assembly frame was put [m].
        flipped: the assembly was built upside down.
        success: every part placed within tolerance.
        sim_time: simulated time [s].
        wall_time: wall-clock time, planning and video included [s].
        plan_time: wall-clock time spent planning [s].
        video_path: the MP4 written (None without video).
        frames: video frames written.
        home_contacts: arm contacts while going home after the last part.
    """

    parts: tuple[PartReport, ...]
    T_world_assembly: np.ndarray
    flipped: bool
    success: bool
    sim_time: float
    wall_time: float
    plan_time: float
    video_path: Path | None = None
    frames: int = 0
    home_contacts: tuple[Contact, ...] = ()

    @property
    def contacts(self) -> tuple[Contact, ...]:
        return tuple(c for p in self.parts for c in p.contacts) + self.home_contacts

    def summary(self) -> str:
        """A plain-text table of the run."""
        rows = [f"{'part':<12} {'placed':<6} {'pos [mm]':>9} {'pos [units]':>11} {'rot [deg]':>9} {'contacts':>8}  note"]
        for p in self.parts:
            note = "" if p.failure_reason is None else f"{p.failure_waypoint}: {p.failure_reason}"
            rows.append(
                f"{p.name:<12} {'yes' if p.placed else 'no':<6} {1e3 * p.error_pos:>9.3f} {p.error_pos_units:>8.3f} {p.units:<2} "
                f"{p.error_rot_deg:>9.3f} {len(p.contacts):>8}  {note}"
            )
        rows.append(
            f"{'all placed within tolerance' if self.success else 'NOT all placed within tolerance'}; "
            f"{'upside down' if self.flipped else 'upright'} at {np.round(self.T_world_assembly[:3, 3], 4).tolist()} m; "
            f"sim {self.sim_time:.1f} s, wall {self.wall_time:.1f} s (planning {self.plan_time:.2f} s), {self.frames} frames"
        )
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "success": self.success,
            "flipped": self.flipped,
            "T_world_assembly": self.T_world_assembly.tolist(),
            "sim_time_s": self.sim_time,
            "wall_time_s": self.wall_time,
            "plan_time_s": self.plan_time,
            "video": None if self.video_path is None else str(self.video_path),
            "frames": self.frames,
            "parts": [
                {
                    "name": p.name,
                    "placed": p.placed,
                    "error_pos_m": p.error_pos,
                    "error_pos_units": p.error_pos_units,
                    "units": p.units,
                    "error_rot_deg": p.error_rot_deg,
                    "within_tolerance": p.within_tolerance,
                    "contacts": [c.__dict__ for c in p.contacts],
                    "sim_time_s": p.sim_time,
                    "wall_time_s": p.wall_time,
                    "failure_waypoint": p.failure_waypoint,
                    "failure_reason": p.failure_reason,
                    "grasp_overlap_m": p.grasp_overlap,
                }
                for p in self.parts
            ],
            "home_contacts": [c.__dict__ for c in self.home_contacts],
        }


class _Video:
    """Frames of one camera into an MP4 (H.264 through imageio-ffmpeg)."""

    def __init__(self, model: mujoco.MjModel, path: Path, size: tuple[int, int], fps: int, camera: str) -> None:
        import imageio.v2 as imageio

        if camera not in [model.camera(i).name for i in range(model.ncam)]:
            raise RobotError(f"scene has no camera {camera!r}; cameras: {[model.camera(i).name for i in range(model.ncam)]}")
        w, h = size
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        model.vis.quality.shadowsize = 0  # shadow maps are ~30x slower on OSMesa
        self.renderer = mujoco.Renderer(model, height=h, width=w)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        self.camera = camera
        self.writer = imageio.get_writer(str(self.path), fps=fps, codec="libx264", quality=7, macro_block_size=8)
        self.frames = 0

    def frame(self, data: mujoco.MjData) -> None:
        self.renderer.update_scene(data, camera=self.camera)
        self.writer.append_data(self.renderer.render())
        self.frames += 1

    def close(self) -> None:
        self.writer.close()
        self.renderer.close()


class _Runner:
    """Steps the physics along trajectories: servo commands, events, contacts, video, progress."""

    def __init__(self, cell: Cell, video: _Video | None, fps: int, bar: tqdm) -> None:
        self.cell, self.video, self.bar = cell, video, bar
        self.dt = cell.model.opt.timestep
        self.frame_dt = 1.0 / fps
        self.next_frame = 0.0
        self.contacts: dict[tuple[str, str, str], float] = {}

    def _tick(self, name: str, held: str | None) -> None:
        cell = self.cell
        mujoco.mj_step(cell.model, cell.data)
        if cell.data.ncon:
            for a, b in cell.arm_contacts(held):
                self.contacts.setdefault((a, b, name), float(cell.data.time))
        if self.video is not None and cell.data.time + 1e-9 >= self.next_frame:
            self.video.frame(cell.data)
            self.next_frame += self.frame_dt

    def hold(self, duration: float, q: np.ndarray, opening: float, name: str = "settle") -> None:
        self.cell.command(q, opening)
        n = round(duration / self.dt)
        for _ in range(n):
            self._tick(name, None)
        self.bar.update(n * self.dt)

    def run(self, traj: Trajectory, part: str | None, on_event) -> None:
        """Follow the trajectory; `part` is the one being picked and placed (the gripper touching
        it is not a contact worth reporting)."""
        cell, lead = self.cell, self.cell.servo_lead
        for seg in traj.segments:
            if seg.event is not None:
                on_event(seg.event)
            t_now = cell.data.time
            n = round((seg.t1 - t_now) / self.dt)
            if n <= 0:
                continue
            ts = t_now + self.dt * np.arange(1, n + 1)  # the time each step ends at
            u = seg.q(ts) + lead[None] * seg.qd(ts)
            w = seg.opening(ts)
            for k in range(n):
                cell.command(u[k], w[k])
                self._tick(seg.name, part)
            self.bar.update(n * self.dt)

    def take_contacts(self) -> tuple[Contact, ...]:
        out = tuple(Contact(a, b, w, t) for (a, b, w), t in sorted(self.contacts.items(), key=lambda kv: kv[1]))
        self.contacts = {}
        return out


def _pose_error(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """Position [m] and rotation [deg] difference of two poses."""
    dp = float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3]))
    dr = float(np.degrees(Rotation.from_matrix(T_a[:3, :3].T @ T_b[:3, :3]).magnitude()))
    return dp, dr


def assemble(
    parts: Sequence[Part],
    T_target: Mapping[str, np.ndarray],
    *,
    T_world_assembly: np.ndarray | None = None,
    seed: int = 0,
    video_path: str | Path | None = None,
    progress: bool = True,
    config: ExecutorConfig | None = None,
    scene_xml: Path = SCENE_XML,
) -> ExecutionReport:
    """Assemble `parts` (manual order; parts[0] is the base) at T_target (name -> 4x4
    T_assembly_part, translation in each part's units) with the arm, in MuJoCo physics.

    T_world_assembly: where to build [m] (default: robot_sim.layout.choose_assembly_frame).
    seed: the start layout's yaws and the IK restarts. video_path: write an MP4 of the
    config.camera view there. Never raises for an unreachable part: the report says which part
    and waypoint failed.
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
    mparts = [metric_part(p) for p in parts]
    T_ap = {}
    for p in mparts:
        T = as_pose(T_target[p.name], f"target pose of part '{p.name}'").copy()
        T[:3, 3] *= p.to_m
        T_ap[p.name] = T
    if T_world_assembly is None:
        frame = choose_assembly_frame([p.mesh for p in mparts], [T_ap[p.name] for p in mparts])
        T_wa, flipped = frame.T_world_assembly, frame.flipped
    else:
        T_wa, flipped = as_pose(T_world_assembly, "T_world_assembly"), False
    T_wt = {n: T_wa @ T for n, T in T_ap.items()}
    rng = np.random.default_rng(seed)
    T_start = start_poses({p.name: p.mesh for p in mparts}, T_wt, rng)
    cell = Cell(mparts, T_start, scene_xml)
    kin = ArmKinematics()
    q_home = home_q(Path(scene_xml))
    video = None if video_path is None else _Video(cell.model, Path(video_path), cfg.video_size, cfg.fps, cfg.camera)
    bar = tqdm(total=None, unit="sim s", disable=not progress, desc="assembling", bar_format="{desc}: {n:.1f} sim s {postfix}")
    runner = _Runner(cell, video, cfg.fps, bar)
    plan_time = 0.0
    reports: dict[str, PartReport] = {}
    try:
        runner.hold(cfg.settle_start, q_home, 0.1)
        # Dry run of the plan for every part (parts at their settled poses), so an unreachable
        # part is known before the arm moves and the progress bar knows the length.
        t0 = time.perf_counter()
        dry = _plan_all(kin, cell, mparts, T_wt, q_home, pcfg, seed)
        plan_time += time.perf_counter() - t0
        bar.total = round(cell.data.time + sum(d[1] for d in dry if d[1] is not None) + 2.0, 1)
        # {total} without a format spec: tqdm sets total to None once n passes it.
        bar.bar_format = "{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total} sim s [{elapsed}<{remaining}]{postfix}"
        placed_meshes = []
        q_cmd = q_home.copy()
        failed = None
        for p, (pick, _, err) in zip(mparts, dry):
            if failed is not None:
                reports[p.name] = _not_placed(p, None, f"not attempted: part '{failed}' failed before it")
                continue
            if err is not None:
                reports[p.name] = _not_placed(p, err.waypoint, err.reason)
                failed = p.name
                continue
            bar.set_postfix_str(p.name)
            t_part, w_part = cell.data.time, time.perf_counter()
            t0 = time.perf_counter()
            try:
                grasp, traj = pick(cell.data.time, cell.part_pose(p.name), q_cmd)
            except (PlanningError, GraspError) as exc:
                reports[p.name] = _not_placed(p, getattr(exc, "waypoint", "grasp"), getattr(exc, "reason", str(exc)))
                failed = p.name
                continue
            plan_time += time.perf_counter() - t0
            runner.run(traj, p.name, lambda ev, name=p.name: cell.attach(name) if ev == "attach" else None)
            q_cmd = traj.q_end
            # Place from the measured tcp -> part pose, so how the part sits in the hand is exact.
            T_tcp_part = np.linalg.inv(cell.tcp_pose()) @ cell.part_pose(p.name)
            measured = replace(grasp, T_part_tcp=np.linalg.inv(T_tcp_part))
            t0 = time.perf_counter()
            try:
                others = [world_mesh(m.mesh, cell.part_pose(m.name)) for m in mparts if m.name != p.name]
                z_top = max(float(m.bounds[1, 2]) for m in others) if others else 0.0
                wps = place_waypoints(measured, traj.segments[-1].T_world_tcp, T_wt[p.name], placed_meshes, z_top, p.mesh, pcfg)
                traj2 = plan_trajectory(kin, wps, q_cmd, part=p.name, t_start=cell.data.time, config=pcfg, seed=seed)
            except PlanningError as exc:
                reports[p.name] = _not_placed(p, exc.waypoint, exc.reason)
                failed = p.name
                continue
            plan_time += time.perf_counter() - t0
            runner.run(traj2, p.name, lambda ev, name=p.name: cell.fix(name) if ev == "release" else None)
            q_cmd = traj2.q_end
            placed_meshes.append(world_mesh(p.mesh, T_wt[p.name]))
            reports[p.name] = PartReport(
                p.name,
                True,
                np.nan,
                np.nan,
                p.units,
                np.nan,
                False,
                runner.take_contacts(),
                cell.data.time - t_part,
                time.perf_counter() - w_part,
                grasp_overlap=grasp.overlap,
            )
        home_contacts: tuple[Contact, ...] = ()
        if cfg.return_home:
            try:
                home = plan_trajectory(
                    kin, [Waypoint("home", None, 0.1, "joint", q=q_home)], q_cmd, part="-", t_start=cell.data.time, config=pcfg
                )
                runner.run(home, None, lambda ev: None)
            except PlanningError as exc:  # cannot happen for a joint-space goal; logged all the same
                log.warning("going home: %s", exc)
            home_contacts = runner.take_contacts()
        runner.hold(0.2, q_cmd if not cfg.return_home else q_home, 0.1, "home")
    finally:
        bar.close()
        if video is not None:
            video.close()
    # Errors at the end of the run, in the assembly frame.
    out = []
    T_aw = np.linalg.inv(T_wa)
    for p in mparts:
        r = reports[p.name]
        if r.placed:
            T_ach = T_aw @ cell.part_pose(p.name)
            dp, dr = _pose_error(T_ach, T_ap[p.name])
            T_units = T_ach.copy()
            T_units[:3, 3] /= p.to_m
            ok = dp <= cfg.tol_pos and dr <= cfg.tol_rot_deg
            r = PartReport(
                r.name,
                True,
                dp,
                dp / p.to_m,
                p.units,
                dr,
                ok,
                r.contacts,
                r.sim_time,
                r.wall_time,
                None,
                None,
                T_units,
                r.grasp_overlap,
            )
        out.append(r)
    return ExecutionReport(
        tuple(out),
        T_wa,
        flipped,
        all(r.within_tolerance for r in out),
        float(cell.data.time),
        time.perf_counter() - wall0,
        plan_time,
        None if video is None else video.path,
        0 if video is None else video.frames,
        home_contacts,
    )


def _not_placed(p, waypoint: str | None, reason: str) -> PartReport:
    return PartReport(p.name, False, np.nan, np.nan, p.units, np.nan, False, failure_waypoint=waypoint, failure_reason=reason)


def _plan_all(kin: ArmKinematics, cell: Cell, mparts, T_wt, q_home, pcfg: PlannerConfig, seed: int):
    """For each part: (pick planner, planned duration, PlanningError or None), chaining the arm's
    configuration from part to part as the execution will."""
    out = []
    q = q_home.copy()
    placed = []
    start = {p.name: cell.part_pose(p.name) for p in mparts}
    closing_ref = kin.fk(q_home)[:3, 1]

    def make_pick(p, placed_now):
        def pick(t0: float, T_now: np.ndarray, q0: np.ndarray):
            g = plan_grasp(p.mesh, T_now, T_wt[p.name], placed_now, closing_ref=closing_ref, config=pcfg, name=p.name)
            traj = plan_trajectory(kin, pick_waypoints(g, T_now, pcfg), q0, part=p.name, t_start=t0, config=pcfg, seed=seed)
            return g, traj

        return pick

    failed = False
    for p in mparts:
        pick = make_pick(p, list(placed))
        if failed:
            out.append((pick, None, None))
            continue
        try:
            g, traj = pick(0.0, start[p.name], q)
            others = [world_mesh(m.mesh, start[m.name]) for m in mparts if m.name != p.name] + placed
            z_top = max(float(m.bounds[1, 2]) for m in others) if others else 0.0
            wps = place_waypoints(g, traj.segments[-1].T_world_tcp, T_wt[p.name], placed, z_top, p.mesh, pcfg)
            traj2 = plan_trajectory(kin, wps, traj.q_end, part=p.name, config=pcfg, seed=seed)
        except GraspError as exc:
            out.append((pick, None, PlanningError(p.name, "grasp", str(exc))))
            failed = True
            continue
        except PlanningError as exc:
            out.append((pick, None, exc))
            failed = True
            continue
        out.append((pick, traj.duration + traj2.duration, None))
        q = traj2.q_end
        placed.append(world_mesh(p.mesh, T_wt[p.name]))
    return out
