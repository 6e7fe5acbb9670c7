"""The vise holds the base by friction, on parallels: pushes a part's insertion makes do not move it."""

import mujoco
import numpy as np

from robot_sim.arm import Cell, metric_part
from robot_sim.fixture import Vise
from robot_sim.layout import choose_assembly_frame, transform
from sketch2pose.cad.library import load_assembly


def _vised(name: str):
    a = load_assembly(name)
    base = metric_part(a.parts[0])
    T = a.assembled[base.name].copy()
    T[:3, 3] *= base.to_m
    f = choose_assembly_frame([base.mesh], [T])
    T_w = f.T_world_assembly @ T
    vise = Vise.around(transform(T_w, base.mesh.vertices))
    cell = Cell([base], {base.name: T_w}, fixture=vise)
    cell.clamp()
    return cell, base.name, T_w, vise


def test_the_jaws_close_across_the_narrowest_direction():
    vise = _vised("plate_peg")[3]  # the plate is 60 x 40 mm
    assert abs(abs(vise.direction[1]) - 1.0) < 1e-9 and abs(vise.half_width - 0.020) < 1e-6


def test_the_base_stays_put_under_a_20_N_push_in_any_direction():
    cell, name, T_w, _ = _vised("plate_peg")
    for _ in range(300):
        mujoco.mj_step(cell.model, cell.data)
    b = cell.part_body[name]
    for push in ([20.0, 0, 0], [0, 20.0, 0], [0, -20.0, 0], [0, 0, -20.0]):
        for _ in range(300):
            cell.data.xfrc_applied[b, :3] = push
            mujoco.mj_step(cell.model, cell.data)
        assert np.linalg.norm(cell.part_pose(name)[:3, 3] - T_w[:3, 3]) < 2e-4  # measured < 0.05 mm
    assert cell.active_welds() == [] and "fixture" in cell.touching(name)


def test_a_push_near_one_end_does_not_turn_the_base_about_the_jaws():
    # The gearbox's 8 mm plate, clamped by its sides alone, turned 4 deg under a housing pressed
    # into it near its end; the parallels under its edges carry it. 200 N there tumbled it without
    # them (121 deg); 100 N did not.
    cell, name, T_w, vise = _vised("gearbox")
    for _ in range(300):
        mujoco.mj_step(cell.model, cell.data)
    b = cell.part_body[name]
    V = cell.world_vertices(name)
    along = np.cross([0.0, 0.0, 1.0], vise.direction)  # the jaws' length
    end = V[np.argmax(V @ along)]
    force = np.array([0.0, 0.0, -200.0])
    for _ in range(500):
        cell.data.xfrc_applied[b, :3] = force
        cell.data.xfrc_applied[b, 3:] = np.cross(end - cell.data.xipos[b], force)
        mujoco.mj_step(cell.model, cell.data)
    R = cell.part_pose(name)[:3, :3] @ T_w[:3, :3].T
    turned = np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)))
    assert turned < 0.2 and np.linalg.norm(cell.part_pose(name)[:3, 3] - T_w[:3, 3]) < 5e-4  # measured 0.06 deg, 0.14 mm
