"""Pick and place in MuJoCo physics: placement errors, contacts, failures, video."""

import json

import numpy as np
import pytest
import trimesh

from robot_sim.errors import GraspError, RobotError
from robot_sim.executor import ExecutorConfig, assemble
from robot_sim.planner import plan_grasp
from sketch2pose.cad.library import load_assembly
from sketch2pose.cad.parts import make_part


@pytest.fixture(scope="module")
def plate_peg():
    return load_assembly("plate_peg")


def test_one_part_is_placed_within_tolerance(plate_peg):
    peg = plate_peg.part("peg")
    r = assemble([peg], {"peg": plate_peg.assembled["peg"]}, progress=False)
    (p,) = r.parts
    assert r.success and p.placed and p.within_tolerance
    assert p.error_pos < 0.0003 and p.error_pos_units == pytest.approx(p.error_pos * 1e3)
    assert p.error_rot_deg < 0.5  # measured 0.06 mm, 0.15 deg
    assert p.contacts == () and p.grasp_overlap > 0
    np.testing.assert_allclose(p.T_assembly_part[:3, 3], plate_peg.assembled["peg"][:3, 3], atol=2.0)  # mm
    assert r.video_path is None and r.frames == 0


def test_plate_and_peg_assembled_in_order_without_arm_contacts(plate_peg):
    r = assemble(list(plate_peg.parts), plate_peg.assembled, progress=False)
    assert r.success, r.summary()
    assert [p.name for p in r.parts] == ["plate", "peg"]
    assert not r.flipped and r.contacts == ()
    for p in r.parts:
        assert p.error_pos < 0.0003 and p.error_rot_deg < 0.5 and p.sim_time > 1.0
    json.dumps(r.to_dict())  # the report is JSON-ready
    assert "plate" in r.summary()


def test_unreachable_part_is_reported_and_earlier_parts_stay_placed(plate_peg):
    targets = dict(plate_peg.assembled)
    far = np.eye(4)
    far[:3, 3] = [1200.0, 0.0, 4.0]  # 1.2 m beyond the plate: out of the arm's reach
    targets["peg"] = far
    r = assemble(list(plate_peg.parts), targets, progress=False)
    plate, peg = r.parts
    assert plate.placed and plate.within_tolerance
    assert not peg.placed and not r.success
    assert peg.failure_waypoint in ("carry", "turn", "pre_place", "place") and "IK" in peg.failure_reason


def test_video_is_written(plate_peg, tmp_path):
    peg = plate_peg.part("peg")
    cfg = ExecutorConfig(video_size=(160, 120), fps=10, return_home=False)
    r = assemble([peg], {"peg": plate_peg.assembled["peg"]}, video_path=tmp_path / "v.mp4", progress=False, config=cfg)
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
    with pytest.raises(RobotError, match="camera"):
        assemble([plate_peg.part("peg")], plate_peg.assembled, video_path="/tmp/x.mp4", config=ExecutorConfig(camera="nope"))


def test_a_part_wider_than_the_gripper_is_reported_not_raised():
    disc = trimesh.creation.cylinder(radius=45.0, height=10.0, sections=48)
    slab = make_part("slab", disc, "mm")  # 90 mm across in every direction; the gripper takes 76 mm
    r = assemble([slab], {"slab": np.eye(4)}, progress=False)
    (p,) = r.parts
    assert not p.placed and p.failure_waypoint == "grasp" and "wide" in p.failure_reason
    T = np.eye(4)
    T[:3, 3] = [0.4, -0.2, 0.005]
    with pytest.raises(GraspError, match="90.0 mm wide"):
        plan_grasp(slab.mesh.copy().apply_scale(1e-3), T, T, name="slab")


@pytest.mark.slow
def test_table_is_assembled_within_2_mm_and_2_deg():
    a = load_assembly("table")
    r = assemble(list(a.parts), a.assembled, progress=False)
    assert r.success, r.summary()
    assert r.flipped
    for p in r.parts:
        assert p.error_pos < 0.0003 and p.error_rot_deg < 0.5 and p.contacts == ()


def test_gearbox_shaft_is_held_by_the_weld_without_touching_the_housing():
    # The shaft sits in the housing's bore; closing the pads on it would hit the housing's convex
    # hull, so the pads stay above it and the weld holds it (grasp_overlap < 0).
    a = load_assembly("gearbox")
    r = assemble(list(a.parts), a.assembled, progress=False)
    assert r.success and r.contacts == (), r.summary()
    shaft = next(p for p in r.parts if p.name == "shaft")
    assert shaft.grasp_overlap < 0


def test_parts_in_metres_give_the_same_placement(plate_peg):
    peg = plate_peg.part("peg").in_units("m")
    T = plate_peg.assembled["peg"].copy()
    T[:3, 3] *= 1e-3
    r = assemble([peg], {"peg": T}, progress=False)
    (p,) = r.parts
    assert p.within_tolerance and p.units == "m" and p.error_pos_units == p.error_pos
    np.testing.assert_allclose(p.T_assembly_part[:3, 3], T[:3, 3], atol=2e-3)
