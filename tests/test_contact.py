import numpy as np

from sketch2pose.camera import ISO_VIEW_DIR
from sketch2pose.contact import depth_candidates
from sketch2pose.library import load_assembly


def test_peg_seats_in_its_hole_and_rests_on_the_plate():
    asm = load_assembly("plate_peg")
    plate, peg = asm.parts
    T = asm.assembled[peg.name].copy()
    T[:3, 3] += 7.0 * ISO_VIEW_DIR  # off its seat along the view
    c = depth_candidates(peg, T, [(plate, asm.assembled[plate.name])], ISO_VIEW_DIR, reach=peg.size, samples=400)
    seats = [(a, b) for a, b in c.feasible if b - a < 0.05 * peg.size and a > -c.reach and b < c.reach]
    assert len(seats) == 1 and seats[0][0] - 0.3 <= -7.0 <= seats[0][1] + 0.3
    # In front of and behind the plate the peg is free: two open-ended intervals.
    assert c.feasible[0][0] == -c.reach and c.feasible[-1][1] == c.reach


def test_far_apart_parts_have_no_contact():
    asm = load_assembly("plate_peg")
    plate, peg = asm.parts
    T = asm.assembled[peg.name].copy()
    T[:3, 3] += [500.0, 0, 0]
    c = depth_candidates(peg, T, [(plate, asm.assembled[plate.name])], ISO_VIEW_DIR, reach=peg.size, samples=200)
    assert len(c.contacts) == 0 and np.allclose(c.feasible, [[-c.reach, c.reach]])
