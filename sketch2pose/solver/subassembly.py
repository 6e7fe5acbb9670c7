"""Sub-assemblies: a group built on its own (its base, its steps, its drawings), then joined to
the main assembly as one rigid body.

The group's steps are solved as a problem of their own (`Problem.group_problem`: the base where
the group's frame puts it, each drawing's centre fitted); its parts at their poses then make one
compound part, the union of their meshes in the group's frame, which the main step that adds the
group's name places like any part; each member's world pose is the compound's times its pose in
the group: T_world_member = T_world_group T_group_member.
"""

from __future__ import annotations

import numpy as np
import trimesh

from sketch2pose.cad.parts import Part, make_part
from sketch2pose.geometry.poses import transform_points


def compound_part(name: str, members: list[tuple[Part, np.ndarray]], units: str) -> Part:
    """One part of the members' meshes at their poses T_group_member [units], in the group's frame."""
    meshes = [trimesh.Trimesh(transform_points(T, p.mesh.vertices), p.mesh.faces, process=False) for p, T in members]
    return make_part(name, trimesh.util.concatenate(meshes), units)


def joined(T_world_group: np.ndarray, T_group: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each member's world pose once the group is placed: T_world_group T_group_member."""
    return {n: T_world_group @ T for n, T in T_group.items()}
