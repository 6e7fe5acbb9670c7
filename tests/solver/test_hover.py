import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.cad.hard import HARD_DIR
from sketch2pose.cad.library import load_assembly, load_assembly_file
from sketch2pose.geometry.camera import ISO_VIEW_DIR
from sketch2pose.problem import load_problem
from sketch2pose.solver.hover import (
    ROUND_RADIUS,
    axis_line,
    axis_starts,
    coaxial_depths,
    crossing_depths,
    hover_seat,
    on_fitting_axis,
    part_axis,
)
from sketch2pose.solver.mates import part_cylinders


def _peg_out_of_its_hole(out: float, depth: float):
    asm = load_assembly("plate_peg")
    plate, peg = asm.parts
    T = asm.assembled[peg.name].copy()
    a = T[:3, :3] @ np.asarray(peg.symmetry.axis, float)
    v = np.asarray(ISO_VIEW_DIR, float)
    T[:3, 3] += out * a + depth * v
    return peg, T, [(plate, asm.assembled[plate.name])], v, a


def test_a_peg_drawn_out_of_its_hole_is_put_at_the_depth_where_its_axis_runs_through_the_hole():
    """Pulled 20 mm out along its axis, clear of its hole, and 7 mm off along the view (which the
    drawing does not show): its depth is found where sliding it back along its axis seats it."""
    peg, T, placed, v, a = _peg_out_of_its_hole(20.0, 7.0)
    h = hover_seat(peg, T, placed, v, a, 2 * peg.size, 0.8 * peg.size, 0.5, 0.5, 800, 0)
    assert h is not None
    assert abs(h.t - (-7.0)) < 0.3 and abs(h.s) > 5.0 and abs(abs(h.axis @ a) - 1.0) < 1e-9


def test_a_hover_along_several_axes_is_the_nearest_seat_along_any():
    """Scanned together, a direction with no seat (square to the peg's axis) does not hide the
    seat along the axis, and the result is the one axis's own."""
    peg, T, placed, v, a = _peg_out_of_its_hole(20.0, 7.0)
    side = np.cross(a, v) / np.linalg.norm(np.cross(a, v))
    alone = hover_seat(peg, T, placed, v, a, 2 * peg.size, 0.8 * peg.size, 0.5, 0.5, 800, 0)
    both = hover_seat(peg, T, placed, v, [side, a], 2 * peg.size, 0.8 * peg.size, 0.5, 0.5, 800, 0)
    assert both is not None and both.t == alone.t and both.s == alone.s and np.allclose(both.axis, a)


def test_a_part_that_seats_nowhere_along_its_axis_has_no_hover():
    peg, T, placed, v, a = _peg_out_of_its_hole(20.0, 7.0)
    T[:3, 3] += 3.0 * peg.size * np.cross(a, v) / np.linalg.norm(np.cross(a, v))  # beside the plate
    assert hover_seat(peg, T, placed, v, a, 2 * peg.size, 0.8 * peg.size, 0.5, 0.5, 800, 0) is None


def _nut_off_its_bolt(out: float, depth: float):
    asm = load_assembly_file(HARD_DIR / "bolted_channel" / "assembly.yaml")
    nut = next(p for p in asm.parts if p.name == "nut1")
    bolts = [(p, asm.assembled[p.name]) for p in asm.parts if p.name.startswith("bolt")]
    T = asm.assembled[nut.name].copy()
    _, a = axis_line(nut, T)
    v = np.asarray(ISO_VIEW_DIR, float)
    T[:3, 3] += out * a + depth * v
    return nut, T, bolts, v, a


def test_a_nut_drawn_off_its_bolt_is_put_on_the_bolts_axis_not_on_its_neighbours():
    """Moved 12 mm out along its axis and 15 mm along the view: one depth puts its axis back on
    its own bolt's; the two other bolts, parallel to it, miss by their spacing."""
    nut, T, bolts, v, _ = _nut_off_its_bolt(12.0, 15.0)
    found = coaxial_depths(nut, T, bolts, v, tolerance=1.0)
    assert [c.partner for c in found] == ["bolt1"]
    assert abs(found[0].t - (-15.0)) < 1e-6 and found[0].miss < 1e-6
    every = coaxial_depths(nut, T, bolts, v, tolerance=1e3)  # every parallel axis, nearest first
    assert len(every) == 3 and every[0].partner == "bolt1" and every[1].miss > 10.0


def test_a_part_turned_off_the_axis_or_beside_it_is_coaxial_with_nothing():
    nut, T, bolts, v, a = _nut_off_its_bolt(12.0, 15.0)
    side = np.cross(a, v) / np.linalg.norm(np.cross(a, v))
    beside = T.copy()
    beside[:3, 3] += 5.0 * side  # off the bolt in the drawing plane: no depth brings it back
    assert coaxial_depths(nut, beside, bolts, v, tolerance=1.0) == []
    turned = T.copy()
    turned[:3, :3] = Rotation.from_rotvec(np.radians(25.0) * side).as_matrix() @ T[:3, :3]
    assert coaxial_depths(nut, turned, bolts, v, tolerance=1e3) == []


def test_a_nut_drawn_tilted_off_its_bolt_has_a_start_on_the_bolts_axis():
    """Tilted 20 deg toward the viewer (what a mostly hidden part's drawing leaves loose): the start
    turns it back onto its bolt's axis and puts its axis point on that axis; the other bolts are
    too far off in the drawing plane to be tried."""
    nut, T, bolts, v, a = _nut_off_its_bolt(12.0, 15.0)
    side = np.cross(a, v) / np.linalg.norm(np.cross(a, v))
    o, _ = axis_line(nut, T)
    R = Rotation.from_rotvec(np.radians(20.0) * side).as_matrix()
    tilted = T.copy()
    tilted[:3, :3] = R @ T[:3, :3]
    tilted[:3, 3] = o - tilted[:3, :3] @ np.asarray(nut.symmetry.origin, float)  # about its axis point
    starts = axis_starts(nut, tilted, bolts, v, 0.1 * nut.size)
    assert [name for name, _ in starts] == ["bolt1"]
    o_s, a_s = axis_line(nut, starts[0][1])
    o_b, a_b = axis_line(*bolts[0])
    assert abs(abs(a_s @ a_b) - 1.0) < 1e-9
    assert np.linalg.norm(np.cross(o_s - o_b, a_b)) < 1e-6  # on the bolt's axis line
    tilted[:3, 3] += 5.0 * side  # seen 5 mm off the bolt: beyond a reach of 3.5 mm
    assert axis_starts(nut, tilted, bolts, v, 0.1 * nut.size) == []


def test_a_part_without_a_symmetry_has_the_axis_of_its_bore():
    """The collar's set screw leaves it no symmetry; its bore still gives it an axis, the shaft's
    it goes on: moved 15 mm along the view, one depth puts it back on that axis."""
    asm = load_assembly_file(HARD_DIR / "gear_housing" / "assembly.yaml")
    collar = next(p for p in asm.parts if p.name == "collar")
    assert collar.symmetry.kind == "none" and part_axis(collar) is not None
    shaft = next(p for p in asm.parts if p.name == "shaft")
    _, a_collar = axis_line(collar, asm.assembled["collar"])
    _, a_shaft = axis_line(shaft, asm.assembled["shaft"])
    assert abs(abs(a_collar @ a_shaft) - 1.0) < 1e-3
    v = np.asarray(ISO_VIEW_DIR, float)
    T = asm.assembled["collar"].copy()
    T[:3, 3] += 15.0 * v
    found = coaxial_depths(collar, T, [(shaft, asm.assembled["shaft"])], v, tolerance=0.5)
    assert [c.partner for c in found] == ["shaft"] and abs(found[0].t + 15.0) < 0.3  # the bore sits 0.26 mm off the shaft


def _freecad_shaft(goal: str, depth: float):
    """The FreeCAD triple's shaft (a tuned pair) at a goal's true pose, moved `depth` along the view,
    with the base it goes into (a bore and two bolt holes that an isometric view draws in line)."""
    folder = Path(__file__).parents[1] / "data" / "freecad_pairs" / "base_shaft_collar" / "problems"
    problem = load_problem(folder / "shaft_exploded_near_224_hidden_stl.json", check_sketches=False)
    v = np.asarray(problem.camera.view_dir, float)
    T = np.array(json.loads((folder / f"{goal}.truth.json").read_text())["poses"]["shaft"])
    T[:3, 3] += depth * v
    return problem.part("shaft"), T, [(problem.part("base"), np.eye(4))], v


def test_a_shaft_in_line_with_a_bore_and_bolt_holes_is_put_on_the_bore_it_fits():
    """Seen isometrically, the base's bore and both bolt holes lie on the shaft's line of sight;
    only the bore's radius mates the shaft's: that axis comes first, whatever the misses."""
    shaft, T, placed, v = _freecad_shaft("shaft_exploded_near", 20.0)
    every = coaxial_depths(shaft, T, placed, v, tolerance=1.5, per_partner=False)
    assert len(every) == 3 and [c.fits for c in every] == [True, False, False]
    (first,) = coaxial_depths(shaft, T, placed, v, tolerance=1.5)
    assert first.fits and abs(first.t - (-20.0)) < 1e-6


def test_a_shaft_tilted_over_its_bore_has_its_axis_through_the_bores():
    """Tilted 11 deg about a point of the bore's axis and lifted along it (the benchmark's tilted
    goal): one depth puts the axes through each other, 20 mm back along the view."""
    shaft, T, placed, v = _freecad_shaft("shaft_tilted", 20.0)
    (c,) = crossing_depths(shaft, T, placed, v)
    assert c.fits and c.partner == "base" and abs(c.t - (-20.0)) < 1e-6
    square = _freecad_shaft("shaft_exploded_near", 20.0)[1]
    assert crossing_depths(shaft, square, placed, v) == []  # parallel axes never cross: coaxial_depths' case


def _freecad_collar(goal: str):
    folder = Path(__file__).parents[1] / "data" / "freecad_pairs" / "base_shaft_collar" / "problems"
    problem = load_problem(folder / "collar_seated_224_hidden_stl.json", check_sketches=False)
    T = np.array(json.loads((folder / f"{goal}.truth.json").read_text())["poses"]["collar"])
    return problem.part("collar"), T, [(problem.part(n), T_q) for n, T_q in problem.known.items()]


def test_a_collar_goes_on_by_its_bore_and_is_free_to_turn_on_the_shaft_it_fits():
    """The FreeCAD collar's outside is fitted 1 mm off its bore (the set-screw boss); its axis is
    the bore's, and its 2-fold symmetry (about the screw) is not its axis. Seated or lifted on the
    shaft it lies on an axis it fits; drawn off that axis (the off_axis goal), on none."""
    collar, T, placed = _freecad_collar("collar_seated")
    o, a = part_axis(collar)
    assert collar.symmetry.kind == "nfold" and abs(a @ np.asarray(collar.symmetry.axis, float)) < 1e-3
    bore = next(c for c in part_cylinders(collar) if c.hole)
    assert np.linalg.norm(o - bore.point) < 1e-9 and abs(bore.radius - 8.0) < 0.1
    for goal, on in (("collar_seated", True), ("collar_lifted", True), ("collar_off_axis", False)):
        _, T, _ = _freecad_collar(goal)
        assert on_fitting_axis(collar, T, placed, 0.02 * collar.size, 5.0) is on, goal


def test_a_square_part_with_bolt_holes_keeps_its_two_fold_axis():
    """The FreeCAD saddle (2-fold, four 2.5 mm bolt holes) is not round about a hole: its axis is
    its symmetry's, not a bolt hole's that an exploded view then lines up with the rail's holes."""
    folder = Path(__file__).parents[1] / "data" / "freecad_pairs" / "rail_saddle" / "problems"
    saddle = load_problem(folder / "seated_224_hidden_stl.json", check_sketches=False).part("saddle")
    assert saddle.symmetry.kind == "nfold" and saddle.symmetry.n == 2
    assert part_cylinders(saddle)[0].radius < ROUND_RADIUS * saddle.size
    o, a = part_axis(saddle)
    assert np.allclose(o, saddle.symmetry.origin) and abs(a @ np.asarray(saddle.symmetry.axis, float)) > 1 - 1e-9
