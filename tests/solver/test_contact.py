import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.geometry.camera import ISO_VIEW_DIR
from sketch2pose.solver.contact import depth_candidates, seats, touching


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


def _found_and_placed(name: str, offset: float, clearance: float):
    """The moved part of `name` `offset` along the view from its assembled pose: its depth found
    with `clearance` (the clean seat nearest the truth), then placed by `touching`."""
    asm = load_assembly(name)
    base, moved = asm.parts
    v = np.asarray(ISO_VIEW_DIR, float)
    T = asm.assembled[moved.name].copy()
    T[:3, 3] += offset * v
    placed = [(base, asm.assembled[base.name])]
    loose = depth_candidates(moved, T, placed, v, reach=moved.size, samples=800, clearance=clearance)
    exact = depth_candidates(moved, T, placed, v, reach=moved.size, samples=800, clearance=0.0)
    clean = [st.t for st in seats(loose, 0.05 * moved.size) if st.clean]
    t = min(clean, key=lambda x: abs(x + offset))
    return t, touching(loose, exact, t, 0.05 * moved.size)


def test_a_shoulder_seat_is_placed_where_its_face_touches():
    """A leg's tenon has play in its socket, its shoulder sits on the top's face: found with a
    clearance, the seat's middle is a fraction of a millimetre off; placed, the leg touches."""
    t, (t_fit, how) = _found_and_placed("tabletop_leg", 9.0, 1.5)
    assert "most surface" in how
    assert abs(t_fit - (-9.0)) < 0.02 < abs(t - (-9.0))


def test_a_pin_with_play_between_alike_faces_is_centred():
    """A bolt in a bore with play along the view, both walls alike: the middle of the play, as
    the assembly has it."""
    _, (t_fit, how) = _found_and_placed("nut_bolt", 5.0, 1.5)
    assert "middle" in how and abs(t_fit - (-5.0)) < 0.02


def test_touching_keeps_the_depth_when_the_pose_penetrates_everywhere_there():
    """A leg tilted off its socket fits nowhere there without the clearance: the depth stays."""
    asm = load_assembly("tabletop_leg")
    top, leg = asm.parts
    v = np.asarray(ISO_VIEW_DIR, float)
    T = _tilted(asm.assembled[leg.name], 0.5, 0.0 * v)
    placed = [(top, asm.assembled[top.name])]
    exact = depth_candidates(leg, T, placed, v, reach=leg.size, samples=800)
    loose = depth_candidates(leg, T, placed, v, reach=leg.size, samples=800, clearance=3.0)
    in_socket = [(a, b) for a, b in exact.feasible if a <= 0.0 <= b]
    assert in_socket == []
    t = float(np.mean(next(iv for iv in loose.feasible if iv[0] <= 0.5 and iv[1] >= -0.5)))
    assert touching(loose, exact, t, 0.05 * leg.size) == (t, "")


def _brute_force_intervals(origins: np.ndarray, v: np.ndarray, triangles: np.ndarray) -> list[tuple[float, float]]:
    """Every ray against every triangle in float64 (Moller-Trumbore), crossings paired in order."""
    e1, e2 = triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]
    p = np.cross(v, e2)
    det = np.einsum("ij,ij->i", e1, p)
    out = []
    for o in origins:
        s = o - triangles[:, 0]
        u = np.einsum("ij,ij->i", s, p) / det
        q = np.cross(s, e1)
        w = q @ v / det
        t = np.einsum("ij,ij->i", e2, q) / det
        hit = (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0)
        hits = np.unique(np.round(t[hit], 9))
        out += [(float(a), float(b)) for a, b in zip(hits[0::2], hits[1::2]) if b > a + 1e-9]
    return out


def test_ray_crossings_match_a_float64_brute_force():
    """The fast ray path (Embree through embreex, float32 traversal) finds every crossing along
    each ray, and the inside intervals agree with all rays against all triangles in float64."""
    import trimesh

    from sketch2pose.solver.contact import _inside_intervals

    # A ring (2 or 4 crossings along a ray), far off the origin, and a sphere.
    ring = trimesh.creation.annulus(r_min=3.0, r_max=5.0, height=2.0, sections=24)
    ring.apply_translation([100.0, -40.0, 7.0])
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=4.0)
    rng = np.random.default_rng(1)
    v = np.array([0.8, -0.5, 0.2])
    v /= np.linalg.norm(v)
    for mesh in (ring, sphere):
        assert type(mesh.ray).__module__ == "trimesh.ray.ray_pyembree"  # embreex is a dependency
        reach = mesh.scale
        p = mesh.bounds[0] + rng.random((400, 3)) * (mesh.bounds[1] - mesh.bounds[0])
        got = _inside_intervals(p - reach * v, v, mesh, reach)
        want = _brute_force_intervals(p - reach * v, v, np.asarray(mesh.triangles, float))
        assert len(got) == len(want) > 100
        np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=0, atol=1e-9 * mesh.scale)
        # trimesh's numpy ray-triangle test (its fallback without embreex) agrees as well.
        fallback = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        fallback.ray = trimesh.ray.ray_triangle.RayMeshIntersector(fallback)
        np.testing.assert_allclose(np.asarray(_inside_intervals(p - reach * v, v, fallback, reach)), np.asarray(want), atol=1e-9)


def test_a_long_play_is_no_fit_to_centre_in():
    """A nut around a bolt slides 38 mm along the view between faces that touch alike: that is
    no fit's play, and the depth stays at the end the contact was found at."""
    from sketch2pose.solver.contact import DepthCandidates

    def cands(feasible, support):
        return DepthCandidates(np.zeros(0), np.asarray(feasible, float), 100.0, np.zeros(0), np.zeros(0), 1, np.asarray(support))

    loose, exact = cands([[-10.0, 30.0]], [[0, 0]]), cands([[-9.0, 29.0]], [[20, 24]])
    assert touching(loose, exact, -10.0, 1.2) == (-9.0, "where the most surface touches (20 samples)")
    near = cands([[-9.0, -8.0]], [[20, 24]])  # a play of 1 mm: centred
    assert touching(cands([[-10.0, -7.0]], [[0, 0]]), near, -10.0, 1.2)[0] == -8.5
