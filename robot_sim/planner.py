"""Pick and place as Cartesian waypoints of the tcp, turned into smooth joint trajectories by IK.

A pick and place is: pre_grasp (above the part) -> grasp (straight down; attach, fingers close)
-> lift (straight up to the carry height) -> carry (straight across to above the target) ->
turn (to the target orientation) -> pre_place -> place (straight down; settle) -> release
(fingers open) -> retreat (straight up). The tool always points down: parts start in their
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
from dataclasses import dataclass, field

import numpy as np
import trimesh
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from robot_sim.assets import (
    FINGER_HALF_WIDTH,
    FINGER_OPENING_MAX,
    FINGER_THICKNESS,
    PAD_HALF_HEIGHT,
    PALM_ABOVE_TCP,
    PALM_HALF,
    TCP_TO_FINGERTIP,
)
from robot_sim.errors import GraspError, PlanningError
from robot_sim.kinematics import ArmKinematics, IKConfig
from robot_sim.layout import footprint_grid, heights, transform

TABLE_Z = 0.0  # the table's top face in the world [m]


@dataclass(frozen=True)
class PlannerConfig:
    """Speeds, clearances and timing of pick and place.

    Attributes:
        approach_height: pre-grasp height above the grasp and retreat height above the place [m].
        place_clearance: the carried part's underside above the placed parts before the last descent [m].
        carry_clearance: the carried part's underside above everything on the table while carried [m].
        v_transit: mean tcp speed of lift, carry and pre-place moves [m/s].
        v_approach: mean tcp speed of the final descents and the retreat [m/s].
        w_max: mean tool rotation speed [rad/s].
        qd_max: mean speed of the fastest joint in joint-space moves [rad/s].
        qd_limit: peak joint speed allowed anywhere; slower moves are stretched to meet it [rad/s].
        min_duration: shortest move [s].
        sample_dt: time between IK samples of a straight move [s].
        max_joint_jump: largest joint change between neighbouring IK samples [rad].
        grasp_hold: time at the grasp pose while the fingers close [s].
        settle: time at the place pose before release, for the servos to settle [s].
        release_hold: time at the place pose while the fingers open [s].
        grasp_depth: preferred depth of the tcp below the part's top [m].
        finger_clearance: least gap between fingers/palm and the table or placed parts [m].
        open_margin: extra opening on each side of the part while approaching [m].
        squeeze: closed opening is this much less than the part's width [m].
        ik: IK settings for the samples.
    """

    approach_height: float = 0.06
    place_clearance: float = 0.03
    carry_clearance: float = 0.03
    v_transit: float = 0.30
    v_approach: float = 0.10
    w_max: float = 1.5
    qd_max: float = 1.0
    qd_limit: float = 2.5
    min_duration: float = 0.4
    sample_dt: float = 0.04
    max_joint_jump: float = 0.25
    grasp_hold: float = 0.35
    settle: float = 0.35
    release_hold: float = 0.3
    grasp_depth: float = 0.012
    finger_clearance: float = 0.002
    open_margin: float = 0.012
    squeeze: float = 0.0005
    ik: IKConfig = field(default_factory=lambda: IKConfig(restarts=0))


@dataclass(frozen=True)
class Grasp:
    """A top-down grasp of a part.

    Attributes:
        T_part_tcp: the tcp pose in the part's file frame [m].
        width: pad-to-pad opening when closed on the part [m].
        open_width: pad-to-pad opening while approaching and after release [m].
        height: tcp height above the part's underside [m].
        overlap: how far the pads reach over the part along the tool axis [m] (<= 0: above it;
            the weld holds the part all the same).
    """

    T_part_tcp: np.ndarray
    width: float
    open_width: float
    height: float
    overlap: float


@dataclass(frozen=True)
class Waypoint:
    """A tcp pose to reach.

    Attributes:
        name: pre_grasp, grasp, lift, carry, turn, pre_place, place, retreat or home.
        T_world_tcp: the pose [m] (None for a joint-space goal given by q).
        opening: finger opening during the move [m].
        speed: "transit", "approach" (straight lines) or "joint" (joint space).
        hold: time to stay after arriving [s].
        event: "attach" or "release" at the start of the hold, else None.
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
        event: "attach" / "release" at t0, else None.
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
def _yaw(v: np.ndarray) -> float:
    return float(np.arctan2(v[1], v[0]))


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)


def _tool_down(p: np.ndarray, closing: np.ndarray) -> np.ndarray:
    """T_world_tcp at p with the tool axis down and the fingers closing along `closing` (horizontal)."""
    y = np.array([closing[0], closing[1], 0.0])
    y /= np.linalg.norm(y)
    z = np.array([0.0, 0.0, -1.0])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    T[:3, 3] = p
    return T


def _box_points(centre: np.ndarray, u: np.ndarray, n: np.ndarray, u_range: tuple[float, float], half_n: float) -> np.ndarray:
    """World xy points covering the rectangle centre + a u + b n, a in u_range, |b| <= half_n."""
    a = np.linspace(u_range[0], u_range[1], 6)
    b = np.linspace(-half_n, half_n, 5)
    A, B = np.meshgrid(a, b)
    return centre[None, :2] + A.reshape(-1, 1) * u[None, :2] + B.reshape(-1, 1) * n[None, :2]


def _obstacle_top(obstacles: Sequence[trimesh.Trimesh], xy: np.ndarray) -> float:
    if not obstacles:
        return TABLE_Z
    z = heights(obstacles, xy, top=True)
    return float(np.nanmax(np.r_[z, TABLE_Z]))


def _gripper_floor(obstacles: Sequence[trimesh.Trimesh], T_tcp: np.ndarray, width: float, open_width: float, h: float) -> float:
    """Lowest tcp height above the part's underside (placed at T_tcp's part) for which fingers and
    palm clear the obstacles, given the tcp's height over the underside is h now [m]."""
    p, u, n = T_tcp[:3, 3], T_tcp[:3, 1], T_tcp[:3, 0]
    bottom = p[2] - h  # the part's underside
    # MuJoCo collides the arm with each placed part's convex hull, not with its mesh.
    obstacles = [o.convex_hull for o in obstacles]
    need = 0.0
    for side in (1.0, -1.0):
        xy = _box_points(p, side * u, n, (0.5 * width, 0.5 * open_width + FINGER_THICKNESS), FINGER_HALF_WIDTH)
        need = max(need, _obstacle_top(obstacles, xy) - bottom + TCP_TO_FINGERTIP)
    xy = _box_points(p, u, n, (-PALM_HALF[1], PALM_HALF[1]), PALM_HALF[0])
    need = max(need, _obstacle_top(obstacles, xy) - bottom - PALM_ABOVE_TCP)
    return need


def plan_grasp(
    mesh: trimesh.Trimesh,
    T_world_start: np.ndarray,
    T_world_place: np.ndarray,
    placed: Sequence[trimesh.Trimesh] = (),
    *,
    closing_ref: Sequence[float] = (-1.0, 0.0, 0.0),
    config: PlannerConfig | None = None,
    name: str = "part",
) -> Grasp:
    """A top-down grasp of a part (mesh in its file frame [m]) at T_world_start that also fits
    at T_world_place among the placed parts (world meshes).

    The fingers close along the horizontal direction in which the part is narrowest; the tcp
    goes grasp_depth below the part's top unless the fingers or palm would then touch the table
    at the start or a placed part at the place pose. Of the two opposite closing directions the
    one nearer `closing_ref` (the tcp's y axis at home) is taken, so the wrist stays near home.
    """
    cfg = config or PlannerConfig()
    closing_ref = np.asarray(closing_ref, float)
    V = transform(T_world_start, mesh.vertices)
    z_b, z_t = float(V[:, 2].min()), float(V[:, 2].max())
    H = z_t - z_b
    # Part axes seen from above first, so ties go to the part's own axes.
    axes = [T_world_start[:3, k] for k in range(3) if np.linalg.norm(T_world_start[:2, k]) > 0.5]
    cands = [np.array([a[0], a[1]]) / np.linalg.norm(a[:2]) for a in axes]
    cands += [np.array([np.cos(t), np.sin(t)]) for t in np.arange(0.0, np.pi, np.pi / 36)]
    widths = np.array([np.ptp(V[:, :2] @ d) for d in cands])
    limit = FINGER_OPENING_MAX - 2 * cfg.open_margin
    best = int(np.argmin(widths + 1e-4 * (np.arange(len(cands)) >= len(axes))))
    if widths[best] > limit:
        raise GraspError(
            f"part '{name}' is {widths[best] * 1e3:.1f} mm wide in its narrowest horizontal direction; "
            f"the gripper takes parts up to {limit * 1e3:.0f} mm (opening {FINGER_OPENING_MAX * 1e3:.0f} mm less margins)"
        )
    d = np.array([*cands[best], 0.0])
    n = np.array([-d[1], d[0], 0.0])
    full_width = float(widths[best])
    open_width = min(FINGER_OPENING_MAX, full_width + 2 * cfg.open_margin)
    a, b = V[:, :2] @ d[:2], V[:, :2] @ n[:2]
    centre_xy = 0.5 * (a.min() + a.max()) * d[:2] + 0.5 * (b.min() + b.max()) * n[:2]
    R_move = T_world_place[:3, :3] @ T_world_start[:3, :3].T  # start -> place (a yaw)

    world_part = trimesh.Trimesh(V, mesh.faces, process=False)

    def pad_width(h: float, closing: np.ndarray) -> float:
        """Pad-to-pad width when closed at tcp height h: the part's section across the pads'
        middle; the full width when the pads are above the part (they close on nothing)."""
        lo, hi = max(0.0, h - PAD_HALF_HEIGHT), min(H, h + PAD_HALF_HEIGHT)
        if hi - lo <= 0.0:
            return full_width
        section = world_part.section(plane_origin=[0, 0, z_b + 0.5 * (lo + hi)], plane_normal=[0, 0, 1])
        if section is None or len(section.vertices) == 0:
            return full_width
        return min(full_width, float(np.ptp(section.vertices[:, :2] @ closing[:2])))

    options = []
    for sign in (1.0, -1.0):
        closing = sign * d
        h = H - min(cfg.grasp_depth, 0.5 * H)
        width = full_width
        # Raise the tcp until fingers (closed to the width at their height) and palm clear the
        # table at the start and the placed parts at the place pose; the width changes with the
        # height, so a few rounds.
        for _ in range(4):
            T_grasp = _tool_down(np.array([centre_xy[0], centre_xy[1], z_b + h]), closing)
            T_place = T_world_place @ np.linalg.inv(T_world_start) @ T_grasp
            floor_start = _gripper_floor((), T_grasp, width, open_width, h)
            floor_place = _gripper_floor(placed, T_place, width, open_width, h)
            h_new = max(h, floor_start + cfg.finger_clearance, floor_place + cfg.finger_clearance)
            width_new = pad_width(h_new, closing)
            if h_new == h and width_new >= width - 1e-9:
                break
            h, width = h_new, min(width, width_new)
        T_grasp = _tool_down(np.array([centre_xy[0], centre_xy[1], z_b + h]), closing)
        cost = max(abs(_wrap(_yaw(closing) - _yaw(closing_ref))), abs(_wrap(_yaw(R_move @ closing) - _yaw(closing_ref))))
        options.append((cost, h, width, T_grasp))
    _, h, width, T_grasp = min(options, key=lambda o: o[0])
    overlap = min(H, h + PAD_HALF_HEIGHT) - max(0.0, h - PAD_HALF_HEIGHT)
    return Grasp(
        T_part_tcp=np.linalg.inv(T_world_start) @ T_grasp,
        width=max(0.0, width - cfg.squeeze),
        open_width=open_width,
        height=h,
        overlap=float(overlap),
    )


# -- waypoints ------------------------------------------------------------------------------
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
    """pre_grasp (joint-space approach) and grasp (straight down; attach and close)."""
    cfg = config or PlannerConfig()
    G = T_world_start @ grasp.T_part_tcp
    return [
        Waypoint("pre_grasp", _up(G, cfg.approach_height), grasp.open_width, "joint"),
        Waypoint("grasp", G, grasp.open_width, "approach", cfg.grasp_hold, "attach", grasp.width),
    ]


def place_waypoints(
    grasp: Grasp,
    T_world_grasp: np.ndarray,
    T_world_place: np.ndarray,
    placed: Sequence[trimesh.Trimesh],
    z_top: float,
    part_mesh: trimesh.Trimesh,
    config: PlannerConfig | None = None,
) -> list[Waypoint]:
    """lift, carry, turn, pre_place, place (settle, release) and retreat.

    T_world_grasp: the tcp pose the part was grasped at [m]; T_world_place: the part's target
    [m]; placed: the placed parts (world meshes); z_top: the highest point of everything on the
    table [m]; part_mesh: the carried part in its file frame [m].
    """
    cfg = config or PlannerConfig()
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
    w_open, w_closed = grasp.open_width, grasp.width
    wps = [
        Waypoint("lift", _up(T_world_grasp, carry_z - T_world_grasp[2, 3]), w_closed, "approach"),
        Waypoint("carry", _at(P, T_world_grasp, carry_z), w_closed, "transit"),
        Waypoint("turn", _at(P, P, carry_z), w_closed, "transit"),
    ]
    if carry_z - pre_place_z > 1e-3:
        wps.append(Waypoint("pre_place", _at(P, P, pre_place_z), w_closed, "transit"))
    wps += [
        Waypoint("place", P, w_closed, "approach", cfg.settle),
        Waypoint("release", P, w_closed, "approach", cfg.release_hold, "release", w_open),
        Waypoint("retreat", _up(P, cfg.approach_height), w_open, "approach"),
    ]
    return wps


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
