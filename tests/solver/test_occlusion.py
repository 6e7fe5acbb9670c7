"""solver.occlusion: the depths a part resting on nothing may take by its hidden lines."""

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.cad.hard import HARD_DIR
from sketch2pose.cad.library import load_assembly, load_assembly_file
from sketch2pose.solver.coarse import principal_alignments, principal_axes
from sketch2pose.solver.hover import axis_line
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


def test_a_part_free_to_spin_on_its_shaft_is_off_square_only_by_where_its_axis_points():
    """The gear housing's collar has no symmetry (its set screw); turned 33 deg about its bore it is
    off square by 33 deg as a box, by nothing when it is free to spin on the shaft it fits."""
    asm = load_assembly_file(HARD_DIR / "gear_housing" / "assembly.yaml")
    collar = next(p for p in asm.parts if p.name == "collar")
    aligned = principal_alignments(principal_axes(collar), [np.eye(3)])
    T = np.asarray(asm.assembled["collar"]).copy()
    _, a = axis_line(collar, T)
    T[:3, :3] = Rotation.from_rotvec(np.radians(33.0) * a).as_matrix() @ T[:3, :3]
    assert off_square_deg(T, collar, aligned, spin_free=True) < 0.5
    assert off_square_deg(T, collar, aligned) > 5.0
