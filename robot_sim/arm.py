"""The work cell in MuJoCo: the compiled model of robot_sim.model (scene.xml, one free body per
part, the vise) with named access to the arm, gripper, parts, contacts and the wrist sensor.

Collision: each part is a visual mesh (no contacts) plus its collision pieces from
robot_sim.collision (convex hulls, and rings of boxes that keep bores and sockets open). Parts
collide with each other, the table, the fixture and the arm; contacts are stiff (CONTACT_SOLREF,
CONTACT_SOLIMP: 1 ms steps, d = 0.998-0.999), so a peg 0.2 mm too large jams instead of sinking in.

Grasping is by friction: the fingers close under a force limit (the finger servos' forcerange)
on box pads; elliptic cones, impratio and noslip (scene.xml's option) keep the part from creeping.
Nothing is welded to the world: the base is held by the vise of robot_sim.fixture, released
parts rest by contact. A `fasten_<part>` weld (to the base) exists for declared fastenings only
(a nut or bolt once seated: threads are not simulated).

The wrist carries a force/torque sensor (`wrist_force`, `wrist_torque` at site `wrist_ft`,
the gripper's origin): what the gripper and the held part push on the arm with.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from robot_sim.assets import (
    ARM_ACTUATORS,
    ARM_JOINTS,
    ARM_ROOT_BODY,
    FINGER_ACTUATORS,
    FINGER_JOINTS,
    GRIPPER_BODY,
    SCENE_XML,
    TCP_SITE,
)
from robot_sim.errors import RobotModelError
from robot_sim.fixture import Vise
from robot_sim.model import (
    WRIST_SITE,
    CellPart,
    body_name,
    build_spec,
    collision_prefix,
    geom_name,
    metric_part,
    pose_matrix,
    quat_wxyz,
)
from sketch2pose.cad.parts import Part
from sketch2pose.drawing.gl import ensure_backend
from sketch2pose.errors import choices_message

ensure_backend()
import mujoco  # noqa: E402  (MUJOCO_GL must be set first)

__all__ = ["Cell", "CellPart", "body_name", "build_spec", "collision_prefix", "geom_name", "metric_part"]


class Cell:
    """The compiled cell: model, data, and named access to the arm, gripper and parts.

    Poses are 4x4 in the world [m]; joint positions [rad]; finger openings [m] (pad to pad).
    """

    def __init__(
        self,
        parts: Sequence[Part | CellPart],
        T_world_start: Mapping[str, np.ndarray],
        scene_xml: Path = SCENE_XML,
        fixture: Vise | None = None,
    ):
        self.parts: dict[str, CellPart] = {}
        for p in parts:
            cp = p if isinstance(p, CellPart) else metric_part(p)
            if cp.name in self.parts:
                raise RobotModelError(f"part names must be unique, '{cp.name}' appears twice")
            self.parts[cp.name] = cp
        self.fixture = fixture
        self.spec = build_spec(list(self.parts.values()), T_world_start, scene_xml, fixture)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        try:
            self.qpos_arm = np.array([m.jnt_qposadr[m.joint(j).id] for j in ARM_JOINTS])
            self.dof_arm = np.array([m.jnt_dofadr[m.joint(j).id] for j in ARM_JOINTS])
            self.qpos_fingers = np.array([m.jnt_qposadr[m.joint(j).id] for j in FINGER_JOINTS])
            self.act_arm = np.array([m.actuator(a).id for a in ARM_ACTUATORS])
            self.act_fingers = np.array([m.actuator(a).id for a in FINGER_ACTUATORS])
            self.tcp_id = m.site(TCP_SITE).id
            self.gripper_id = m.body(GRIPPER_BODY).id
            arm_root = m.body(ARM_ROOT_BODY).id
        except KeyError as exc:
            raise RobotModelError(f"{scene_xml} lacks a named element the cell needs: {exc}") from None
        self.part_body = {n: m.body(body_name(n)).id for n in self.parts}
        self.part_geom = {n: m.geom(geom_name(n)).id for n in self.parts}
        self.part_qpos = {n: m.jnt_qposadr[m.body_jntadr[b]] for n, b in self.part_body.items()}
        base = next(iter(self.parts))
        self.fasten_eq = {n: m.equality(f"fasten_{n}").id for n in self.parts if n != base}
        # geom -> index of its part in self.parts (-1: not a part's)
        self.part_names = list(self.parts)
        body_part = np.full(m.nbody, -1)
        for i, n in enumerate(self.part_names):
            body_part[self.part_body[n]] = i
        self.geom_part = body_part[m.geom_bodyid]
        self.geom_part[[self.part_geom[n] for n in self.parts]] = -1  # visual meshes never touch
        self.force_adr = m.sensor_adr[m.sensor("wrist_force").id]
        self.torque_adr = m.sensor_adr[m.sensor("wrist_torque").id]
        self.ft_site = m.site(WRIST_SITE).id
        # Arm bodies: the subtree under the first moving link (gripper and fingers included).
        in_arm = np.zeros(m.nbody, bool)
        for b in range(m.nbody):
            k = b
            while k > 0 and k != arm_root:
                k = m.body_parentid[k]
            in_arm[b] = k == arm_root
        self.is_arm_geom = in_arm[m.geom_bodyid]
        gripper_bodies = {self.gripper_id} | {m.body(n).id for n in ("left_finger", "right_finger")}
        self.is_gripper_geom = np.isin(m.geom_bodyid, list(gripper_bodies))
        kp = m.actuator_gainprm[self.act_arm, 0]
        kv = -m.actuator_biasprm[self.act_arm, 2]
        self.servo_lead = kv / kp  # [s]: see robot_sim.executor, leading the command by lead * qdot_ref
        self.noslip_held = int(m.opt.noslip_iterations)  # scene.xml's, used while a part is held
        self.reset()

    # -- state --------------------------------------------------------------------------------
    def reset(self) -> None:
        """Home keyframe for the arm, start poses for the parts, no fastening."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        self.data.eq_active[:] = self.model.eq_active0  # the finger coupling on, fastenings off
        mujoco.mj_forward(self.model, self.data)

    @property
    def q(self) -> np.ndarray:
        """Arm joint positions [rad]."""
        return self.data.qpos[self.qpos_arm].copy()

    def set_q(self, q: np.ndarray) -> None:
        """Teleport the arm (and its servos' targets) to q [rad]; for tests and set-up."""
        self.data.qpos[self.qpos_arm] = q
        self.data.qvel[self.dof_arm] = 0.0
        self.data.ctrl[self.act_arm] = q
        mujoco.mj_forward(self.model, self.data)

    @property
    def opening(self) -> float:
        """Distance between the finger pads [m]."""
        return float(self.data.qpos[self.qpos_fingers].sum())

    def command(self, q: np.ndarray, opening: float) -> None:
        """Servo targets: arm joints [rad] and the pad-to-pad opening [m]."""
        self.data.ctrl[self.act_arm] = q
        self.data.ctrl[self.act_fingers] = 0.5 * opening

    def tcp_pose(self) -> np.ndarray:
        """T_world_tcp of the simulated arm [m]."""
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[self.tcp_id].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[self.tcp_id]
        return T

    def body_pose(self, body_id: int) -> np.ndarray:
        return pose_matrix(self.data.xpos[body_id], self.data.xquat[body_id])

    def part_pose(self, name: str) -> np.ndarray:
        """T_world_part of the part's file frame [m]."""
        return self.body_pose(self.part_body[self._check(name)])

    def set_part_pose(self, name: str, T_world_part: np.ndarray) -> None:
        """Teleport a part (file frame) to T_world_part [m], at rest."""
        a = self.part_qpos[self._check(name)]
        T = np.asarray(T_world_part, float)
        self.data.qpos[a : a + 3] = T[:3, 3]
        self.data.qpos[a + 3 : a + 7] = quat_wxyz(T[:3, :3])
        d = self.model.jnt_dofadr[self.model.body_jntadr[self.part_body[name]]]
        self.data.qvel[d : d + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def world_vertices(self, name: str) -> np.ndarray:
        """The part's mesh vertices where MuJoCo has them in the world [m] (N,3): the check that
        MuJoCo's re-centring of meshes is compensated (equals T_world_part @ file vertices)."""
        g = self.part_geom[self._check(name)]
        mid = self.model.geom_dataid[g]
        adr, n = self.model.mesh_vertadr[mid], self.model.mesh_vertnum[mid]
        v = self.model.mesh_vert[adr : adr + n].astype(float)
        return v @ self.data.geom_xmat[g].reshape(3, 3).T + self.data.geom_xpos[g]

    def holding(self, held: bool) -> None:
        """Noslip iterations on while a part is in the hand (against creep in the grasp), off
        otherwise: they roughly double a step's cost and parts at rest do not need them."""
        self.model.opt.noslip_iterations = self.noslip_held if held else 0

    # -- fixture and fastening ---------------------------------------------------------------
    def clamp(self) -> None:
        """Close the vise on the base (no-op without a fixture)."""
        if self.fixture is not None:
            self.fixture.close(self.model, self.data)

    def fasten(self, name: str) -> None:
        """Weld a seated fastener to the base where it is now (threads are not simulated)."""
        eq = self.fasten_eq.get(self._check(name))
        if eq is None:
            raise RobotModelError(f"part '{name}' is the base; it is held by the fixture, not fastened")
        base = self.part_body[self.part_names[0]]
        T_1_2 = np.linalg.inv(self.body_pose(base)) @ self.body_pose(self.part_body[name])
        self.model.eq_data[eq, 0:3] = 0.0
        self.model.eq_data[eq, 3:6] = T_1_2[:3, 3]
        self.model.eq_data[eq, 6:10] = quat_wxyz(T_1_2[:3, :3])
        self.model.eq_data[eq, 10] = 1.0  # torquescale
        self.data.eq_active[eq] = True

    def is_fastened(self, name: str) -> bool:
        eq = self.fasten_eq.get(self._check(name))
        return eq is not None and bool(self.data.eq_active[eq])

    def active_welds(self) -> list[str]:
        """Names of the weld equalities switched on (declared fastenings only)."""
        m = self.model
        return [m.equality(i).name for i in range(m.neq) if m.eq_type[i] == mujoco.mjtEq.mjEQ_WELD and self.data.eq_active[i]]

    # -- forces -------------------------------------------------------------------------------
    def wrist_wrench(self) -> np.ndarray:
        """Force [N] and torque [N m] at the wrist sensor (6,), in the world frame: what the arm
        feels from the gripper, the held part and whatever the part touches."""
        R = self.data.site_xmat[self.ft_site].reshape(3, 3)
        f = self.data.sensordata[self.force_adr : self.force_adr + 3]
        t = self.data.sensordata[self.torque_adr : self.torque_adr + 3]
        return np.r_[R @ f, R @ t]

    # -- contacts -----------------------------------------------------------------------------
    def arm_contacts(self, held: str | None = None) -> list[tuple[str, str]]:
        """Current contacts of arm geoms with anything else (table, floor, parts), as
        (arm geom, other geom) names; the gripper touching the part it holds is left out."""
        n = self.data.ncon
        if n == 0:
            return []
        g = self.data.contact.geom[:n]
        if not self.is_arm_geom.take(g).any():  # the common case (parts on the table), checked every step
            return []
        arm = self.is_arm_geom[g]
        keep = arm[:, 0] ^ arm[:, 1]
        if held is not None:
            hp = self.part_names.index(held)
            grip = self.is_gripper_geom[g]
            gp = self.geom_part[g]
            keep &= ~(((gp[:, 0] == hp) & grip[:, 1]) | ((gp[:, 1] == hp) & grip[:, 0]))
        out = []
        for a, b in g[keep]:
            if not self.is_arm_geom[a]:
                a, b = b, a
            out.append((self._geom_label(a), self._geom_label(b)))
        return out

    def touching(self, name: str) -> dict[str, float]:
        """What the part touches now: other part or `fixture`/`table`/`arm` -> deepest
        penetration [m] (>= 0; 0 for a touch without overlap)."""
        i = self.part_names.index(self._check(name))
        out: dict[str, float] = {}
        for k in range(self.data.ncon):
            c = self.data.contact[k]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if self.geom_part[g1] == i:
                other = g2
            elif self.geom_part[g2] == i:
                other = g1
            else:
                continue
            label = self.body_label(other)
            out[label] = max(out.get(label, 0.0), max(0.0, -float(c.dist)))
        return out

    def gap(self, name: str, other: str, distmax: float) -> float:
        """The least distance between the collision geoms of parts `name` and `other` [m]
        (negative: they overlap), or `distmax` when they lie farther apart than that."""
        i, j = self.part_names.index(self._check(name)), self.part_names.index(self._check(other))
        mine, theirs = np.flatnonzero(self.geom_part == i), np.flatnonzero(self.geom_part == j)
        best = distmax
        for g1 in mine:
            for g2 in theirs:
                best = min(best, mujoco.mj_geomDistance(self.model, self.data, int(g1), int(g2), distmax, None))
        return float(best)

    def body_label(self, geom: int) -> str:
        """A geom's owner: a part's name, `arm`, `fixture`, or the geom's own name (table, floor)."""
        p = self.geom_part[geom]
        if p >= 0:
            return self.part_names[p]
        if self.is_arm_geom[geom]:
            return "arm"
        name = self.model.geom(geom).name
        return "fixture" if name.startswith("vise") else (name or f"geom{geom}")

    def _geom_label(self, g: int) -> str:
        name = self.model.geom(g).name
        return name or f"geom{g}(body {self.model.body(self.model.geom_bodyid[g]).name})"

    def _check(self, name: str) -> str:
        if name not in self.parts:
            raise RobotModelError(choices_message("part", name, self.parts))
        return name
