"""Where things go on the table: the assembly frame, and the disassembled parts' start poses.

World frame: that of scene.xml, z up, the table's top face at z = 0, the robot base at the
origin working towards +x. Lengths [m], angles [rad] unless a name says otherwise.

The assembly frame is placed at ASSEMBLY_SPOT on the table with one of its six axis directions
up (UPS: upright first, then upside down, then on its sides): the choice is the one in which
every part after the base can be lowered onto the parts placed before it straight from above.
A table's legs, for instance, go into sockets on the underside of its top, so the table is built
upside down, as people build it; a bushing that slides into a housing along the housing's y axis
is built with y up. Where no direction lets every part in (the gearbox: housing along z, shaft
and gear along y), the build stays upright and the blocked parts go in sideways
(robot_sim.ways_in). The assembly is then lifted so its lowest point is ASSEMBLY_GAP above the
table (the vise of robot_sim.fixture holds the base at that height).

The parts start lying in rows on the table in front of the robot, each in its target
orientation turned about the vertical by a seeded yaw of 20-80 deg either way (never its target
yaw), resting ASSEMBLY_GAP / 2 above the table so physics settles them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from robot_sim.errors import RobotError

ASSEMBLY_SPOT = (0.50, 0.20)  # world xy of the assembly frame's origin [m]
ASSEMBLY_GAP = 0.001  # height of the assembled parts' lowest point above the table [m]
START_ROWS_Y = (-0.20, -0.34)  # world y of the rows of parts waiting to be picked [m]
START_X_RANGE = (0.28, 0.68)  # world x span of a row [m]
START_GAP = 0.055  # free space between neighbouring parts in a row (room for open fingers) [m]
YAW_OFFSET_DEG = (20.0, 80.0)  # |start yaw - target yaw| is drawn from this range [deg]
BLOCKED_MAX = 0.0005  # a part lowered into place through more of the parts before it has no way in from above [m]
SIDE_SLACK = 0.001  # ... unless a sideways shift of up to this lets it in (the insertion's spiral reaches 1.6 mm) [m]
_FLIP = np.diag([1.0, -1.0, -1.0, 1.0])  # half a turn about x


def _turn(axis: str, deg: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler(axis, deg, degrees=True).as_matrix()
    return T


# assembly axis that points up -> T_world_assembly rotation that puts it up
UPS: dict[str, np.ndarray] = {
    "+z": np.eye(4),
    "-z": _FLIP,
    "+y": _turn("x", 90.0),
    "-y": _turn("x", -90.0),
    "+x": _turn("y", -90.0),
    "-x": _turn("y", 90.0),
}


def transform(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (N,3) mapped by the 4x4 pose T."""
    return np.asarray(points, float) @ T[:3, :3].T + T[:3, 3]


def rot_z(angle: float) -> np.ndarray:
    """4x4 rotation about z by `angle` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def world_mesh(mesh: trimesh.Trimesh, T_world_part: np.ndarray) -> trimesh.Trimesh:
    m = mesh.copy()
    m.apply_transform(T_world_part)
    return m


def heights(meshes: Sequence[trimesh.Trimesh], xy: np.ndarray, *, top: bool) -> np.ndarray:
    """Highest (top=True) or lowest surface z of `meshes` above each world point xy (N,2) [m];
    NaN where a vertical line through the point misses them all."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    out = np.full(len(xy), np.nan)
    for m in meshes:
        origins = np.c_[xy, np.full(len(xy), m.bounds[0, 2] - 1.0)]
        dirs = np.tile([0.0, 0.0, 1.0], (len(xy), 1))
        # Every crossing of each vertical line, then the extreme one: the single-hit mode of
        # trimesh's pure-Python intersector does not promise the nearest hit.
        loc, ray, _ = m.ray.intersects_location(origins, dirs, multiple_hits=True)
        if len(loc) == 0:
            continue
        z = np.full(len(xy), -np.inf if top else np.inf)
        if top:
            np.maximum.at(z, ray, loc[:, 2])
            hit = np.isfinite(z)
            out[hit] = np.fmax(out[hit], z[hit])
        else:
            np.minimum.at(z, ray, loc[:, 2])
            hit = np.isfinite(z)
            out[hit] = np.fmin(out[hit], z[hit])
    return out


def footprint_grid(mesh: trimesh.Trimesh, n: int = 20, shrink: float = 5e-4) -> np.ndarray:
    """An n x n grid of world xy points over the mesh's xy bounding box, shrunk by `shrink` [m]."""
    (x0, y0, _), (x1, y1, _) = mesh.bounds
    xs = np.linspace(x0 + shrink, x1 - shrink, n)
    ys = np.linspace(y0 + shrink, y1 - shrink, n)
    return np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)


def blocked_depths(parts: Sequence[trimesh.Trimesh], tol: float = 5e-4, slack: float = 0.0) -> list[float]:
    """How far each part after the first would have to pass through the parts before it when
    lowered vertically into place [m] (meshes given in their world poses; less `tol`, at least 0).

    slack: the least of that over the part shifted sideways by up to this much [m] (a pose a hair
    beside its socket, which the insertion's search finds, is not a part without a way in)."""
    out = []
    shifts = [np.zeros(2)]
    if slack > 0.0:
        t = np.arange(8) * np.pi / 4
        ring = np.column_stack([np.cos(t), np.sin(t)])
        shifts += [r * ring[k] for r in (0.5 * slack, slack) for k in range(8)]
    for i in range(1, len(parts)):
        best = np.inf
        xy0 = footprint_grid(parts[i])
        bottom = heights([parts[i]], xy0, top=False)
        for shift in shifts:
            above = heights(parts[:i], xy0 + shift, top=True)
            both = np.isfinite(bottom) & np.isfinite(above)
            best = min(best, max(0.0, float(np.max(above[both] - bottom[both])) - tol) if both.any() else 0.0)
            if best == 0.0:
                break
        out.append(best)
    return out


@dataclass(frozen=True)
class AssemblyFrame:
    """Where the assembly is built.

    Attributes:
        T_world_assembly: pose of the assembly frame in the world [m].
        flipped: not built upright (another axis than +z up).
        blocked_upright: blocked_depths() summed, upright build [m].
        blocked_flipped: blocked_depths() summed, upside-down build [m].
        up: the assembly axis that points up ("+z", "-z", "+y", ...).
        blocked: blocked_depths() summed, every direction tried [m].
    """

    T_world_assembly: np.ndarray
    flipped: bool
    blocked_upright: float
    blocked_flipped: float
    up: str = "+z"
    blocked: tuple[tuple[str, float], ...] = ()


def choose_assembly_frame(
    meshes_m: Sequence[trimesh.Trimesh], T_assembly_part_m: Sequence[np.ndarray], spot: tuple[float, float] = ASSEMBLY_SPOT
) -> AssemblyFrame:
    """The axis direction (UPS, in order) that lets each part be lowered from above onto the
    parts before it (upright when none does: the parts left blocked are reported), at `spot`,
    lifted to rest ASSEMBLY_GAP above the table.

    meshes_m and T_assembly_part_m are in metres, in assembly (step) order.
    """
    depth, worst = {}, {}
    for up, R in UPS.items():
        world = [world_mesh(m, R @ T) for m, T in zip(meshes_m, T_assembly_part_m)]
        each = blocked_depths(world)
        depth[up] = float(sum(each))
        if depth[up] == 0.0:
            worst[up] = 0.0
            break  # nothing is blocked: the later directions cannot do better
        worst[up] = max(blocked_depths(world, slack=SIDE_SLACK))
    # The least blocked of the directions that let every part in (within BLOCKED_MAX, shifted
    # sideways by up to SIDE_SLACK: a solved pose a hair beside its socket still goes in); where
    # none does, upright: turned on a side, parts meant to rest on the ones below them would be
    # put onto walls, and a shallower pass through the parts before lets none of the blocked in.
    serving = [u for u in depth if worst[u] <= BLOCKED_MAX]
    up = min(serving, key=depth.get) if serving else "+z"
    T = UPS[up].copy()
    z_min = min(float(transform(T @ Tp, m.vertices)[:, 2].min()) for m, Tp in zip(meshes_m, T_assembly_part_m))
    T[:3, 3] = [spot[0], spot[1], ASSEMBLY_GAP - z_min]
    return AssemblyFrame(
        T, up != "+z", depth["+z"], depth.get("-z", np.inf), up=up, blocked=tuple((k, float(v)) for k, v in depth.items())
    )


def start_poses(
    meshes_m: Mapping[str, trimesh.Trimesh],
    T_world_target: Mapping[str, np.ndarray],
    rng: np.random.Generator,
    *,
    rows_y: Sequence[float] = START_ROWS_Y,
    x_range: tuple[float, float] = START_X_RANGE,
    gap: float = START_GAP,
) -> dict[str, np.ndarray]:
    """T_world_part at the start for every part [m]: target orientation turned by a random yaw,
    resting on the table, packed in rows (in the given order) along +x."""
    out: dict[str, np.ndarray] = {}
    row, x = 0, x_range[0]
    for name, mesh in meshes_m.items():
        T_target = T_world_target[name]
        sign = rng.choice([-1.0, 1.0])
        yaw = sign * np.radians(rng.uniform(*YAW_OFFSET_DEG))
        centre = transform(T_target, mesh.bounding_box.vertices).mean(axis=0)
        # Turn about the vertical through the part's centre, then move into its slot.
        T = rot_z(yaw) @ _translate(-centre) @ T_target
        v = transform(T, mesh.vertices)
        lo, hi = v.min(axis=0), v.max(axis=0)
        width = hi[0] - lo[0]
        if x + width > x_range[1] and x > x_range[0]:
            row, x = row + 1, x_range[0]
        if row >= len(rows_y):
            raise RobotError(
                f"the parts do not fit in {len(rows_y)} rows of {x_range[1] - x_range[0]:.2f} m on the table; "
                f"'{name}' is left over (fewer or smaller parts, or more rows in start_poses)"
            )
        if hi[1] - lo[1] > 0.13:
            raise RobotError(f"part '{name}' is {hi[1] - lo[1]:.3f} m deep at its start pose; the rows allow 0.13 m")
        shift = np.array([x - lo[0], rows_y[row] - 0.5 * (lo[1] + hi[1]), ASSEMBLY_GAP / 2 - lo[2]])
        out[name] = _translate(shift) @ T
        x += width + gap
    return out


def _translate(t: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = t
    return T
