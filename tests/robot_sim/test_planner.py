"""Grasps, pick-and-place waypoints and the joint trajectories through them."""

import itertools

import numpy as np
import pytest

from robot_sim.arm import metric_part
from robot_sim.errors import PlanningError
from robot_sim.kinematics import ArmKinematics
from robot_sim.layout import rot_z, transform, world_mesh
from robot_sim.planner import (
    PlannerConfig,
    Waypoint,
    pick_waypoints,
    place_waypoints,
    plan_grasp,
    plan_trajectory,
    release_waypoints,
)
from sketch2pose.cad.library import load_assembly


@pytest.fixture(scope="module")
def kin():
    return ArmKinematics()


@pytest.fixture(scope="module")
def leg():
    """A table leg standing at a start pose, its target 0.4 m away turned by 50 deg."""
    part = metric_part(load_assembly("table").part("leg1"))
    T_start = rot_z(0.3)
    T_start[:3, 3] = [0.45, -0.2, 0.027 + 0.0005]
    T_place = rot_z(0.3 + np.radians(50))
    T_place[:3, 3] = [0.5, 0.2, 0.03]
    return part, T_start, T_place


def test_grasp_of_a_leg_is_top_down_across_its_12_mm(leg):
    part, T_start, T_place = leg
    g = plan_grasp(part.mesh, T_start, T_place, name="leg")
    T = T_start @ g.T_part_tcp
    np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)  # tool down
    assert abs(T[2, 1]) < 1e-12  # fingers close horizontally
    # Closed 20 mm inside the leg's width (the finger servos then press with their force limit).
    assert g.width == pytest.approx(0.0, abs=1e-9) and g.open_width == pytest.approx(0.012 + 2 * 0.012)
    assert g.overlap == pytest.approx(0.012)  # the whole pad on the leg
    v = transform(T_start, part.mesh.vertices)
    # Low on the leg (grasp_low): fingertips 2 mm above the table, the pads near the end that mates.
    assert T[2, 3] - 0.006 == pytest.approx(0.002, abs=1e-4)  # the table top is z = 0
    np.testing.assert_allclose(T[:2, 3], v[:, :2].min(0) / 2 + v[:, :2].max(0) / 2, atol=1e-4)


def test_grasp_rises_above_placed_parts_under_the_fingers():
    a = load_assembly("plate_peg")
    plate, peg = (metric_part(p) for p in a.parts)
    T_plate = np.eye(4)
    T_plate[:3, 3] = [0.5, 0.2, 0.012]  # plate top at 17 mm
    T_peg = np.eye(4)
    T_peg[:3, 3] = [0.5, 0.2, 0.011]  # peg from 1 to 21 mm, head on the plate
    T_start = np.eye(4)
    T_start[:3, 3] = [0.4, -0.2, 0.0105]
    free = plan_grasp(peg.mesh, T_start, T_peg, name="peg")
    held = plan_grasp(peg.mesh, T_start, T_peg, [world_mesh(plate.mesh, T_plate)], name="peg")
    assert held.height > free.height
    # Fingertips (6 mm below the tcp) clear the plate's top by the 2 mm clearance.
    tip = (T_peg @ held.T_part_tcp)[2, 3] - 0.006
    assert tip == pytest.approx(0.017 + 0.002, abs=1e-4)
    assert held.overlap > 0 and held.width == pytest.approx(0.0, abs=1e-9)  # on the head: 18 mm - 20 mm squeeze, clipped


def test_waypoints_follow_the_pick_and_place_sequence(leg):
    part, T_start, T_place = leg
    g = plan_grasp(part.mesh, T_start, T_place, name="leg")
    pick = pick_waypoints(g, T_start)
    G = pick[-1].T_world_tcp
    place = place_waypoints(g, G, T_place, [], 0.06, part.mesh)
    names = [w.name for w in pick + place]
    assert names == ["pre_grasp", "grasp", "lift", "carry", "turn", "pre_place", "pre_insert"]
    assert pick[1].event == "grasp"
    P = T_place @ g.T_part_tcp
    up = place[-1].T_world_tcp[2, 3] - P[2, 3]
    np.testing.assert_allclose(place[-1].T_world_tcp[:3, :3], P[:3, :3])
    assert up == pytest.approx(0.003)  # nothing under it: the insertion starts 3 mm above the target
    rel = release_waypoints(g, P)
    assert [w.name for w in rel] == ["release", "retreat"] and rel[0].event == "release"
    for w in place[:3]:  # carried above everything on the table
        assert w.T_world_tcp[2, 3] - g.height >= 0.06 + 0.03 - 1e-9


def test_trajectory_is_continuous_within_speed_limits_and_reaches_the_waypoints(kin, leg):
    part, T_start, T_place = leg
    cfg = PlannerConfig()
    g = plan_grasp(part.mesh, T_start, T_place, name="leg")
    wps = pick_waypoints(g, T_start, cfg)
    wps += place_waypoints(g, wps[-1].T_world_tcp, T_place, [], 0.06, part.mesh, cfg)
    wps += release_waypoints(g, wps[-1].T_world_tcp, cfg)
    traj = plan_trajectory(kin, wps, kin.q_home, part="leg", t_start=1.0, config=cfg)
    segs = traj.segments
    assert segs[0].t0 == 1.0
    for a, b in itertools.pairwise(segs):
        assert b.t0 == pytest.approx(a.t1)
        np.testing.assert_allclose(a.q(np.array(a.t1)), b.q(np.array(b.t0)), atol=1e-9)
    for s in segs:
        ts = np.linspace(s.t0, s.t1, 50)
        assert np.abs(s.qd(ts)).max() <= cfg.qd_limit + 1e-6
        np.testing.assert_allclose(s.qd(np.array([s.t0, s.t1])), 0.0, atol=1e-9)  # moves start and end at rest
        assert all(kin.within_limits(q) for q in s.q(ts))
        if s.name != "pre_grasp":
            np.testing.assert_allclose(kin.fk(s.q(np.array(s.t1)))[:3, 3], s.T_world_tcp[:3, 3], atol=1e-5)
    # Straight descents stay on the vertical line through the grasp.
    grasp = next(s for s in segs if s.name == "grasp")
    xy = np.array([kin.fk(q)[:2, 3] for q in grasp.q(np.linspace(grasp.t0, grasp.t1, 20))])
    assert np.abs(xy - xy[-1]).max() < 1e-4
    q_end, qd, w = traj.sample(traj.duration + 1.0)
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)
    assert w == pytest.approx(g.open_width) and kin.within_limits(q_end)


def test_unreachable_waypoint_is_a_planning_error_naming_part_and_waypoint(kin):
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [1.5, 0.0, 0.1]
    with pytest.raises(PlanningError, match="part 'far', waypoint 'reach'") as info:
        plan_trajectory(kin, [Waypoint("reach", T, 0.05, "transit")], kin.q_home, part="far")
    assert info.value.part == "far" and info.value.waypoint == "reach" and "IK" in info.value.reason
