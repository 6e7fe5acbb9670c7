"""Which way each part goes in: from above, or sideways after a descent beside its target."""

import numpy as np
import pytest

from robot_sim.grasp import plan_grasp
from robot_sim.layout import choose_assembly_frame, rot_z, transform, world_mesh
from robot_sim.planner import place_waypoints
from robot_sim.ways_in import DOWN, WayIn, sideways_way, ways_in
from tests.robot_sim.test_arm import _metric


def _world(name):
    parts, T_ap = _metric(name)
    f = choose_assembly_frame([p.mesh for p in parts], [T_ap[p.name] for p in parts])
    T_wt = {n: f.T_world_assembly @ T for n, T in T_ap.items()}
    return parts, T_wt, [world_mesh(p.mesh, T_wt[p.name]) for p in parts]


@pytest.fixture(scope="module")
def gearbox():
    return _world("gearbox")


def test_the_gearbox_shaft_slides_in_along_y_and_its_gear_onto_its_end(gearbox):
    _, _, world = gearbox
    housing, shaft, gear = ways_in(world)
    assert housing == WayIn() and not housing.sideways
    # The shaft's leading end (y = +30 mm) must clear the housing's far face (y = -12 mm)
    # before it goes down: 42 mm, found in 4 mm steps, plus the 3 mm margin.
    assert shaft.direction == (0.0, 1.0, 0.0) and shaft.backoff == pytest.approx(0.047)
    assert gear.direction == (0.0, -1.0, 0.0) and gear.backoff == pytest.approx(0.015)  # off the shaft's end
    assert shaft.blocked > 0.02 and gear.blocked > 0.02  # straight down they pass through housing and shaft


def test_a_part_that_goes_in_from_above_needs_no_side():
    _, _, world = _world("table")
    assert all(w.direction == DOWN and w.backoff == 0.0 for w in ways_in(world))


def test_no_sideways_stroke_through_a_wall(gearbox):
    _, _, world = gearbox
    base, housing, shaft, _ = world
    # Along x the shaft would cut through the housing's boss.
    assert sideways_way(shaft, [base, housing], (1.0, 0.0, 0.0)) is None
    assert sideways_way(shaft, [base, housing], (0.0, -1.0, 0.0)) is None  # its collar leads: stopped at the face


def test_a_boxed_in_part_has_no_way_in():
    import trimesh

    box = trimesh.creation.box((0.1, 0.1, 0.1))
    hole = trimesh.creation.box((0.02, 0.02, 0.02))
    (way,) = ways_in([box, hole])
    assert not way.possible and way.blocked > 0.03


def test_the_shaft_is_held_behind_its_collar_clear_of_the_housing(gearbox):
    parts, T_wt, world = gearbox
    shaft = parts[2]
    way = ways_in(world)[1]
    T_start = rot_z(0.6) @ T_wt["shaft"]
    T_start[:3, 3] = [0.4, -0.2, T_wt["shaft"][2, 3] - world[2].bounds[0, 2] + 0.0005]
    g = plan_grasp(shaft.mesh, T_start, T_wt["shaft"], world[:2], search=True, stroke=way.axis * way.backoff)
    T_tcp = T_wt["shaft"] @ g.T_part_tcp
    assert abs(T_tcp[:3, 1] @ [1.0, 0.0, 0.0]) > 0.99  # closing across the shaft
    assert g.overlap == pytest.approx(0.012)  # the whole pad on it
    # The fingers (22 mm wide along the shaft) end 2 mm or more short of the housing's face.
    y_face = world[1].bounds[0, 1]
    assert T_tcp[1, 3] + 0.011 <= y_face - 0.002 + 1e-9
    # Without the search, the grasp across the shaft's middle would sit over the housing, raised
    # until the pads barely reach the shaft.
    middle = plan_grasp(shaft.mesh, T_start, T_wt["shaft"], world[:2])
    assert middle.overlap < 0.004


def test_a_sideways_place_stops_beside_the_target_at_its_height(gearbox):
    parts, T_wt, world = gearbox
    shaft = parts[2]
    way = ways_in(world)[1]
    T_start = T_wt["shaft"].copy()
    T_start[:3, 3] = [0.4, -0.2, T_wt["shaft"][2, 3] - world[2].bounds[0, 2] + 0.0005]
    g = plan_grasp(shaft.mesh, T_start, T_wt["shaft"], world[:2], search=True, stroke=way.axis * way.backoff)
    wps = place_waypoints(g, T_start @ g.T_part_tcp, T_wt["shaft"], world[:2], 0.06, shaft.mesh, way=way)
    assert wps[-1].name == "pre_insert"
    goal = T_wt["shaft"] @ g.T_part_tcp
    np.testing.assert_allclose(wps[-1].T_world_tcp[:3, 3], goal[:3, 3] - way.axis * way.backoff, atol=1e-12)
    # The last descent runs beside the housing, not over it, onto the base's clearance.
    V = transform(wps[-2].T_world_tcp @ np.linalg.inv(g.T_part_tcp), shaft.mesh.vertices)
    assert V[:, 1].max() < world[1].bounds[0, 1] and V[:, 2].min() > world[0].bounds[1, 2] + 0.03
