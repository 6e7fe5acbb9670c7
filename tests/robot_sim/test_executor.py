"""Assembly by physics: parts gripped by friction, inserted under force control, judged by where they rest."""

import json

import numpy as np
import pytest
import trimesh

from robot_sim.errors import GraspError, RobotError
from robot_sim.executor import ExecutorConfig, assemble
from robot_sim.planner import plan_grasp
from robot_sim.trials import TrialSettings, disturbed_targets, run_trials
from sketch2pose.cad.library import load_assembly
from sketch2pose.cad.parts import make_part


@pytest.fixture(scope="module")
def plate_peg():
    return load_assembly("plate_peg")


@pytest.fixture(scope="module")
def plate_peg_run(plate_peg):
    return assemble(list(plate_peg.parts), plate_peg.assembled, progress=False)


def test_the_peg_is_inserted_by_force_control_and_rests_in_its_hole(plate_peg_run):
    r = plate_peg_run
    assert r.success, r.summary()
    plate, peg = r.parts
    assert plate.status == "fixtured" and peg.status == "assembled" and peg.mate == "plate"
    assert peg.error_pos < 0.0005 and peg.error_rot_deg < 0.5  # measured 0.09 mm, 0.19 deg
    ins = peg.insertion
    assert ins.seated and 3.0 < ins.peak_force < 25.0 and 0.5 < ins.duration < 6.0  # measured 6.9 N, 3.1 s
    assert len(ins.times) == len(ins.forces) == len(ins.depths) and abs(ins.depths[-1]) < 0.001
    assert r.contacts == () and r.active_welds == ()
    assert peg.slip < 0.001  # the grasp held through the carry (measured 0.16 mm)
    d = r.to_dict()
    json.dumps(d)
    assert d["success_rate"] == 1.0 and d["parts"][1]["insertion"]["peak_force_n"] == pytest.approx(ins.peak_force)
    assert "assembled" in r.summary() and "real-time factor" in r.summary()


def test_a_target_3_mm_off_jams_and_is_reported_infeasible(plate_peg):
    targets = dict(plate_peg.assembled)
    T = targets["peg"].copy()
    T[0, 3] += 3.0  # mm
    targets["peg"] = T
    r = assemble(list(plate_peg.parts), targets, progress=False)
    peg = r.parts[1]
    assert not r.success and peg.status == "infeasible"
    assert "jammed" in peg.failure_reason and "overlaps plate" in peg.failure_reason
    assert peg.penetration > 0.002 and not peg.insertion.seated
    assert r.active_welds == ()


def test_a_shaft_through_the_flanges_wall_is_infeasible():
    a = load_assembly("flange_shaft")
    targets = dict(a.assembled)
    T = targets["shaft"].copy()
    T[0, 3] += 12.0  # mm: into the flange's hub wall, a solve that read the wrong circle
    targets["shaft"] = T
    r = assemble(list(a.parts), targets, progress=False)
    shaft = r.parts[1]
    assert shaft.status == "infeasible" and shaft.penetration > 0.003
    assert "overlaps flange" in shaft.failure_reason


def test_only_declared_fastenings_stay_welded(plate_peg):
    r = assemble(list(plate_peg.parts), plate_peg.assembled, fastened=["peg"], progress=False)
    assert r.success and r.active_welds == ("fasten_peg",)
    with pytest.raises(RobotError, match="fastened"):
        assemble(list(plate_peg.parts), plate_peg.assembled, fastened=["plate"], progress=False)


def test_noisy_trials_of_the_peg_succeed_and_resume(plate_peg, tmp_path):
    s = TrialSettings(3, 0.3, 0.5, seed=0)
    path = tmp_path / "trials.json"
    r = run_trials(plate_peg, s, path)
    assert r["trials"] == 3 and r["success_rate"] == 1.0 and r["active_welds"] == [[], [], []]
    targets, noise = disturbed_targets(plate_peg, s, 0)
    assert 0 < np.linalg.norm(targets["peg"][:3, 3] - plate_peg.assembled["peg"][:3, 3]) < 2.0  # mm
    assert noise[0] == pytest.approx(0.3e-3 / np.sqrt(3))
    seen = []
    again = run_trials(plate_peg, s, path, on_trial=lambda k, row: seen.append(k))
    assert seen == [] and again["trials"] == 3  # resumed: nothing left to run
    with pytest.raises(RobotError, match="trials"):
        TrialSettings(0)


@pytest.mark.slow
def test_a_leg_goes_into_its_socket_in_20_noisy_trials():
    a = load_assembly("tabletop_leg")
    r = run_trials(a, TrialSettings(20, 0.3, 0.5, seed=1), None)
    assert r["success_rate"] >= 0.95, r["parts"]


def test_a_leg_goes_into_its_socket_in_noisy_trials():
    a = load_assembly("tabletop_leg")
    r = run_trials(a, TrialSettings(2, 0.3, 0.5, seed=1), None)
    assert r["success_rate"] == 1.0, r["parts"]


@pytest.mark.slow
def test_the_table_is_assembled_by_physics():
    a = load_assembly("table")
    r = assemble(list(a.parts), a.assembled, progress=False)
    assert r.success, r.summary()
    assert r.flipped and r.active_welds == ()
    for p in r.parts[1:]:
        assert p.status == "assembled" and p.mate == "top" and p.error_pos < 0.0005 and p.contacts == ()


def test_video_is_written(plate_peg, tmp_path):
    peg = plate_peg.part("peg")
    cfg = ExecutorConfig(video_size=(160, 120), fps=10, return_home=False)
    r = assemble([plate_peg.part("plate"), peg], plate_peg.assembled, video_path=tmp_path / "v.mp4", progress=False, config=cfg)
    assert r.video_path.is_file() and r.video_path.stat().st_size > 1000
    assert abs(r.frames - r.sim_time * 10) <= 2
    import imageio.v2 as imageio

    frame = imageio.get_reader(str(r.video_path)).get_data(0)
    assert frame.shape == (120, 160, 3)


def test_bad_inputs_raise(plate_peg):
    with pytest.raises(RobotError, match="no target pose"):
        assemble(list(plate_peg.parts), {"plate": np.eye(4)}, progress=False)
    with pytest.raises(RobotError, match="unique"):
        assemble([plate_peg.part("peg")] * 2, plate_peg.assembled, progress=False)
    with pytest.raises(RobotError, match="judge"):
        assemble(list(plate_peg.parts), plate_peg.assembled, T_check={"plate": np.eye(4)}, progress=False)
    with pytest.raises(RobotError, match="camera"):
        assemble(list(plate_peg.parts), plate_peg.assembled, video_path="/tmp/x.mp4", config=ExecutorConfig(camera="nope"))


def test_a_part_wider_than_the_gripper_is_reported_not_raised(plate_peg):
    disc = trimesh.creation.cylinder(radius=45.0, height=10.0, sections=48)
    slab = make_part("slab", disc, "mm")  # 90 mm across in every direction; the gripper takes 76 mm
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, 40.0]
    r = assemble([plate_peg.part("plate"), slab], {"plate": plate_peg.assembled["plate"], "slab": T}, progress=False)
    p = r.parts[1]
    assert not p.placed and p.status == "not attempted" and p.failure_waypoint == "grasp" and "wide" in p.failure_reason
    T = np.eye(4)
    T[:3, 3] = [0.4, -0.2, 0.005]
    with pytest.raises(GraspError, match="90.0 mm wide"):
        plan_grasp(slab.mesh.copy().apply_scale(1e-3), T, T, name="slab")


@pytest.mark.slow
def test_the_gearbox_shaft_and_gear_go_in_sideways():
    a = load_assembly("gearbox")  # the housing along z; the shaft and gear along y, after it
    r = assemble(list(a.parts), a.assembled, progress=False)
    by = {p.name: p for p in r.parts}
    assert [by[n].status for n in ("housing", "shaft", "gear")] == ["assembled"] * 3
    assert by["shaft"].insertion.seated and by["gear"].insertion.seated
    assert r.success_rate == 1.0 and r.active_welds == ()
