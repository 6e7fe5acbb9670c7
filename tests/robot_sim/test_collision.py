"""Collision pieces that keep bores open: a peg 0.2 mm under the bore passes, 0.2 mm over jams."""

import mujoco
import numpy as np
import pytest
import trimesh

from robot_sim.collision import Collision, collision_geometry, concavity, decompose
from robot_sim.model import CellPart, add_collision
from sketch2pose.cad.shapes import box, cylinder, difference, to_trimesh

R = 0.005  # bore radius [m]


def _plate(blind: bool = False) -> trimesh.Trimesh:
    """A 10 mm plate with a bore of radius R through it, or (blind) 6 mm into its top."""
    hole = cylinder(R, 0.007, (0, 0, 0.004)) if blind else cylinder(R, 0.012, (0, 0, -0.001))
    return to_trimesh(difference(box((0.04, 0.04, 0.01), (0, 0, 0.005)), hole))


def _push(peg_radius: float, plate: trimesh.Trimesh, seconds: float = 1.0) -> tuple[float, float]:
    """A peg on a vertical slide (free sideways, damped) pushed down at 10 mm/s by a servo
    limited to 10 N into the plate's bore: (its tip's height [m], deepest contact penetration [m])."""
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.001
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10
    body = spec.worldbody.add_body(name="plate")
    part = CellPart("plate", plate, "m", 1.0, 0.01, decompose(plate))
    add_collision(spec, body, part)
    peg = spec.worldbody.add_body(name="peg", pos=[0, 0, 0.012])
    peg.add_joint(name="z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    for ax in ("x", "y"):
        peg.add_joint(name=ax, type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0 * (ax == "x"), 1.0 * (ax == "y"), 0], damping=5)
    mesh = to_trimesh(cylinder(peg_radius, 0.03, (0, 0, 0)))
    spec.add_mesh(name="peg", uservert=np.asarray(mesh.vertices).ravel().tolist())
    peg.add_geom(
        type=mujoco.mjtGeom.mjGEOM_MESH, meshname="peg", density=1200, solref=[0.002, 1], solimp=[0.998, 0.999, 0.001, 0.5, 2]
    )
    act = spec.add_actuator(name="z", target="z", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=2000, kv=50)
    act.forcelimited, act.forcerange = True, [-10, 10]
    m = spec.compile()
    d = mujoco.MjData(m)
    for _ in range(round(seconds / m.opt.timestep)):
        d.ctrl[0] = -0.01 * d.time
        mujoco.mj_step(m, d)
    pen = max([-d.contact[i].dist for i in range(d.ncon)] or [0.0])
    return float(d.qpos[0] + 0.012), pen


def test_the_bore_is_found_and_rebuilt_as_a_ring_at_its_radius():
    c = decompose(_plate())
    assert len(c.rings) == 1 and c.bores[0][0] == pytest.approx(R, rel=1e-3)
    ring = c.rings[0]
    # No point of any ring box lies nearer the axis than R: the box's inner face is tangent there.
    inner = np.linalg.norm(ring.centres[:, :2], axis=1) - ring.half[0]
    np.testing.assert_allclose(inner, R, atol=1e-9)
    for h in c.hulls:  # and no hull reaches into the bore
        assert np.linalg.norm(h[:, :2], axis=1).min() > R - 1e-6


def test_a_peg_0_2_mm_under_the_bore_passes_and_0_2_mm_over_jams():
    plate = _plate()
    tip, _ = _push(R - 0.0001, plate)
    assert tip < -0.001  # through the 10 mm plate and out below
    tip, pen = _push(R + 0.0001, plate)
    assert tip > 0.009  # stopped at the bore's mouth (the plate's top face is at 10 mm)
    assert pen < 0.0005


def test_a_peg_rests_on_a_blind_bores_floor_with_micrometres_of_penetration():
    tip, pen = _push(R - 0.0001, _plate(blind=True), seconds=1.2)
    assert abs(tip - 0.004) < 5e-5  # the floor is 4 mm up
    assert pen < 2e-5  # measured 5.8 um under the 10 N push (README: robot_sim)


def test_a_stepped_shaft_is_cut_at_its_shoulder_not_hulled_over_it():
    from sketch2pose.cad.library import load_assembly

    leg = load_assembly("table").part("leg1").mesh.copy()
    leg.apply_scale(1e-3)
    assert concavity(leg) > 5e-4  # its hull would fill the shoulder
    c = decompose(leg)
    assert len(c.hulls) == 2 and not c.rings
    radii = sorted(float(np.linalg.norm(h[:, :2] - leg.bounds.mean(0)[:2], axis=1).max()) for h in c.hulls)
    assert radii == pytest.approx([0.0048, 0.006], abs=5e-5)  # the tenon and the body


def test_decompositions_are_cached_by_digest(tmp_path, monkeypatch):
    monkeypatch.setenv("SKETCH2POSE_CACHE", str(tmp_path))
    plate = _plate()
    a = collision_geometry(plate)
    files = list((tmp_path / "collision").glob("*.npz"))
    assert len(files) == 1
    b = collision_geometry(plate)
    assert isinstance(b, Collision) and len(b.hulls) == len(a.hulls) and len(b.rings) == 1
    for x, y in zip(a.hulls, b.hulls):
        np.testing.assert_array_equal(x, y)
    files[0].write_bytes(b"damaged")
    assert len(collision_geometry(plate).hulls) == len(a.hulls)  # made again


def _outside(part_name: str, assembly: str = "peg_board", samples: int = 1500) -> float:
    """How far the part's collision pieces reach outside its mesh away from its bores (where a
    ring's sectors may fill the bore's arcs) [m], at seeded points of every piece's hull."""
    from robot_sim.collision import WALL_FRACTION, WALL_MIN, _bores
    from robot_sim.model import metric_part
    from sketch2pose.cad.hard import HARD_DIR
    from sketch2pose.cad.library import load_assembly_file

    a = load_assembly_file(HARD_DIR / assembly / "assembly.yaml")
    p = metric_part(next(p for p in a.parts if p.name == part_name))
    query = trimesh.proximity.ProximityQuery(p.mesh)
    bores = _bores(p.mesh)
    worst = 0.0
    for hull in p.collision.hulls:
        pts, _ = trimesh.sample.sample_surface(trimesh.convex.convex_hull(hull), samples, seed=0)
        out = -query.signed_distance(pts)
        near = np.zeros(len(pts), bool)
        for b in bores:
            ax = b.axis / np.linalg.norm(b.axis)
            w = pts - b.point
            near |= np.linalg.norm(w - np.outer(w @ ax, ax), axis=1) < b.radius + max(WALL_FRACTION * b.radius, WALL_MIN)
        worst = max(worst, float(out[~near].max(initial=0.0)))
    return worst


@pytest.mark.parametrize("part", ["round_hole_12mm", "rectangular_hole_12mm"])
def test_a_vendor_blocks_pieces_stay_inside_it(part):
    # The NIST hole blocks are closed solids with T-junction cracks (once cut by CoACD's hulls,
    # 1.4-1.9 mm too big); the rectangular one's cuts also left films whose hulls spanned 2.5 mm.
    assert _outside(part) < 1e-5


@pytest.mark.slow
def test_the_task_boards_pieces_stay_inside_it():
    # Cuts along its angled pockets left spikes of no volume whose hulls reached 1.6 mm out; the
    # chamfers at the pockets' mouths left corners that no sample of a hull's surface fell into
    # (0.46 mm filled). Measured: 0.077 mm, within the concavity a piece may keep.
    from robot_sim.collision import CONCAVITY

    assert _outside("board") < CONCAVITY
