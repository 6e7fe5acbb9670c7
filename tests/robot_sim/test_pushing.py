"""Pushing home: a bushing its housing swallows to the flange is let go early and pushed."""

import numpy as np
import pytest

from robot_sim.executor import assemble
from robot_sim.pushing import MIN_OVERLAP, stage_for
from sketch2pose.cad.library import load_assembly


def test_the_stage_makes_up_what_the_pads_lack():
    assert stage_for(MIN_OVERLAP + 0.001) == 0.0
    assert stage_for(0.0011) == pytest.approx(MIN_OVERLAP - 0.0011)


@pytest.fixture(scope="module")
def bushing_run():
    a = load_assembly("housing_bushing")
    return assemble(list(a.parts), a.assembled, progress=False)


def test_a_bushing_held_by_a_sliver_of_flange_is_pushed_home(bushing_run):
    _, bushing = bushing_run.parts
    # At its target the housing leaves the pads 1.1 mm of the 3 mm flange: grasped 4.9 mm lower.
    assert bushing.pushed_from == pytest.approx(MIN_OVERLAP - 0.0011, abs=5e-4)
    assert bushing.grasp_overlap == pytest.approx(MIN_OVERLAP, abs=1e-4)
    assert bushing.status == "assembled" and bushing.mate == "housing", bushing_run.summary()
    assert bushing.error_pos < 0.0005  # measured 0.06 mm
    ins = bushing.insertion
    assert ins.seated and ins.peak_force < 25.0 and np.all(np.diff(ins.times) > 0)
    assert bushing_run.active_welds == ()


def test_a_part_is_judged_up_to_its_symmetry(bushing_run):
    # The fingertips' push turns the bushing about its own axis (3.1 deg measured): that is no error.
    _, bushing = bushing_run.parts
    assert bushing.error_rot_deg < 0.5


def test_a_push_with_no_path_is_reported_not_raised(monkeypatch):
    import robot_sim.pushing as pushing
    from robot_sim.errors import PlanningError

    def no_path(*args, **kwargs):
        raise PlanningError("bushing", "pre_push", "no IK solution")

    monkeypatch.setattr(pushing, "plan_trajectory", no_path)
    a = load_assembly("housing_bushing")
    r = assemble(list(a.parts), a.assembled, progress=False)
    bushing = r.parts[1]  # judged by where it rests: let go at the true pose it may slide home
    assert not bushing.insertion.seated and bushing.insertion.depth_left > 0.003  # 5 mm less the 1.5 mm overtravel
    assert "no path to push it home (pre_push: no IK solution)" in bushing.insertion.reason
