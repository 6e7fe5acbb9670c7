"""Whether a solved pose can be physically right: does the part, put at its target, overlap a part before it?

A wrong solve often puts a part through another (a shaft through a flange's wall, a leg beside
its socket and into the top): MuJoCo's contacts between the collision pieces of the part at its
target and those of the parts before it (all at their targets) give the depth.

Units: [m].
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

from robot_sim.arm import Cell


def overlaps(
    cell: Cell, order: Sequence[str], T_world_target: Mapping[str, np.ndarray], tolerance: float
) -> dict[str, tuple[str, float]]:
    """part -> (the earlier part it overlaps most, depth [m]) for every part (after the first) whose
    target overlaps an earlier part's by more than `tolerance`, each earlier part at its target.
    Moves the cell's parts: reset the cell afterwards."""
    far = 10.0
    for k, name in enumerate(order):
        T = np.eye(4)
        T[:3, 3] = [far * (k + 1), far, 1.0]  # apart and off the table
        cell.set_part_pose(name, T)
    out: dict[str, tuple[str, float]] = {}
    for k, name in enumerate(order):
        cell.set_part_pose(name, T_world_target[name])
        if k == 0:
            continue
        mujoco.mj_forward(cell.model, cell.data)
        earlier = set(order[:k])
        deepest = {o: d for o, d in cell.touching(name).items() if o in earlier}
        if deepest:
            other, depth = max(deepest.items(), key=lambda kv: kv[1])
            if depth > tolerance:
                out[name] = (other, depth)
    return out
