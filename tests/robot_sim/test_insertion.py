"""Compliant insertion: the spiral search finds a hole beside its target, a square foot turned
past its fit goes into its pocket, the trace is recorded."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robot_sim.executor import ExecutorConfig, assemble
from robot_sim.insertion import InsertionConfig
from sketch2pose.cad.library import load_assembly


@pytest.fixture(scope="module")
def peg_beside_its_hole():
    a = load_assembly("plate_peg")
    targets = dict(a.assembled)
    T = targets["peg"].copy()
    T[0, 3] += 0.6  # mm: a solve 0.6 mm off (the peg has 0.1 mm of play), within the spiral's reach
    targets["peg"] = T
    return assemble(list(a.parts), targets, T_check=a.assembled, progress=False)


def test_the_spiral_finds_a_hole_0_6_mm_beside_the_target(peg_beside_its_hole):
    peg = peg_beside_its_hole.parts[1]
    ins = peg.insertion
    assert peg.status == "assembled", peg.failure_reason
    assert ins.seated and ins.searches >= 1
    # in its hole, not where the target put it (measured 0.13 mm off the truth, 2 searches)
    assert peg.error_pos < 0.0003 and np.linalg.norm(ins.found) <= InsertionConfig().spiral_radius


def test_the_trace_has_a_row_per_control_period(peg_beside_its_hole):
    ins = peg_beside_its_hole.parts[1].insertion
    n = len(ins.times)
    assert n > 10 and ins.wrench.shape == (n, 6) and ins.offsets.shape == (n, 2)
    assert len(ins.slip) == len(ins.commands) == len(ins.depths) == n
    assert np.all(np.diff(ins.times) > 0)
    assert ins.peak_force == pytest.approx(max(ins.forces))
    # Above the noslip zone the peg did not creep in the pads while it was searched for; pressed
    # home below it, it may (the fingers run on past the seat by the overtravel).
    above = ins.depths > InsertionConfig().noslip_zone
    assert above.any() and ins.slip[above].max() < 0.0002  # measured 0.04 mm (2.9 mm below it)


def test_a_square_foot_turned_past_its_fit_goes_into_its_pocket():
    """A 25.0 mm foot fits its 25.3 mm pocket turned less than 0.7 deg: turned 1.2 deg it meets
    the chamfer on all four sides and must turn true in the pads on the way (measured: it does up
    to 2.5 deg, and jams at 3)."""
    a = load_assembly("assets/hard/peg_board")
    board, block = a.part("board"), a.part("rectangular_hole_12mm")
    T = a.assembled[block.name].copy()
    R = Rotation.from_rotvec(np.radians(1.2) * np.array([0.0, 0.0, 1.0])).as_matrix()  # the pocket's axis
    centre = T[:3, :3] @ np.asarray(block.symmetry.origin) + T[:3, 3]  # on the block's axis [mm]
    T[:3, :3], T[:3, 3] = R @ T[:3, :3], R @ (T[:3, 3] - centre) + centre
    r = assemble([board, block], {board.name: a.assembled[board.name], block.name: T}, T_check=a.assembled,
                 progress=False, config=ExecutorConfig(return_home=False))  # fmt: skip
    placed = r.parts[1]
    assert placed.status == "assembled", placed.failure_reason
    assert placed.pushed_from > 0.0  # staged: its 3 mm above the board are too little to hold it by at the seat
    assert placed.error_pos < 0.0003  # measured 0.06 mm
    # turned true, not left 1.2 deg off (which the 2 deg judge would pass): measured 0.26 deg
    assert placed.error_rot_deg < 0.6
