import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.geometry.camera import ISO_VIEW_DIR
from sketch2pose.solver.hover import hover_seat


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


def test_a_part_that_seats_nowhere_along_its_axis_has_no_hover():
    peg, T, placed, v, a = _peg_out_of_its_hole(20.0, 7.0)
    T[:3, 3] += 3.0 * peg.size * np.cross(a, v) / np.linalg.norm(np.cross(a, v))  # beside the plate
    assert hover_seat(peg, T, placed, v, a, 2 * peg.size, 0.8 * peg.size, 0.5, 0.5, 800, 0) is None
