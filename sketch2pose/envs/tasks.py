"""Where the environment's episodes come from: the parts placed so far, the moved part, its goal.

A task is one step of Algorithm 1: `placed` parts stay at their poses, `moved` is the part the
agent moves, `T_goal` its pose in the manual's drawing. Sources:
  - bundled assemblies by name or split ("seen", "unseen", "multi"): every step k >= 1 of an
    assembly is a task (parts 0..k-1 placed at their assembled poses);
  - "procedural": seeded pairs from `partgen.random_pair` (a pool, made on first use).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sketch2pose.cad.library import SPLITS, list_assemblies, load_assembly
from sketch2pose.cad.parts import Part
from sketch2pose.errors import ProblemError, choices_message
from sketch2pose.geometry.camera import CameraSpec

PROCEDURAL = "procedural"


@dataclass(frozen=True, eq=False)
class Task:
    """One step: placed parts (fixed) and the moved part with its goal pose.

    Attributes:
        key: a unique name ("plate_peg/peg", "procedural/17").
        placed: the parts already placed, in step order.
        placed_poses: name -> T_world_part of each placed part [units].
        moved: the part to move.
        T_goal: the moved part's pose in the goal drawing [units].
        units: the unit of every mesh and pose.
    """

    key: str
    placed: tuple[Part, ...]
    placed_poses: dict[str, np.ndarray]
    moved: Part
    T_goal: np.ndarray
    units: str

    @property
    def parts(self) -> list[Part]:
        return [*self.placed, self.moved]

    @property
    def size(self) -> float:
        """Largest part size [units] (sets the view box)."""
        return max(p.size for p in self.parts)

    def camera(self, image_size: int, motion_range: float) -> CameraSpec:
        """The agent's view box: the moved part at its goal plus `motion_range` x its size on every
        side (a crop around the part: small parts next to large ones keep enough pixels)."""
        pts = self.moved.mesh.vertices @ self.T_goal[:3, :3].T + self.T_goal[:3, 3]
        return CameraSpec.fit(pts, (image_size, image_size), margin=0.0, pad=motion_range * self.moved.size)

    @property
    def goal_centre(self) -> np.ndarray:
        """World position of the moved part's bounding-box centre at the goal [units]."""
        return self.T_goal[:3, :3] @ self.moved.centre + self.T_goal[:3, 3]


@lru_cache(maxsize=64)
def _assembly_tasks(name: str) -> tuple[Task, ...]:
    asm = load_assembly(name)
    tasks = []
    for k in range(1, len(asm.parts)):
        placed = asm.parts[:k]
        tasks.append(
            Task(
                key=f"{asm.name}/{asm.parts[k].name}",
                placed=tuple(placed),
                placed_poses={p.name: asm.assembled[p.name] for p in placed},
                moved=asm.parts[k],
                T_goal=asm.assembled[asm.parts[k].name],
                units=asm.units,
            )
        )
    return tuple(tasks)


@lru_cache(maxsize=1024)  # ~0.5 MB a pair; regenerating one takes ~20 ms
def procedural_task(seed: int, index: int, mates: tuple[str, ...] | None = None) -> Task:
    """Procedural pair `index` of the pool of seed `seed` and these mates (`partgen.MATES`;
    None: the default ones), the same pair every time."""
    from sketch2pose.cad.partgen import DEFAULT_MATES, random_pair

    mates = tuple(mates or DEFAULT_MATES)
    base, moved, T_base, T_moved = random_pair(np.random.default_rng([seed, index]), mates)
    pool = f"{seed}" if set(mates) == set(DEFAULT_MATES) else f"{'+'.join(sorted(set(mates)))}/{seed}"
    return Task(f"{PROCEDURAL}/{pool}/{index}", (base,), {base.name: T_base}, moved, T_moved, "mm")


def assembly_tasks(names: Sequence[str]) -> list[Task]:
    """Every step task of the named assemblies; a split name stands for all its assemblies."""
    out: list[Task] = []
    known = list_assemblies()
    for name in names:
        if name in SPLITS:
            for a in list_assemblies(name):
                out.extend(_assembly_tasks(a))
        elif name in known:
            out.extend(_assembly_tasks(name))
        else:
            raise ProblemError(choices_message("task source", name, [*SPLITS, PROCEDURAL, *known]))
    return out
