"""Pick and place as Cartesian waypoints of the tcp, turned into smooth joint trajectories by IK.

A pick and place is: pre_grasp (above the part) -> grasp (straight down; the fingers close under
their force limit) -> lift (straight up to the carry height) -> carry (straight across to above
the target) -> turn (to the target orientation) -> pre_place -> pre_insert (straight down to
where the part is about to meet its mate; for a part that goes in sideways, robot_sim.ways_in,
down to its target's height beside it) -> [robot_sim.insertion: force-controlled, not planned
here] -> release (fingers open) -> retreat (straight up). The tool always points down: parts start in their
target orientation up to a yaw (robot_sim.layout), so a vertical grasp stays vertical at the
place pose.

Every straight segment is sampled in time with a minimum-jerk profile (position linear, rotation
slerp), each sample solved by IK seeded with the previous sample's solution (continuity: a jump
of more than max_joint_jump between samples is a PlanningError), and the samples are joined by
a clamped cubic spline in joint space, so the joint reference is C2 and starts and ends at rest.
Moves from a joint configuration (the first approach, going home) are minimum-jerk in joint space.

Units: [m], [rad], [s]; poses are 4x4 T_world_tcp.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from robot_sim.errors import PlanningError
from robot_sim.grasp import TABLE_Z, Grasp, PlannerConfig, plan_grasp
from robot_sim.kinematics import ArmKinematics
from robot_sim.layout import footprint_grid, heights, transform
from robot_sim.ways_in import WayIn

__all__ = [
    "Grasp",
    "PlannerConfig",
    "Segment",
    "Trajectory",
    "Waypoint",
    "insert_height",
    "pick_waypoints",
    "place_waypoints",
    "plan_grasp",
    "plan_trajectory",
    "release_waypoints",
]


@dataclass(frozen=True)
class Waypoint:
    """A tcp pose to reach.

    Attributes:
        name: pre_grasp, grasp, lift, carry, turn, pre_place, place, retreat or home.
        T_world_tcp: the pose [m] (None for a joint-space goal given by q).
        opening: finger opening during the move [m].
        speed: "transit", "approach" (straight lines) or "joint" (joint space).
        hold: time to stay after arriving [s].
        event: "grasp" or "release" at the start of the hold, else None.
        opening_after: finger opening reached during the hold [m] (None: unchanged).
        q: joint-space goal [rad] (speed "joint" only; None: IK of T_world_tcp).
    """

    name: str
    T_world_tcp: np.ndarray | None
    opening: float
    speed: str = "transit"
    hold: float = 0.0
    event: str | None = None
    opening_after: float | None = None
    q: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Segment:
    """A piece of a joint trajectory: a move (spline through IK samples) or a hold.

    Attributes:
        name: the waypoint it reaches (or holds at).
        t0, t1: start and end time [s].
        spline: q(t) [rad] on [t0, t1] (a CubicSpline; constant for a hold).
        opening0, opening1: finger opening at t0 and t1 [m] (linear in between).
        event: "grasp" / "release" at t0, else None.
        T_world_tcp: the commanded tcp pose at t1 [m].
    """

    name: str
    t0: float
    t1: float
    spline: CubicSpline
    opening0: float
    opening1: float
    event: str | None
    T_world_tcp: np.ndarray

    def q(self, t: np.ndarray) -> np.ndarray:
        return self.spline(np.clip(t, self.t0, self.t1))

    def qd(self, t: np.ndarray) -> np.ndarray:
        return self.spline(np.clip(t, self.t0, self.t1), 1)

    def opening(self, t: np.ndarray) -> np.ndarray:
        a = np.clip((np.asarray(t) - self.t0) / max(self.t1 - self.t0, 1e-9), 0.0, 1.0)
        return self.opening0 + (self.opening1 - self.opening0) * a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Segments back to back from t = 0.

    Attributes:
        segments: in time order.
    """

    segments: tuple[Segment, ...]

    @property
    def duration(self) -> float:
        return self.segments[-1].t1 if self.segments else 0.0

    @property
    def q_end(self) -> np.ndarray:
        s = self.segments[-1]
        return s.q(np.array(s.t1))

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """q [rad], qd [rad/s] and finger opening [m] at time t."""
        for s in self.segments:
            if t <= s.t1:
                break
        return s.q(np.array(t)), s.qd(np.array(t)), float(s.opening(t))


# -- grasps ---------------------------------------------------------------------------------


def _up(T: np.ndarray, dz: float) -> np.ndarray:
    T = T.copy()
    T[2, 3] += dz
    return T


def _at(T_pos: np.ndarray, T_rot: np.ndarray, z: float | None = None) -> np.ndarray:
    T = T_rot.copy()
    T[:3, 3] = T_pos[:3, 3]
    if z is not None:
        T[2, 3] = z
    return T


def pick_waypoints(grasp: Grasp, T_world_start: np.ndarray, config: PlannerConfig | None = None) -> list[Waypoint]:
    """pre_grasp (joint-space approach) and grasp (straight down; the fingers close)."""
    cfg = config or PlannerConfig()
    G = T_world_start @ grasp.T_part_tcp
    return [
        Waypoint("pre_grasp", _up(G, cfg.approach_height), grasp.open_width, "joint"),
        Waypoint("grasp", G, grasp.open_width, "approach", cfg.grasp_hold, "grasp", grasp.width),
    ]


def place_waypoints(
    grasp: Grasp,
    T_world_grasp: np.ndarray,
    T_world_place: np.ndarray,
    placed: Sequence[trimesh.Trimesh],
    z_top: float,
    part_mesh: trimesh.Trimesh,
    config: PlannerConfig | None = None,
    way: WayIn | None = None,
) -> list[Waypoint]:
    """lift, carry, turn, pre_place and pre_insert: the moves up to where the insertion starts.

    T_world_grasp: the tcp pose the part was grasped at [m]; T_world_place: the part's target
    [m]; placed: the placed parts (world meshes); z_top: the highest point of everything on the
    table [m]; part_mesh: the carried part in its file frame [m]. pre_insert holds the part
    insert_height() above its target; for a way in sideways (robot_sim.ways_in), at the target's
    height `way.backoff` back from it along the way in, reached straight down.
    """
    cfg = config or PlannerConfig()
    if way is not None and way.sideways:
        T_world_place = T_world_place.copy()
        T_world_place[:3, 3] -= way.axis * way.backoff
    P = T_world_place @ grasp.T_part_tcp
    V = transform(T_world_place, part_mesh.vertices)
    bottom = float(V[:, 2].min())
    h = P[2, 3] - bottom  # tcp above the part's underside
    under = TABLE_Z
    if placed:
        z = heights(placed, footprint_grid(trimesh.Trimesh(V, part_mesh.faces, process=False)), top=True)
        under = float(np.nanmax(np.r_[z, TABLE_Z]))
    pre_place_z = max(P[2, 3] + cfg.approach_height * 0.5, under + cfg.place_clearance + h)
    carry_z = max(T_world_grasp[2, 3] + cfg.approach_height, pre_place_z, z_top + cfg.carry_clearance + h)
    w_closed = grasp.width
    wps = [
        Waypoint("lift", _up(T_world_grasp, carry_z - T_world_grasp[2, 3]), w_closed, "approach"),
        Waypoint("carry", _at(P, T_world_grasp, carry_z), w_closed, "transit"),
        Waypoint("turn", _at(P, P, carry_z), w_closed, "transit"),
    ]
    if carry_z - pre_place_z > 1e-3:
        wps.append(Waypoint("pre_place", _at(P, P, pre_place_z), w_closed, "transit"))
    rise = 0.0 if way is not None and way.sideways else insert_height(V, under)
    wps.append(Waypoint("pre_insert", _up(P, rise), w_closed, "approach", cfg.settle))
    return wps


def insert_height(V_world_target: np.ndarray, under: float, margin: float = 0.003) -> float:
    """How far above its target the insertion starts [m]: the part's depth below the top of
    what lies under it (V: its vertices at the target [m]; under: that top [m]) plus `margin`."""
    return max(margin, under - float(V_world_target[:, 2].min()) + margin)


def release_waypoints(grasp: Grasp, T_world_tcp: np.ndarray, config: PlannerConfig | None = None) -> list[Waypoint]:
    """release (open the fingers where the tcp is) and retreat (straight up)."""
    cfg = config or PlannerConfig()
    return [
        Waypoint("release", T_world_tcp, grasp.width, "approach", cfg.release_hold, "release", grasp.open_width),
        Waypoint("retreat", _up(T_world_tcp, cfg.approach_height), grasp.open_width, "approach"),
    ]


# -- joint trajectories ---------------------------------------------------------------------
def _min_jerk(tau: np.ndarray) -> np.ndarray:
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


def _hold(name: str, t0: float, dt: float, q: np.ndarray, w0: float, w1: float, event: str | None, T: np.ndarray) -> Segment:
    spline = CubicSpline([t0, t0 + dt], np.stack([q, q]), bc_type="clamped")
    return Segment(name, t0, t0 + dt, spline, w0, w1, event, T)


def plan_trajectory(
    kin: ArmKinematics,
    waypoints: Sequence[Waypoint],
    q_start: np.ndarray,
    *,
    part: str = "part",
    t_start: float = 0.0,
    config: PlannerConfig | None = None,
    seed: int = 0,
    opening_start: float | None = None,
) -> Trajectory:
    """Joint trajectory through the waypoints from q_start [rad], starting at time t_start [s].

    Raises PlanningError naming the part and waypoint when an IK sample fails or jumps.
    """
    cfg = config or PlannerConfig()
    q = np.asarray(q_start, float).copy()
    T_prev = kin.fk(q)
    w_prev = waypoints[0].opening if opening_start is None else opening_start
    t = t_start
    segs: list[Segment] = []
    for wp in waypoints:
        if wp.speed == "joint":
            if wp.q is not None:
                q_goal = np.asarray(wp.q, float)
            else:
                res = kin.ik(wp.T_world_tcp, q, seed=seed)
                if not res.success:
                    raise PlanningError(part, wp.name, _ik_failure(res))
                q_goal = res.q
            dq = q_goal - q
            dur = max(cfg.min_duration, float(np.max(np.abs(dq))) / cfg.qd_max)
            n = max(2, int(np.ceil(dur / cfg.sample_dt)) + 1)
            tau = np.linspace(0.0, 1.0, n)
            samples = q[None] + _min_jerk(tau)[:, None] * dq[None]
            T_goal = kin.fk(q_goal)
        else:
            T_goal = wp.T_world_tcp
            dist = float(np.linalg.norm(T_goal[:3, 3] - T_prev[:3, 3]))
            ang = float(Rotation.from_matrix(T_prev[:3, :3].T @ T_goal[:3, :3]).magnitude())
            v = cfg.v_transit if wp.speed == "transit" else cfg.v_approach
            dur = max(cfg.min_duration, dist / v, ang / cfg.w_max)
            if dist < 1e-6 and ang < 1e-6:
                dur = 0.0
            samples = [q]
            if dur > 0:
                n = max(2, int(np.ceil(dur / cfg.sample_dt)) + 1)
                s = _min_jerk(np.linspace(0.0, 1.0, n))
                slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T_prev[:3, :3], T_goal[:3, :3]])))
                Rs = slerp(s).as_matrix()
                for k in range(1, n):
                    Tk = np.eye(4)
                    Tk[:3, :3] = Rs[k]
                    Tk[:3, 3] = T_prev[:3, 3] + s[k] * (T_goal[:3, 3] - T_prev[:3, 3])
                    res = kin.ik(Tk, samples[-1], seed=seed, config=cfg.ik)
                    if not res.success:
                        # One more try with restarts, kept only if it stays on the same branch.
                        res = kin.ik(Tk, samples[-1], seed=seed)
                    if not res.success:
                        raise PlanningError(part, wp.name, _ik_failure(res) + f" at {100 * s[k]:.0f}% of the way")
                    jump = float(np.max(np.abs(res.q - samples[-1])))
                    if jump > cfg.max_joint_jump:
                        raise PlanningError(
                            part,
                            wp.name,
                            f"IK jumped {jump:.2f} rad between neighbouring samples at {100 * s[k]:.0f}% of the way "
                            f"(another arm configuration; limit {cfg.max_joint_jump} rad)",
                        )
                    samples.append(res.q)
            samples = np.stack(samples)
        if dur > 0:
            # Stretch the move in time if a joint would exceed the peak speed allowed.
            ts = np.linspace(0.0, dur, len(samples))
            spline = CubicSpline(ts, samples, bc_type="clamped")
            peak = float(np.max(np.abs(spline(np.linspace(0, dur, 4 * len(samples)), 1))))
            if peak > cfg.qd_limit:
                dur *= 1.05 * peak / cfg.qd_limit
            ts = t + np.linspace(0.0, dur, len(samples))
            segs.append(
                Segment(wp.name, t, t + dur, CubicSpline(ts, samples, bc_type="clamped"), w_prev, wp.opening, None, T_goal)
            )
            t += dur
            q = samples[-1]
        w_prev = wp.opening
        if wp.hold > 0:
            w_after = wp.opening if wp.opening_after is None else wp.opening_after
            segs.append(_hold(wp.name, t, wp.hold, q, w_prev, w_after, wp.event, T_goal))
            t += wp.hold
            w_prev = w_after
        elif wp.event is not None:
            segs.append(_hold(wp.name, t, 1e-3, q, w_prev, w_prev, wp.event, T_goal))
            t += 1e-3
        T_prev = T_goal if wp.speed != "joint" else kin.fk(q)
    return Trajectory(tuple(segs))


def _ik_failure(res) -> str:
    return (
        f"no IK solution within tolerance after {res.starts} starts (best: {res.error_pos * 1e3:.2f} mm, "
        f"{np.degrees(res.error_rot):.2f} deg off); the pose is out of reach or outside the joint limits"
    )
