"""Which way each part goes into its place: straight down, or sideways after a descent beside it.

The arm's tool always points down (robot_sim.planner). A part that can be lowered onto the parts
before it goes in from above. One that cannot (the gearbox's shaft runs along its housing's
bore, the gear slides onto the shaft's end) may still go in sideways: lowered to its target's
height `backoff` away from the target along one of the world's horizontal axes, where nothing is
in its way down, then pushed along that axis into place. Each direction is tested as the
vertical one is (robot_sim.layout.blocked_depths), with the world turned so that the direction
of motion points down.

Units: [m]; directions are unit vectors in the world frame (z up).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from robot_sim.layout import BLOCKED_MAX, SIDE_SLACK, blocked_depths

DOWN = (0.0, 0.0, -1.0)
SIDEWAYS = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, -1.0, 0.0))  # tried in this order
BACKOFF_MARGIN = 0.003  # the sideways stroke starts this much further back than the part must [m]
BACKOFF_STEP = 0.004  # backoffs tried from this, in steps of it [m]


@dataclass(frozen=True)
class WayIn:
    """How a part goes in.

    Attributes:
        direction: the part's motion into its place, a unit world vector (DOWN: from above;
            None: no way in for an arm whose tool points down).
        backoff: how far from its target along -direction the last stroke starts [m] (0: from
            above, the stroke's start is then robot_sim.planner.insert_height()).
        blocked: how far the part would pass through the parts before it lowered straight down [m].
    """

    direction: tuple[float, float, float] | None = DOWN
    backoff: float = 0.0
    blocked: float = 0.0

    @property
    def possible(self) -> bool:
        return self.direction is not None

    @property
    def sideways(self) -> bool:
        return self.direction is not None and self.direction != DOWN

    @property
    def axis(self) -> np.ndarray:
        return np.asarray(self.direction, float)


def _down_along(direction: Sequence[float]) -> np.ndarray:
    """4x4 rotation that turns `direction` (a world axis) into -z."""
    d = np.asarray(direction, float)
    z = -d
    x = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.5 else np.array([1.0, 0.0, 0.0])
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.vstack([x, np.cross(z, x), z])
    return T


def _moved(mesh: trimesh.Trimesh, T: np.ndarray) -> trimesh.Trimesh:
    m = mesh.copy()
    m.apply_transform(T)
    return m


def _blocked(part: trimesh.Trimesh, before: Sequence[trimesh.Trimesh], slack: float) -> float:
    """How far `part` passes through `before` lowered straight down (layout.blocked_depths) [m]."""
    return blocked_depths([trimesh.util.concatenate(list(before)), part], slack=slack)[-1]


def sideways_way(part: trimesh.Trimesh, before: Sequence[trimesh.Trimesh], direction: Sequence[float]) -> WayIn | None:
    """The sideways way in along `direction` (world meshes at their targets), or None: the stroke
    along it must be free (within BLOCKED_MAX, shifted by up to SIDE_SLACK) and the part must go
    straight down to the stroke's start, the least backoff from BACKOFF_STEP on that allows it."""
    T = _down_along(direction)
    if _blocked(_moved(part, T), [_moved(m, T) for m in before], SIDE_SLACK) > BLOCKED_MAX:
        return None
    d = np.asarray(direction, float)
    length = float(np.ptp(part.vertices @ d))
    for backoff in np.arange(BACKOFF_STEP, length + 2 * BACKOFF_STEP, BACKOFF_STEP):
        shift = np.eye(4)
        shift[:3, 3] = -d * backoff
        if _blocked(_moved(part, shift), before, 0.0) == 0.0:
            return WayIn(tuple(float(v) for v in d), float(backoff + BACKOFF_MARGIN))
    return None


def ways_in(parts: Sequence[trimesh.Trimesh]) -> list[WayIn]:
    """The way in of every part after the first (world meshes at their targets, in order): from
    above where it can be lowered into place, else the first sideways one (SIDEWAYS order) that
    works, else none (direction None)."""
    out: list[WayIn] = []
    for i, depth in enumerate(blocked_depths(parts, slack=SIDE_SLACK)[: len(parts) - 1], start=1):
        if depth <= BLOCKED_MAX:
            out.append(WayIn())
            continue
        way = None
        for direction in SIDEWAYS:
            way = sideways_way(parts[i], parts[:i], direction)
            if way is not None:
                break
        out.append(WayIn(None, 0.0, float(depth)) if way is None else WayIn(way.direction, way.backoff, float(depth)))
    return out
