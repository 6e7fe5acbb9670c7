"""solver.occlusion: the depths a part resting on nothing may take by its hidden lines."""

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.cad.library import load_assembly
from sketch2pose.solver.coarse import principal_alignments, principal_axes
from sketch2pose.solver.occlusion import off_square_deg


def test_off_square_is_the_angle_to_the_nearest_square_turn_up_to_symmetry():
    asm = load_assembly("flange_shaft")
    _, shaft = asm.parts
    aligned = principal_alignments(principal_axes(shaft), [np.eye(3), asm.assembled["flange"][:3, :3]])
    T = np.asarray(asm.assembled["shaft"]).copy()
    assert off_square_deg(T, shaft, aligned) < 0.01
    T[:3, :3] = Rotation.from_rotvec(np.radians(10.0) * np.array([1.0, 0.0, 0.0])).as_matrix() @ T[:3, :3]
    assert abs(off_square_deg(T, shaft, aligned) - 10.0) < 0.01
    T[:3, :3] = Rotation.from_rotvec(np.radians(33.0) * np.array([0.0, 0.0, 1.0])).as_matrix() @ T[:3, :3]
    assert abs(off_square_deg(T, shaft, aligned) - 10.0) < 0.5  # a spin about its own round axis is no turn
    assert off_square_deg(T, shaft, np.zeros((0, 3, 3))) == float("inf")
