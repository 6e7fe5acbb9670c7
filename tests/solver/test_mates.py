from dataclasses import replace

import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.manual import write_manual
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.symmetry import Symmetry
from sketch2pose.problem import load_problem
from sketch2pose.solver.mates import free_cylinders, mate_poses, mate_starts, part_cylinders, radii_match, spins
from sketch2pose.solver.scoring import Scorer


def _plate_peg():
    asm = load_assembly("plate_peg")
    plate, peg = asm.parts
    return asm, plate, peg


def _boss(peg, T):
    return max((c for c in part_cylinders(peg) if not c.hole), key=lambda c: c.length).moved(T)


def test_radii_mate_within_the_tolerance_and_spins_follow_the_symmetry():
    assert radii_match(5.85, 5.18) and radii_match(6.1, 5.99) and not radii_match(4.5, 6.5)
    axis = np.array([0.0, 0.0, 1.0])
    _, _, peg = _plate_peg()
    round_ = replace(peg, symmetry=Symmetry.from_dict({"kind": "continuous", "axis": [0, 0, 1], "origin": [0, 0, 0]}))
    hexagon = replace(peg, symmetry=Symmetry.from_dict({"kind": "nfold", "n": 6, "axis": [0, 0, 1], "origin": [0, 0, 0]}))
    plain = replace(peg, symmetry=Symmetry.from_dict({"kind": "none"}))
    assert len(spins(round_, axis)) == 1 and len(spins(hexagon, axis)) == 2 and len(spins(plain, axis)) == 12
    assert len(spins(round_, np.array([1.0, 0.0, 0.0]))) == 12  # round about another axis: every turn


def test_the_peg_mates_with_the_plates_hole_both_ways_round():
    asm, plate, peg = _plate_peg()
    placed = [(plate, asm.assembled[plate.name])]
    hole = next(c for _, c in free_cylinders(placed) if c.hole)
    on_hole = [m for m in mate_poses(peg, placed, 10.0) if m.partner == plate.name]
    boss_axes = [_boss(peg, m.T) for m in on_hole]
    coaxial = [b for b in boss_axes if b.coaxial(hole, 1e-6) and np.linalg.norm(b.point - hole.point) < 1e-6]
    assert {round(float(b.axis @ hole.axis)) for b in coaxial} == {1, -1}


def test_a_hole_a_placed_part_fills_is_not_free():
    """The peg in the plate's hole fills it; the peg's own shaft, longer than the plate is thick,
    stays free (a collar could go on it)."""
    asm, plate, peg = _plate_peg()
    alone = free_cylinders([(plate, asm.assembled[plate.name])])
    both = free_cylinders([(plate, asm.assembled[plate.name]), (peg, asm.assembled[peg.name])])
    hole = next(c for _, c in alone if c.hole and radii_match(c.radius, _boss(peg, np.eye(4)).radius))
    assert not any(name == plate.name and c.coaxial(hole, 1e-6) and c.hole for name, c in both)
    assert any(name == peg.name and not c.hole and radii_match(c.radius, hole.radius) for name, c in both)


def test_the_best_mate_start_is_the_peg_over_its_hole(tmp_path):
    """The peg drawn 15 mm out of its hole along its axis (an exploded view): the best mate start
    puts it on the hole's axis, within a pixel of where it is drawn."""
    asm, plate, peg = _plate_peg()
    T_true = asm.assembled[peg.name].copy()
    axis = _boss(peg, T_true).axis
    T_true[:3, 3] += 15.0 * axis
    drawn = replace(asm, assembled={**asm.assembled, peg.name: T_true})
    cam = asm.camera(160)
    problem = load_problem(write_manual(drawn, tmp_path, cam)["problem"])
    sketch = problem.load_sketch(len(problem.steps) - 1)
    scene = Scene(list(problem.parts), problem.camera, problem.units)
    scene.set_poses({plate.name: asm.assembled[plate.name]})
    scorer = Scorer(scene, [plate.name], peg.name, sketch.lines, sketch.raw)
    placed = [(problem.part(plate.name), asm.assembled[plate.name])]
    starts = mate_starts(scorer, scorer.shift_search, problem.part(peg.name), problem.camera, placed, 25.0, 2)
    assert len(starts) == 2 and starts[0][0] <= starts[1][0]
    T = starts[0][1]
    boss = _boss(peg, T)
    assert abs(abs(boss.axis @ axis) - 1.0) < 1e-9
    c_true, c = T_true[:3, :3] @ peg.centre + T_true[:3, 3], T[:3, :3] @ peg.centre + T[:3, 3]
    assert np.linalg.norm(c - c_true) < cam.units_per_px
