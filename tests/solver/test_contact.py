import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.geometry.camera import ISO_VIEW_DIR
from sketch2pose.solver.contact import depth_candidates, seats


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


def _tilted(T: np.ndarray, deg: float, shift: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    out = T.copy()
    out[:3, :3] = Rotation.from_rotvec(np.deg2rad(deg) * np.array([0.6, -0.8, 0.0])).as_matrix() @ T[:3, :3]
    out[:3, 3] += shift
    return out


def test_tight_socket_seats_even_when_the_pose_is_slightly_off():
    """A leg 0.5 deg and 0.3 mm off its socket penetrates at every depth (no free seat interval),
    yet the overlap profile's dip still puts it within 0.5 mm of its true depth."""
    asm = load_assembly("tabletop_leg")
    top, leg = asm.parts
    v = np.asarray(ISO_VIEW_DIR, float)
    lateral = np.cross(v, [0.0, 0.0, 1.0])
    T = _tilted(asm.assembled[leg.name], 0.5, 0.3 * lateral / np.linalg.norm(lateral) + 9.0 * v)
    c = depth_candidates(leg, T, [(top, asm.assembled[top.name])], v, reach=leg.size, samples=800)
    found = seats(c, 0.05 * leg.size)
    assert len(found) == 1 and not found[0].clean
    assert abs(found[0].t - (-9.0)) < 0.5
    # A plain contact (the leg resting on the face it touches) is no seat: a wall on one side only.
    assert all(abs(st.t - t) > 0.05 * leg.size for st in found for t in (c.contacts[0], c.contacts[-1]))


def test_resting_on_a_face_is_a_contact_not_a_seat():
    asm = load_assembly("plate_peg")
    plate, peg = asm.parts
    T = asm.assembled[peg.name].copy()
    T[:3, 3] += [0.0, 0.0, 60.0]  # above the plate, clear of its hole
    T[:3, 3] += [0.3 * plate.size, 0.0, 0.0]
    down = np.array([0.0, 0.0, -1.0])
    c = depth_candidates(peg, T, [(plate, asm.assembled[plate.name])], down, reach=2 * peg.size, samples=400)
    assert len(c.contacts) >= 1  # it lands on the plate ...
    assert seats(c, 0.05 * peg.size) == []  # ... but nothing holds it there
