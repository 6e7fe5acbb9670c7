"""Compliant insertion: the last centimetres under force control, a spiral search, a retry budget.

The arm's position servos are stiff, so compliance is added on top of them (admittance): every
control period the wrist force is read (tared at the start), and the commanded tcp pose moves:

- down at `speed` while the part pushes back less than `contact_force`; once it pushes more,
  the command backs off in proportion to the excess over `press_force` (never harder than
  `force_limit`: the descent stops);
- sideways along the lateral force (`lateral_gain`), so a chamfer or a bore's edge steers it;
- turned about the tcp along the contact moment (`tilt_gain`, at most `tilt_max_deg`), so a
  part tilted in its bore (a wedge: two-point contact) straightens.

Contact within `seat_window` of the target is a seat. Contact higher up is a jam. Before the
part has entered its hole, keeping `press_force`, the tcp walks an Archimedean spiral (pitch
`spiral_pitch`, out to `spiral_radius`) about where it jammed; when the part drops by `drop` it
has entered and the descent goes on from there. A jam after it entered is a wedge: the lateral
admittance is given `wedge_time` to centre it; then the part is lifted by `lift` and pressed
again. A spiral or a wedge that does not give counts against `retries` (a failed spiral also
returns to the nominal line); when they are spent the insertion has failed: jammed at a depth
with a force.

Units: [m], [s], [N]; poses 4x4 in the world.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from robot_sim.arm import Cell
from robot_sim.kinematics import ArmKinematics, IKConfig
from robot_sim.runner import Runner


@dataclass(frozen=True)
class InsertionConfig:
    """How a part is pushed home. Units in the module docstring.

    Attributes:
        speed: descent speed near contact [m/s]: over the first `slow_zone` of the stroke, the last
            `slow_zone` above the target, and after any contact.
        fast_speed: descent speed elsewhere (the part sliding freely down its bore) [m/s].
        slow_zone: [m].
        contact_force: axial force that means the part touches [N].
        press_force: axial force held while searching and seating [N].
        force_limit: the descent stops beyond this force [N].
        overtravel: the goal lies this far below the target, to press the part home [m].
        seat_window: contact within this of the target is a seat [m].
        lateral_gain: sideways admittance [m/s per N].
        tilt_gain: rotational admittance about the tcp, square to the tool axis [rad/s per N m].
        tilt_max_deg: the command turns at most this far from the target's orientation [deg].
        tilt_before_entry: comply in rotation before the part has entered its hole too (else only
            after: the moments at a rim and of the search's drag then turn nothing).
        backoff_gain: axial admittance above press_force [m/s per N].
        spiral_pitch: distance between the spiral's turns [m].
        spiral_radius: the search's reach about the jam point [m].
        spiral_speed: tcp speed along the spiral [m/s].
        drop: sinking this far below the jam depth during the search means the part found its way [m].
        lift: how far a failed search lifts the part before it retries [m].
        wedge_time: time given to the lateral admittance to free a wedged part [s].
        retries: searches after the first.
        seat_hold: time pressed at the seat before release [s].
        jam_time: a contact above the seat window must last this long to count as a jam [s].
        control_dt: control period [s].
        filter_tau: time constant of the force filter [s].
        timeout: give up after this long [s].
        noslip_zone: within this of the target the solver's noslip iterations are off [m]; above
            it they stay on, so the part does not creep in the pads while it is pressed and
            searched for.
    """

    speed: float = 0.006
    fast_speed: float = 0.03
    slow_zone: float = 0.006
    contact_force: float = 2.5
    press_force: float = 3.5
    force_limit: float = 25.0
    overtravel: float = 0.0015
    seat_window: float = 0.0008
    lateral_gain: float = 1e-3
    tilt_gain: float = 2.0
    tilt_max_deg: float = 2.0
    tilt_before_entry: bool = False
    backoff_gain: float = 1.5e-3
    spiral_pitch: float = 0.0003
    spiral_radius: float = 0.0016
    spiral_speed: float = 0.012
    drop: float = 0.0005
    lift: float = 0.001
    wedge_time: float = 0.4
    retries: int = 2
    seat_hold: float = 0.15
    jam_time: float = 0.04
    control_dt: float = 0.004
    filter_tau: float = 0.008
    timeout: float = 10.0
    noslip_zone: float = 0.006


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
        found: the lateral command offset at the end [m] (xy, world): a failed spiral returns to the
            nominal line, and the servos' compliance takes up part of the way, so it is no measure
            of where the hole lay.
        times: [s], forces: axial force [N], depths: depth_left [m]: the trace, one row per control period.
        wrench: the wrist wrench trace (N,6), [N], [N m].
        offsets: the lateral command offset trace (N,2) [m].
        slip: how far the part has moved in the hand since the start (N,) [m].
        commands: the commanded tcp height above the target (N,) [m].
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
    offsets: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    slip: np.ndarray = field(default_factory=lambda: np.zeros(0))
    commands: np.ndarray = field(default_factory=lambda: np.zeros(0))


def insert(
    cell: Cell,
    kin: ArmKinematics,
    runner: Runner,
    T_goal: np.ndarray,
    q_start: np.ndarray,
    opening: float,
    part: str,
    config: InsertionConfig | None = None,
    axis: np.ndarray | None = None,
) -> tuple[InsertionResult, np.ndarray]:
    """Push the held part from the tcp's pose now down to T_goal (the tcp pose at the part's
    target [world, m]) under force control. Returns the result and the last joint command [rad].

    axis: the direction of the stroke, a unit world vector (default the tool axis, down; a part
    that goes in sideways, robot_sim.ways_in, is pushed along a horizontal one). "Height" and
    "down" in this module are then measured along it."""
    cfg = config or InsertionConfig()
    # Noslip iterations off near the seat: a part landing flat on its mate (the gearbox's housing
    # on its base) with them on was spun out of the pads (23 rad/s within 3 ms) in 2 of 10
    # placements. Off for the whole stroke instead let a bushing creep in the pads while it was
    # searched for (housing_bushing 18 -> 15 of 20 trials); on above `noslip_zone` gave both back.
    noslip = cell.model.opt.noslip_iterations
    try:
        return _insert(cell, kin, runner, T_goal, q_start, opening, part, cfg, axis, noslip)
    finally:
        cell.model.opt.noslip_iterations = noslip


def _insert(
    cell, kin, runner, T_goal, q_start, opening, part, cfg: InsertionConfig, axis, noslip: int
) -> tuple[InsertionResult, np.ndarray]:
    ik_cfg = IKConfig(restarts=0)
    n_sub = max(1, round(cfg.control_dt / cell.model.opt.timestep))
    dt = n_sub * cell.model.opt.timestep
    alpha = dt / (cfg.filter_tau + dt)
    tare = cell.wrist_wrench()
    a = T_goal[:3, 2] if axis is None else np.asarray(axis, float)  # the stroke (the tool axis: down)
    z_goal = float(-a @ T_goal[:3, 3])  # "height" along -a
    start = cell.tcp_pose()
    height = float(-a @ start[:3, 3]) - z_goal  # command: height of the tcp above the target
    stroke = height
    offset = np.zeros(3)  # lateral command offset [m]
    tilt = np.zeros(3)  # rotation of the command about the tcp [rad, as a rotation vector]
    lateral_axes = np.linalg.svd(np.eye(3) - np.outer(a, a))[0][:, :2]
    q = np.asarray(q_start, float).copy()
    f_filt = np.zeros(6)
    t0 = cell.data.time
    state, jam_height, theta, centre, searches, peak = "descend", np.inf, 0.0, np.zeros(3), 0, 0.0
    entered, t_jam, t_free = False, 0.0, 0.0
    times, forces, depths, wrenches, offsets, slips, commands = [], [], [], [], [], [], []
    T_tcp_part0 = np.linalg.inv(start) @ cell.part_pose(part)
    reason = None
    while True:
        T_cmd = T_goal.copy()
        T_cmd[:3, :3] = Rotation.from_rotvec(tilt).as_matrix() @ T_goal[:3, :3]
        T_cmd[:3, 3] = T_goal[:3, 3] - a * height + offset
        res = kin.ik(T_cmd, q, config=ik_cfg)
        if res.success or res.error_pos < 1e-4:
            q = res.q
        cell.command(q, opening)
        near = float(-a @ cell.tcp_pose()[:3, 3]) - z_goal < cfg.noslip_zone
        cell.model.opt.noslip_iterations = 0 if near else noslip
        for _ in range(n_sub):
            runner.tick("insert", part)
        w = cell.wrist_wrench() - tare
        f_filt = (1 - alpha) * f_filt + alpha * w
        # The sensor reads the force on the arm side: a contact pushing the part up (along -a)
        # reads along +a, one pushing it sideways reads the opposite way.
        push = float(a @ f_filt[:3])
        lateral = -(f_filt[:3] - (f_filt[:3] @ a) * a)  # the sideways force on the part
        # The moment of the contact forces about the tcp (the sensor sits above it), square to the
        # tool axis: turning the part along it frees a wedge.
        T_tcp = cell.tcp_pose()
        r_tcp = T_tcp[:3, 3] - cell.data.site_xpos[cell.ft_site]
        moment = -(f_filt[3:] - np.cross(r_tcp, f_filt[:3]))
        moment -= (moment @ a) * a
        depth = float(-a @ T_tcp[:3, 3]) - z_goal
        t = cell.data.time - t0
        peak = max(peak, push)
        times.append(t)
        forces.append(push)
        runner.forces.append((cell.data.time, push))
        depths.append(depth)
        commands.append(height)
        wrenches.append(w)
        offsets.append(offset @ lateral_axes)
        slips.append(float(np.linalg.norm((np.linalg.inv(T_tcp) @ cell.part_pose(part))[:3, 3] - T_tcp_part0[:3, 3])))
        if state == "descend":
            if push < cfg.contact_force:
                t_free = t
                past = (stroke - height if searches == 0 else jam_height - depth) > cfg.slow_zone
                free = past and height > cfg.slow_zone
                height = max(height - (cfg.fast_speed if free else cfg.speed) * dt, -cfg.overtravel)
                if height <= -cfg.overtravel + 1e-9 and depth <= cfg.seat_window:
                    state, t_seat = "seat", t
            elif depth <= cfg.seat_window:
                state, t_seat = "seat", t
            elif t - t_free < cfg.jam_time:
                pass  # a brush against the bore's wall: hold the command and see
            else:
                state, jam_height, theta, centre, t_jam = ("wedge" if entered else "search"), depth, 0.0, offset.copy(), t
                searches += 1
        if state in ("search", "wedge") and depth < jam_height - cfg.drop:
            state, entered = "descend", True
        elif state == "search" or (state == "wedge" and t - t_jam > cfg.wedge_time):
            r = cfg.spiral_pitch * theta / (2 * np.pi)
            if state == "wedge" or r > cfg.spiral_radius:
                if searches > cfg.retries:
                    reason = f"jammed {1e3 * depth:.2f} mm above its target with {push:.1f} N ({searches} searches)"
                    break
                height, state = depth + cfg.lift, "descend"
                if not entered:
                    offset = np.zeros(3)
            else:
                theta += cfg.spiral_speed * dt / max(r, cfg.spiral_pitch)
                offset = centre + lateral_axes @ (r * np.array([np.cos(theta), np.sin(theta)]))
        if state in ("search", "wedge", "seat"):
            # hold press_force: sink while below it, back off above it
            height += (cfg.backoff_gain * (push - cfg.press_force)) * dt if push > cfg.contact_force else -cfg.speed * dt
            height = max(height, -cfg.overtravel)
        if state == "descend" and push > cfg.press_force:
            height += cfg.backoff_gain * (push - cfg.press_force) * dt
        if push > cfg.force_limit:
            height = max(height, depth)
        offset = offset + cfg.lateral_gain * lateral * dt
        if entered or cfg.tilt_before_entry:
            tilt = tilt + cfg.tilt_gain * moment * dt
        angle = float(np.linalg.norm(tilt))
        if angle > np.radians(cfg.tilt_max_deg):
            tilt *= np.radians(cfg.tilt_max_deg) / angle
        if state == "seat" and t - t_seat >= cfg.seat_hold:
            break
        if t > cfg.timeout:
            what = "jammed" if searches else "stopped"
            reason = f"{what} {1e3 * depth:.2f} mm above its target with {push:.1f} N (timed out after {cfg.timeout:.0f} s)"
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
        offsets=np.asarray(offsets).reshape(-1, 2),
        slip=np.asarray(slips),
        commands=np.asarray(commands),
    )
    return result, q
