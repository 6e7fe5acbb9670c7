"""The work cell: robot files, part bodies in their file frames, collision bits, the friction grasp, fastenings, layout."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robot_sim import assets
from robot_sim.arm import Cell, metric_part
from robot_sim.errors import RobotError, RobotModelError
from robot_sim.layout import choose_assembly_frame, start_poses, transform
from sketch2pose.cad.library import load_assembly


def _metric(name):
    a = load_assembly(name)
    parts = [metric_part(p) for p in a.parts]
    T_ap = {}
    for p in parts:
        T = a.assembled[p.name].copy()
        T[:3, 3] *= p.to_m
        T_ap[p.name] = T
    return parts, T_ap


@pytest.fixture(scope="module")
def plate_peg():
    parts, T_ap = _metric("plate_peg")
    frame = choose_assembly_frame([p.mesh for p in parts], [T_ap[p.name] for p in parts])
    T_wt = {n: frame.T_world_assembly @ T for n, T in T_ap.items()}
    start = start_poses({p.name: p.mesh for p in parts}, T_wt, np.random.default_rng(0))
    return parts, T_wt, start, Cell(parts, start)


def test_scene_loads_with_named_cameras_lights_and_home():
    model = mujoco.MjModel.from_xml_path(str(assets.SCENE_XML))
    for cam in ("overview", "top", "closeup"):
        model.camera(cam)
    assert model.nlight >= 1 and not model.light_castshadow.any()
    assert model.vis.quality.shadowsize == 0
    np.testing.assert_allclose(model.key("home").qpos[:6], assets.home_q())
    assert model.nu == 8 and model.opt.timestep == 0.001
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.impratio >= 10 and model.opt.noslip_iterations >= 1


def test_gripper_constants_match_the_mjcf():
    m = mujoco.MjModel.from_xml_path(str(assets.ARM_XML))
    finger_z = m.body("left_finger").pos[2]
    tcp_z = m.site("tcp").pos[2]
    pad = m.geom("left_pad_geom")
    finger = m.geom("left_finger_geom")
    palm = m.geom("palm_geom")
    assert np.isclose(finger_z + pad.pos[2], tcp_z)  # tcp mid-pad
    assert np.isclose(pad.size[2], assets.PAD_HALF_HEIGHT)
    assert np.isclose(finger_z + pad.pos[2] + pad.size[2] - tcp_z, assets.TCP_TO_FINGERTIP)
    assert np.isclose(2 * pad.size[1], assets.FINGER_THICKNESS) and np.isclose(finger.size[0], assets.FINGER_HALF_WIDTH)
    assert np.isclose(finger.pos[1] + finger.size[1], pad.pos[1] + pad.size[1])  # one outer face
    # The pads stand 1 mm proud: a flush finger touched a part's face above them through a soft
    # contact (2.7 mm deep) and tipped the gearbox's housing out of the grasp.
    assert np.isclose(finger.pos[1] - finger.size[1], 0.001)
    assert np.isclose(tcp_z - (palm.pos[2] + palm.size[2]), assets.PALM_ABOVE_TCP)
    np.testing.assert_allclose(palm.size[:2], assets.PALM_HALF)
    # Inner faces at |y| = joint position: fully open, the pads are FINGER_OPENING_MAX apart.
    assert np.isclose(pad.pos[1] - pad.size[1], 0.0)
    assert np.isclose(2 * m.jnt_range[m.joint("left_finger_joint").id, 1], assets.FINGER_OPENING_MAX)


def test_parts_are_converted_to_metres():
    a = load_assembly("plate_peg")
    p = metric_part(a.part("plate"))
    np.testing.assert_allclose(p.mesh.extents, np.asarray(a.part("plate").mesh.extents) * 1e-3)
    assert p.units == "mm" and p.to_m == 1e-3
    assert 0.005 < p.mass < 0.1  # a 60 x 40 x 10 mm plastic plate with a hole


def test_body_pose_maps_file_frame_vertices_where_expected(plate_peg):
    parts, _, start, cell = plate_peg
    rng = np.random.default_rng(3)
    for p in parts:
        np.testing.assert_allclose(cell.part_pose(p.name), start[p.name], atol=1e-9)
        np.testing.assert_allclose(cell.world_vertices(p.name), transform(start[p.name], p.mesh.vertices), atol=1e-6)
        # A random pose: MuJoCo's re-centring of the mesh must not show.
        T = np.eye(4)
        T[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        T[:3, 3] = [0.4, -0.1, 0.3]
        cell.set_part_pose(p.name, T)
        np.testing.assert_allclose(cell.world_vertices(p.name), transform(T, p.mesh.vertices), atol=1e-6)
        np.testing.assert_allclose(cell.part_pose(p.name), T, atol=1e-9)
    cell.reset()


def test_parts_rest_on_the_table_and_nothing_is_welded(plate_peg):
    parts, _, start, cell = plate_peg
    cell.reset()
    for _ in range(500):
        mujoco.mj_step(cell.model, cell.data)
    for p in parts:  # dropped the 0.5 mm gap and stayed there (not through the table)
        d = cell.part_pose(p.name)[:3, 3] - start[p.name][:3, 3]
        assert abs(d[2] + 5e-4) < 2e-4 and np.linalg.norm(d[:2]) < 1e-4
    assert cell.active_welds() == []
    # A fastening welds the part to the base where it is, until the cell is reset.
    cell.fasten("peg")
    assert cell.active_welds() == ["fasten_peg"]
    with pytest.raises(RobotModelError, match="base"):
        cell.fasten("plate")
    cell.reset()
    assert cell.active_welds() == []


def _held_leg(lift: float = 0.0):
    """A cell with a leg between the closed pads, 17 mm of it below the tcp."""
    parts, _ = _metric("table")
    leg = parts[1]
    cell = Cell([leg], {leg.name: np.eye(4)})
    tcp = cell.tcp_pose()
    T = np.eye(4)
    T[:3, :3] = tcp[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = tcp[:3, 3] - tcp[:3, 2] * 0.017
    cell.set_part_pose(leg.name, T)
    q = cell.q
    for _ in range(300):  # the fingers close on the leg under their force limit
        cell.command(q, 0.0)
        mujoco.mj_step(cell.model, cell.data)
    return cell, leg.name, q


def test_the_grasp_holds_by_friction_and_the_fingers_are_coupled():
    cell, leg, q = _held_leg()
    assert abs(cell.opening - 0.012) < 2e-4  # closed on the 12 mm leg
    fl, fr = cell.data.qpos[cell.qpos_fingers]
    assert abs(fl - fr) < 1e-4
    T0 = np.linalg.inv(cell.tcp_pose()) @ cell.part_pose(leg)
    b = cell.part_body[leg]
    for direction in (-cell.tcp_pose()[:3, 2], cell.tcp_pose()[:3, 1]):  # up into the hand, along the closing axis
        for _ in range(500):
            cell.data.xfrc_applied[b, :3] = 10.0 * direction
            cell.command(q, 0.0)
            mujoco.mj_step(cell.model, cell.data)
        T1 = np.linalg.inv(cell.tcp_pose()) @ cell.part_pose(leg)
        assert np.linalg.norm(T1[:3, 3] - T0[:3, 3]) < 1e-4  # measured 25 um along the closing axis, < 1 um up into the hand
    assert cell.active_welds() == []


def test_the_wrist_sensor_feels_a_push_on_the_held_part():
    cell, leg, q = _held_leg()
    tare = cell.wrist_wrench()
    b = cell.part_body[leg]
    up = -cell.tcp_pose()[:3, 2]
    for _ in range(200):
        cell.data.xfrc_applied[b, :3] = 5.0 * up
        cell.command(q, 0.0)
        mujoco.mj_step(cell.model, cell.data)
    f = cell.wrist_wrench()[:3] - tare[:3]
    assert abs(float(f @ -up) - 5.0) < 0.5  # the part pushed up reads along the tool axis


def test_parts_collide_with_each_other_the_table_and_the_arm(plate_peg):
    _, _, _, cell = plate_peg
    m = cell.model
    g_plate = m.geom("part_plate_col0").id
    g_peg = m.geom("part_peg_col0").id
    g_table, g_arm = m.geom("table").id, m.geom("left_pad_geom").id

    def collide(a, b):
        return bool((m.geom_contype[a] & m.geom_conaffinity[b]) or (m.geom_contype[b] & m.geom_conaffinity[a]))

    assert collide(g_plate, g_peg) and collide(g_plate, g_table) and collide(g_peg, g_arm) and collide(g_arm, g_table)
    assert not collide(g_arm, m.geom("forearm_geom").id)
    visual = cell.part_geom["plate"]
    assert m.geom_contype[visual] == 0 and m.geom_conaffinity[visual] == 0


def test_arm_contacts_are_reported_by_geom_name(plate_peg):
    _, _, _, cell = plate_peg
    cell.reset()
    cell.set_part_pose("plate", cell.tcp_pose())  # the plate between the pads
    cell.data.qpos[cell.qpos_fingers] = 0.01  # pads 20 mm apart: inside the 40 mm wide plate
    mujoco.mj_forward(cell.model, cell.data)
    pairs = cell.arm_contacts()
    assert pairs and all(b.startswith("part_plate_col") for _, b in pairs)
    assert {a for a, _ in pairs} <= {"left_pad_geom", "right_pad_geom", "left_finger_geom", "right_finger_geom"}
    assert cell.arm_contacts(held="plate") == []  # the gripper touching what it holds is no news
    assert "arm" in cell.touching("plate")
    cell.reset()


def test_layout_builds_the_table_upside_down_plate_peg_upright_and_the_bushing_along_y():
    for name, up in (("table", "-z"), ("plate_peg", "+z"), ("housing_bushing", "+y")):
        parts, T_ap = _metric(name)
        f = choose_assembly_frame([p.mesh for p in parts], [T_ap[p.name] for p in parts])
        assert f.up == up and f.flipped is (up != "+z")
        assert dict(f.blocked)[up] == 0.0
        low = min(transform(f.T_world_assembly @ T_ap[p.name], p.mesh.vertices)[:, 2].min() for p in parts)
        assert abs(low - 0.001) < 1e-9  # 1 mm above the table


def test_a_build_no_direction_serves_stays_upright_and_names_the_blocked_parts():
    from robot_sim.layout import blocked_depths, world_mesh

    parts, T_ap = _metric("gearbox")  # housing along z onto the base; shaft and gear along y
    f = choose_assembly_frame([p.mesh for p in parts], [T_ap[p.name] for p in parts])
    assert f.up == "+z" and min(d for _, d in f.blocked) > 0.0
    depths = blocked_depths([world_mesh(p.mesh, f.T_world_assembly @ T_ap[p.name]) for p in parts])
    assert [p.name for p, d in zip(parts[1:], depths) if d > 0.0005] == ["shaft", "gear"]


def test_a_solved_leg_a_hair_beside_its_socket_still_has_a_way_in():
    # Lowered straight down, a tenon 0.3 mm beside its socket would pass the socket's depth
    # through the top; the insertion's search finds the socket, so the build stays upside down.
    from robot_sim.layout import SIDE_SLACK, blocked_depths, world_mesh

    parts, T_ap = _metric("table")
    T_ap = dict(T_ap)
    T_ap["leg3"] = T_ap["leg3"].copy()
    T_ap["leg3"][0, 3] += 0.0003
    f = choose_assembly_frame([p.mesh for p in parts], [T_ap[p.name] for p in parts])
    assert f.up == "-z"
    world = [world_mesh(p.mesh, f.T_world_assembly @ T_ap[p.name]) for p in parts]
    assert max(blocked_depths(world)) > 0.002  # the socket's depth, straight down
    assert max(blocked_depths(world, slack=SIDE_SLACK)) == 0.0


def test_start_poses_rest_on_the_table_at_a_different_yaw():
    parts, T_ap = _metric("table")
    f = choose_assembly_frame([p.mesh for p in parts], [T_ap[p.name] for p in parts])
    T_wt = {n: f.T_world_assembly @ T for n, T in T_ap.items()}
    start = start_poses({p.name: p.mesh for p in parts}, T_wt, np.random.default_rng(0))
    boxes = []
    for p in parts:
        T = start[p.name]
        v = transform(T, p.mesh.vertices)
        assert abs(v[:, 2].min() - 0.0005) < 1e-9
        R_rel = T[:3, :3] @ T_wt[p.name][:3, :3].T
        assert np.allclose(R_rel[2], [0, 0, 1], atol=1e-9)  # only a yaw
        yaw = np.degrees(np.arctan2(R_rel[1, 0], R_rel[0, 0]))
        assert 20 - 1e-6 <= abs(yaw) <= 80 + 1e-6
        boxes.append((v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max()))
    for i in range(len(boxes)):  # no overlaps
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i], boxes[j]
            assert a[1] < b[0] or b[1] < a[0] or a[3] < b[2] or b[3] < a[2]


def test_cell_errors_name_what_is_missing(plate_peg):
    parts, _, start, cell = plate_peg
    with pytest.raises(RobotModelError, match="unknown part"):
        cell.part_pose("nope")
    with pytest.raises(RobotModelError, match="no start pose"):
        Cell(parts, {"plate": start["plate"]})
    with pytest.raises(RobotModelError, match="unique"):
        Cell([parts[0], parts[0]], start)
    with pytest.raises(RobotError, match="do not fit"):
        many = {f"p{i}": parts[0].mesh for i in range(30)}
        start_poses(many, {k: np.eye(4) for k in many}, np.random.default_rng(0))


def test_gap_measures_how_far_a_part_hovers_over_another(plate_peg):
    _, T_wt, _, cell = plate_peg
    cell.reset()
    plate = cell.world_vertices("plate")
    lo, hi = plate.min(axis=0), plate.max(axis=0)
    T = T_wt["peg"].copy()
    cell.set_part_pose("peg", T)
    peg = cell.world_vertices("peg")
    # Upright over the plate's solid corner (off its hole), its foot `lift` above the plate's top.
    for lift, expected in ((5e-5, 5e-5), (2e-3, 1e-4)):
        T2 = T.copy()
        T2[:2, 3] += lo[:2] + 0.15 * (hi[:2] - lo[:2]) - peg[:, :2].mean(axis=0)
        T2[2, 3] += hi[2] + lift - peg[:, 2].min()
        cell.set_part_pose("peg", T2)
        assert abs(cell.gap("peg", "plate", 1e-4) - expected) < 1e-5
    assert cell.gap("peg", "plate", 1.0) == pytest.approx(2e-3, abs=1e-5)
    cell.reset()
