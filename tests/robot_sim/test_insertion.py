"""Compliant insertion: the spiral search finds a hole beside its target, the trace is recorded."""

import numpy as np
import pytest

from robot_sim.executor import assemble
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
