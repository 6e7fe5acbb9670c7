"""Grasps: where the gripper closes on a part, from above, clear of the table and the placed parts.

Units: [m], [rad]; poses are 4x4 (T_world_part, T_world_tcp).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import trimesh

from robot_sim.assets import (
    FINGER_HALF_WIDTH,
    FINGER_OPENING_MAX,
    FINGER_THICKNESS,
    PAD_HALF_HEIGHT,
    PALM_ABOVE_TCP,
    PALM_HALF,
    TCP_TO_FINGERTIP,
)
from robot_sim.errors import GraspError
from robot_sim.kinematics import IKConfig
from robot_sim.layout import heights, transform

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
        grasp_depth: preferred depth of the tcp below the part's top [m] (grasp_low False).
        grasp_low: grasp as low as the table at the start and the placed parts at the place
            allow, so the pads hold the part near the end that meets its mate: a short lever
            for the mating forces, which would otherwise turn the part in the pads.
        finger_clearance: least gap between fingers/palm and the table or placed parts [m].
        open_margin: extra opening on each side of the part while approaching [m].
        squeeze: the closed command lies this much inside the part's width, so the finger servos
            saturate at their force limit (40 N: forcerange / kp = 4 mm a finger) [m].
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
    grasp_low: bool = True
    finger_clearance: float = 0.002
    open_margin: float = 0.012
    squeeze: float = 0.02
    ik: IKConfig = field(default_factory=lambda: IKConfig(restarts=0))


@dataclass(frozen=True)
class Grasp:
    """A top-down grasp of a part.

    Attributes:
        T_part_tcp: the tcp pose in the part's file frame [m].
        width: pad-to-pad opening when closed on the part [m].
        open_width: pad-to-pad opening while approaching and after release [m].
        height: tcp height above the part's underside [m].
        overlap: how far the pads reach over the part along the tool axis [m] (<= 0: above it,
            a grasp that cannot hold).
        stage: how far above its target the part is let go, to be pushed home with the closed
            fingertips [m] (0: inserted in the hand all the way; robot_sim.pushing).
    """

    T_part_tcp: np.ndarray
    width: float
    open_width: float
    height: float
    overlap: float
    stage: float = 0.0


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


def _gripper_floor(
    obstacles: Sequence[trimesh.Trimesh], T_tcp: np.ndarray, width: float, open_width: float, h: float, side_margin: float = 0.0
) -> float:
    """Lowest tcp height above the part's underside (placed at T_tcp's part) for which fingers and
    palm clear the obstacles, given the tcp's height over the underside is h now [m]; the
    fingers taken `side_margin` wider across the closing axis [m]."""
    p, u, n = T_tcp[:3, 3], T_tcp[:3, 1], T_tcp[:3, 0]
    bottom = p[2] - h  # the part's underside
    # MuJoCo collides the arm with each placed part's convex hull, not with its mesh.
    obstacles = [o.convex_hull for o in obstacles]
    need = 0.0
    for side in (1.0, -1.0):
        xy = _box_points(p, side * u, n, (0.5 * width, 0.5 * open_width + FINGER_THICKNESS), FINGER_HALF_WIDTH + side_margin)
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
    search: bool = False,
    stroke: Sequence[float] | None = None,
) -> Grasp:
    """A top-down grasp of a part (mesh in its file frame [m]) at T_world_start that also fits
    at T_world_place among the placed parts (world meshes).

    The fingers close along the horizontal direction in which the part is narrowest, across its
    middle; the tcp goes as low as it can (grasp_low; else grasp_depth below the part's top)
    unless the fingers or palm would then touch the table at the start or a placed part at the
    place pose. Of the two opposite closing directions the one nearer `closing_ref` (the tcp's y
    axis at home) is taken, so the wrist stays near home.

    search: also try the other horizontal axis of the part and places off its middle along the
    pads, and take the one whose pads reach furthest over it (then the nearest the middle): a
    part pushed in sideways (robot_sim.ways_in) is held where it stays clear of its mate, e.g.
    a shaft by its end behind its collar. stroke: the part's last move into its place [m, world
    vector]: fingers and palm clear the placed parts all along it too.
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
    world_part = trimesh.Trimesh(V, mesh.faces, process=False)
    R_move = T_world_place[:3, :3] @ T_world_start[:3, :3].T  # start -> place (a yaw)
    M = [T_world_place @ np.linalg.inv(T_world_start)]
    if stroke is not None:
        for f in (0.25, 0.5, 0.75, 1.0):
            back = np.eye(4)
            back[:3, 3] = -f * np.asarray(stroke, float)
            M.append(back @ M[0])
    directions = [np.array([*cands[best], 0.0])]
    if search:
        across = np.array([-cands[best][1], cands[best][0], 0.0])
        if np.ptp(V[:, :2] @ across[:2]) <= limit:
            directions.append(across)
    options = []
    for d in directions:
        n = np.array([-d[1], d[0], 0.0])
        a, b = V[:, :2] @ d[:2], V[:, :2] @ n[:2]
        mid = 0.5 * (a.min() + a.max()) * d[:2] + 0.5 * (b.min() + b.max()) * n[:2]
        reach = 0.5 * np.ptp(b) if search else 0.0  # the pads' middle anywhere over the part
        for off in np.linspace(-reach, reach, 9) if reach > 0.0 else [0.0]:
            for sign in (1.0, -1.0):
                g = _grasp_at(world_part, placed, M, mid + off * n[:2], sign * d, float(off) if search else None, H, z_b, cfg)
                closing = sign * d
                cost = max(abs(_wrap(_yaw(closing) - _yaw(closing_ref))), abs(_wrap(_yaw(R_move @ closing) - _yaw(closing_ref))))
                grip = round(min(g[3], 2 * PAD_HALF_HEIGHT, H) * 2e3) / 2e3  # [m], to 0.5 mm
                options.append(((-grip, round(abs(off) * 1e3), cost) if search else (cost,), g))
    _, (h, width, T_grasp, overlap, open_width) = min(options, key=lambda o: o[0])
    return Grasp(
        T_part_tcp=np.linalg.inv(T_world_start) @ T_grasp,
        width=max(0.0, width - cfg.squeeze),
        open_width=open_width,
        height=h,
        overlap=float(overlap),
    )


def _grasp_at(
    part: trimesh.Trimesh,
    placed: Sequence[trimesh.Trimesh],
    T_moves: Sequence[np.ndarray],
    centre_xy: np.ndarray,
    closing: np.ndarray,
    off: float | None,
    H: float,
    z_b: float,
    cfg: PlannerConfig,
) -> tuple[float, float, np.ndarray, float, float]:
    """(tcp height over the part's underside, closed width, T_world_tcp, pad overlap, open width) of
    the grasp centred at centre_xy closing along `closing`, raised until it clears the table (part
    at its start, world mesh `part`) and the placed parts (at the place and along its stroke:
    T_moves from the start). off: None for the part's whole section across the pads; else the
    pads' offset along the part [m], and only the section under them."""
    V = part.vertices
    full_width = float(np.ptp(V[:, :2] @ closing[:2]))
    open_width = min(FINGER_OPENING_MAX, full_width + 2 * cfg.open_margin)
    n = np.array([-closing[1], closing[0]])

    def pad_width(h: float) -> float:
        """Pad-to-pad width when closed at tcp height h: the part's section across the pads'
        middle; the full width when the pads are above the part (they close on nothing)."""
        lo, hi = max(0.0, h - PAD_HALF_HEIGHT), min(H, h + PAD_HALF_HEIGHT)
        if hi - lo <= 0.0:
            return full_width
        section = part.section(plane_origin=[0, 0, z_b + 0.5 * (lo + hi)], plane_normal=[0, 0, 1])
        if section is None or len(section.vertices) == 0:
            return full_width
        if off is None:
            return min(full_width, float(np.ptp(section.vertices[:, :2] @ closing[:2])))
        pts = np.concatenate([_densify(line[:, :2], 5e-4) for line in section.discrete])
        under = np.abs((pts - centre_xy) @ n) <= FINGER_HALF_WIDTH
        return min(full_width, float(np.ptp(pts[under] @ closing[:2]))) if under.any() else full_width

    h = min(PAD_HALF_HEIGHT, 0.5 * H) if cfg.grasp_low else H - min(cfg.grasp_depth, 0.5 * H)
    width = full_width if off is None else pad_width(h)
    # Raise the tcp until fingers (closed to the width at their height) and palm clear the
    # table at the start and the placed parts at the place pose; the width changes with the
    # height, so a few rounds.
    for _ in range(4):
        T_grasp = _tool_down(np.array([centre_xy[0], centre_xy[1], z_b + h]), closing)
        floor_start = _gripper_floor((), T_grasp, width, open_width, h)
        # Off the middle (a part pushed in sideways), the fingers also keep finger_clearance from
        # the placed parts beside them: they end their stroke next to the part's mate.
        margin = 0.0 if off is None else cfg.finger_clearance
        floor_place = max(_gripper_floor(placed, T @ T_grasp, width, open_width, h, margin) for T in T_moves)
        h_new = max(h, floor_start + cfg.finger_clearance, floor_place + cfg.finger_clearance)
        width_new = pad_width(h_new)
        if h_new == h and width_new >= width - 1e-9:
            break
        h, width = h_new, min(width, width_new)
    T_grasp = _tool_down(np.array([centre_xy[0], centre_xy[1], z_b + h]), closing)
    overlap = min(H, h + PAD_HALF_HEIGHT) - max(0.0, h - PAD_HALF_HEIGHT)
    return h, width, T_grasp, float(overlap), open_width


def _densify(line: np.ndarray, step: float) -> np.ndarray:
    """Points every `step` [m] along a polyline (N,2), its vertices included."""
    out = [line[:1]]
    for p, q in itertools.pairwise(line):
        k = max(1, int(np.ceil(np.linalg.norm(q - p) / step)))
        out.append(p + (q - p) * (np.arange(1, k + 1) / k)[:, None])
    return np.concatenate(out)


# -- waypoints ------------------------------------------------------------------------------
