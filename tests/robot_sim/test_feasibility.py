"""A target that overlaps the parts before it is found, with the depth; a true one is not."""

import numpy as np

from robot_sim.arm import Cell, metric_part
from robot_sim.feasibility import overlaps
from sketch2pose.cad.library import load_assembly


def test_a_leg_beside_its_socket_overlaps_the_top_and_one_in_it_does_not():
    a = load_assembly("tabletop_leg")
    parts = [metric_part(p) for p in a.parts]
    T = {}
    for p in parts:
        t = a.assembled[p.name].copy()
        t[:3, 3] *= p.to_m
        t[2, 3] += 0.3  # in the air, clear of the table
        T[p.name] = t
    cell = Cell(parts, T)
    names = [p.name for p in parts]
    assert overlaps(cell, names, T, 0.0002) == {}
    off = dict(T)
    moved = T["leg"].copy()
    moved[0, 3] += 0.003  # 3 mm beside its socket: the tenon into the top
    off["leg"] = moved
    found = overlaps(cell, names, off, 0.0002)
    assert set(found) == {"leg"} and found["leg"][0] == "top" and 0.002 < found["leg"][1] < 0.005
    np.testing.assert_allclose(cell.part_pose("leg"), moved, atol=1e-9)  # left where it was tested
