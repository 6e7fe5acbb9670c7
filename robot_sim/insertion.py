"""Compliant insertion: the last centimetres under force control, a spiral search, a retry budget.

The arm's position servos are stiff, so compliance is added on top of them (admittance): every
control period the wrist force is read (tared at the start), and the commanded tcp pose moves:

- down at `speed` while the part pushes back less than `contact_force`; once it pushes more,
  the command backs off in proportion to the excess over `press_force` (never harder than
  `force_limit`: the descent stops);
- sideways along the lateral force (`lateral_gain`), so a chamfer or a bore's edge steers it.

Contact within `seat_window` of the target is a seat. Contact higher up is a jam: keeping
`press_force`, the tcp walks an Archimedean spiral (pitch `spiral_pitch`, out to
`spiral_radius`) about where it jammed; when the part drops by `drop` the descent goes on from
there. A spiral that ends without a drop lifts the part by `lift`, returns to the nominal line and
tries again, `retries` times; then the insertion has failed: jammed at a depth with a force.

Units: [m], [s], [N]; poses 4x4 in the world.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robot_sim.arm import Cell
from robot_sim.kinematics import ArmKinematics, IKConfig
from robot_sim.runner import Runner


@dataclass(frozen=True)
class InsertionConfig:
    """How a part is pushed home. Units in the module docstring.

    Attributes:
        speed: descent speed [m/s].
        contact_force: axial force that means the part touches [N].
        press_force: axial force held while searching and seating [N].
        force_limit: the descent stops beyond this force [N].
        overtravel: the goal lies this far below the target, to press the part home [m].
        seat_window: contact within this of the target is a seat [m].
        lateral_gain: sideways admittance [m/s per N].
        backoff_gain: axial admittance above press_force [m/s per N].
        spiral_pitch: distance between the spiral's turns [m].
        spiral_radius: the search's reach about the jam point [m].
        spiral_speed: tcp speed along the spiral [m/s].
        drop: sinking this far below the jam depth during the search means the part found its way [m].
        lift: how far a failed search lifts the part before it retries [m].
        retries: searches after the first.
        seat_hold: time pressed at the seat before release [s].
        control_dt: control period [s].
        filter_tau: time constant of the force filter [s].
        timeout: give up after this long [s].
    """

    speed: float = 0.015
    contact_force: float = 4.0
    press_force: float = 6.0
    force_limit: float = 25.0
    overtravel: float = 0.0015
    seat_window: float = 0.0012
    lateral_gain: float = 2e-4
    backoff_gain: float = 1.5e-3
    spiral_pitch: float = 0.0003
    spiral_radius: float = 0.0016
    spiral_speed: float = 0.012
    drop: float = 0.0005
    lift: float = 0.002
    retries: int = 1
    seat_hold: float = 0.15
    control_dt: float = 0.004
    filter_tau: float = 0.008
    timeout: float = 8.0


@dataclass(frozen=True)
class InsertionResult:
    """How an insertion went.

    Attributes:
        seated: the part reached its seat (contact within seat_window, or the goal without contact).
        reason: why not (None when seated).
        depth_left: the tcp's height above the target at the end [m] (negative: below it).
        peak_force: largest axial force [N].
        duration: time from the start to the seat or the failure [s].
        searches: spirals walked.
        found: the lateral offset the part went in at [m] (xy, world).
        times: [s], forces: axial force [N], depths: depth_left [m]: the trace, one row per control period.
        wrench: the wrist wrench trace (N,6), [N], [N m].
    """

    seated: bool
    reason: str | None
    depth_left: float
    peak_force: float
    duration: float
    searches: int
    found: np.ndarray = field(default_factory=lambda: np.zeros(2))
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    forces: np.ndarray = field(default_factory=lambda: np.zeros(0))
    depths: np.ndarray = field(default_factory=lambda: np.zeros(0))
    wrench: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))


def insert(
    cell: Cell,
    kin: ArmKinematics,
    runner: Runner,
    T_goal: np.ndarray,
    q_start: np.ndarray,
    opening: float,
    part: str,
    config: InsertionConfig | None = None,
) -> tuple[InsertionResult, np.ndarray]:
    """Push the held part from the tcp's pose now down to T_goal (the tcp pose at the part's
    target [world, m]) under force control. Returns the result and the last joint command [rad]."""
    cfg = config or InsertionConfig()
    ik_cfg = IKConfig(restarts=0)
    n_sub = max(1, round(cfg.control_dt / cell.model.opt.timestep))
    dt = n_sub * cell.model.opt.timestep
    alpha = dt / (cfg.filter_tau + dt)
    tare = cell.wrist_wrench()
    a = T_goal[:3, 2]  # the tool axis (down)
    z_goal = float(-a @ T_goal[:3, 3])  # "height" along -a
    start = cell.tcp_pose()
    height = float(-a @ start[:3, 3]) - z_goal  # command: height of the tcp above the target
    offset = np.zeros(3)  # lateral command offset [m]
    lateral_axes = np.linalg.svd(np.eye(3) - np.outer(a, a))[0][:, :2]
    q = np.asarray(q_start, float).copy()
    f_filt = np.zeros(6)
    t0 = cell.data.time
    state, jam_height, theta, centre, searches, peak = "descend", np.inf, 0.0, np.zeros(3), 0, 0.0
    times, forces, depths, wrenches = [], [], [], []
    reason = None
    while True:
        T_cmd = T_goal.copy()
        T_cmd[:3, 3] = T_goal[:3, 3] - a * height + offset
        res = kin.ik(T_cmd, q, config=ik_cfg)
        if res.success or res.error_pos < 1e-4:
            q = res.q
        cell.command(q, opening)
        for _ in range(n_sub):
            runner.tick("insert", part)
        w = cell.wrist_wrench() - tare
        f_filt = (1 - alpha) * f_filt + alpha * w
        push = float(-a @ f_filt[:3]) * -1.0  # the part pushed back along -a (up) on the gripper
        lateral = f_filt[:3] - (f_filt[:3] @ a) * a
        depth = float(-a @ cell.tcp_pose()[:3, 3]) - z_goal
        t = cell.data.time - t0
        peak = max(peak, push)
        times.append(t)
        forces.append(push)
        depths.append(depth)
        wrenches.append(w)
        if state == "descend":
            if push < cfg.contact_force:
                height = max(height - cfg.speed * dt, -cfg.overtravel)
                if height <= -cfg.overtravel + 1e-9 and depth <= cfg.seat_window:
                    state, t_seat = "seat", t
            elif depth <= cfg.seat_window:
                state, t_seat = "seat", t
            else:
                state, jam_height, theta, centre = "search", depth, 0.0, offset.copy()
                searches += 1
        if state == "search":
            if depth < jam_height - cfg.drop:
                state = "descend"
            else:
                r = cfg.spiral_pitch * theta / (2 * np.pi)
                if r > cfg.spiral_radius:
                    if searches > cfg.retries:
                        reason = f"jammed {1e3 * depth:.2f} mm above its target with {push:.1f} N after {searches} spiral search(es)"
                        break
                    height, offset, state = depth + cfg.lift, np.zeros(3), "descend"
                else:
                    theta += cfg.spiral_speed * dt / max(r, cfg.spiral_pitch)
                    offset = centre + lateral_axes @ (r * np.array([np.cos(theta), np.sin(theta)]))
        if state in ("search", "seat"):
            # hold press_force: sink while below it, back off above it
            height += (cfg.backoff_gain * (push - cfg.press_force)) * dt if push > cfg.contact_force else -cfg.speed * dt
            height = max(height, -cfg.overtravel)
        if state == "descend" and push > cfg.press_force:
            height += cfg.backoff_gain * (push - cfg.press_force) * dt
        if push > cfg.force_limit:
            height = max(height, depth)
        offset = offset + cfg.lateral_gain * lateral * dt
        if state == "seat" and t - t_seat >= cfg.seat_hold:
            break
        if t > cfg.timeout:
            reason = f"timed out {1e3 * depth:.2f} mm above its target ({push:.1f} N) after {cfg.timeout:.0f} s"
            break
    seated = reason is None
    found = np.asarray(offset @ lateral_axes, float)
    result = InsertionResult(
        seated=seated,
        reason=reason,
        depth_left=depths[-1],
        peak_force=peak,
        duration=(t_seat if seated else times[-1]),
        searches=searches,
        found=found,
        times=np.asarray(times),
        forces=np.asarray(forces),
        depths=np.asarray(depths),
        wrench=np.asarray(wrenches).reshape(-1, 6),
    )
    return result, q
