"""Pinocchio kinematics of the UR5e against MuJoCo and against UR's DH table; IK."""

import mujoco
import numpy as np
import pytest

from robot_sim.assets import ARM_JOINTS, ARM_XML
from robot_sim.errors import RobotError, RobotModelError
from robot_sim.kinematics import ArmKinematics, IKConfig

# Universal Robots' published DH parameters of the UR5e (standard DH): d, a, alpha.
UR5E_DH = [
    (0.1625, 0.0, np.pi / 2),
    (0.0, -0.425, 0.0),
    (0.0, -0.3922, 0.0),
    (0.1333, 0.0, np.pi / 2),
    (0.0997, 0.0, -np.pi / 2),
    (0.0996, 0.0, 0.0),
]


@pytest.fixture(scope="module")
def kin():
    return ArmKinematics()


@pytest.fixture(scope="module")
def mj():
    model = mujoco.MjModel.from_xml_path(str(ARM_XML))
    return model, mujoco.MjData(model)


def _mj_site(mj, q, site):
    model, data = mj
    data.qpos[:] = 0.0
    data.qpos[[model.jnt_qposadr[model.joint(j).id] for j in ARM_JOINTS]] = q
    mujoco.mj_kinematics(model, data)
    T = np.eye(4)
    T[:3, :3] = data.site(site).xmat.reshape(3, 3)
    T[:3, 3] = data.site(site).xpos
    return T


def _dh_flange(q):
    T = np.eye(4)
    T[:2, :2] = [[-1, 0], [0, -1]]  # the cell turns the arm half a turn about z (it works in +x)
    for qi, (d, a, alpha) in zip(q, UR5E_DH):
        c, s, ca, sa = np.cos(qi), np.sin(qi), np.cos(alpha), np.sin(alpha)
        T = T @ np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s], [0, sa, ca, d], [0, 0, 0, 1]])
    return T


def test_model_has_the_six_arm_joints_in_order_with_ur_limits(kin):
    assert kin.nq == 6
    assert tuple(kin.model.names[1:]) == ARM_JOINTS
    np.testing.assert_allclose(kin.upper, [2 * np.pi] * 2 + [np.pi] + [2 * np.pi] * 3)
    np.testing.assert_allclose(kin.lower, -kin.upper)


def test_pinocchio_fk_matches_mujoco_on_random_configurations(kin, mj):
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = kin.random_q(rng)
        for site in ("tcp", "flange"):
            T_pin, T_mj = kin.fk(q, site), _mj_site(mj, q, site)
            assert np.linalg.norm(T_pin[:3, 3] - T_mj[:3, 3]) < 1e-6
            assert np.abs(T_pin[:3, :3] - T_mj[:3, :3]).max() < 1e-6


def test_flange_is_dh_frame_6_of_urs_table(kin):
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = kin.random_q(rng)
        np.testing.assert_allclose(kin.fk(q, "flange"), _dh_flange(q), atol=1e-9)


def test_ik_round_trips_random_configurations(kin):
    rng = np.random.default_rng(2)
    for i in range(20):
        q = kin.random_q(rng)
        T = kin.fk(q)
        res = kin.ik(T, seed=i)
        assert res.success, res
        assert kin.within_limits(res.q)
        T2 = kin.fk(res.q)
        assert np.linalg.norm(T2[:3, 3] - T[:3, 3]) < 1e-5
        assert np.abs(T2[:3, :3] - T[:3, :3]).max() < 1e-4
        assert res.error_pos < 1e-5 and res.iterations >= 1


def test_ik_from_a_nearby_seed_stays_on_its_branch(kin):
    q = np.array([0.3, -1.2, 1.5, -1.9, -1.57, 0.4])
    res = kin.ik(kin.fk(q), q + 0.05)
    assert res.success and res.starts == 1
    np.testing.assert_allclose(res.q, q, atol=1e-5)


def test_unreachable_target_gives_success_false_not_an_exception(kin):
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.5]  # beyond the UR5e's 0.85 m reach
    res = kin.ik(T, config=IKConfig(restarts=3))
    assert not res.success
    assert res.error_pos > 0.5
    assert res.starts == 4 and kin.within_limits(res.q)


def test_ik_is_deterministic_under_a_seed(kin):
    T = kin.fk(np.array([2.0, -0.5, 2.5, 1.0, 2.0, -1.0]))
    a = kin.ik(T, seed=7)
    b = kin.ik(T, seed=7)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.iterations == b.iterations


def test_bad_inputs_raise_robot_errors(kin, tmp_path):
    with pytest.raises(RobotModelError, match="6 joint positions"):
        kin.fk(np.zeros(5))
    with pytest.raises(RobotModelError, match="unknown frame"):
        kin.fk(np.zeros(6), "nope")
    with pytest.raises(RobotModelError, match="4x4"):
        kin.ik(np.eye(3))
    with pytest.raises(RobotModelError, match="not found"):
        ArmKinematics(tmp_path / "missing.xml")
    assert issubclass(RobotModelError, RobotError) and issubclass(RobotError, ValueError)


def test_public_names_resolve():
    import robot_sim

    for name in robot_sim.__all__:
        assert getattr(robot_sim, name) is not None, name
