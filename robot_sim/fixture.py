"""The vise that holds the base part, as a fixture holds it in a real cell.

Two jaws hold the base across its narrowest horizontal direction at the assembly spot: a fixed
jaw against one side and a moving jaw on a slide joint, driven by a force-limited position servo
(VISE_FORCE), against the other, as in a machinist's vise. The base is held by friction, not
welded: a part pushed into it moves it only if the push beats the grip (two jaws pressing
with equal servo forces would let it float along the clamping direction). Each jaw stands on a
pedestal from the table (drawn, not colliding), and a parallel under the base's edge beside it
carries the base from below (colliding), so a push near one end does not turn it about the
jaws. The base is loaded into the vise at its target pose before the arm starts
(robot_sim.executor), as an operator or a feeder loads a jig.

Units: [m], [N].
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

VISE_FORCE = 100.0  # each jaw's clamping force [N]
JAW_THICKNESS = 0.012  # along the clamping direction [m]
JAW_HEIGHT_MAX = 0.012  # the jaws cover at most this much of the base's sides from its underside [m]
JAW_OPEN = 0.0  # start gap between each jaw and the base: none, so the base cannot drop before it is held [m]
JAW_TRAVEL = 0.006  # how far past the base's side a jaw is commanded (the servo saturates at VISE_FORCE) [m]
VISE_CONTYPE, VISE_CONAFFINITY = 8, 2  # the jaws touch parts (bit 2) only
JAW_FRICTION = (1.0, 0.01, 0.0001)
PARALLEL_WIDTH = 0.006  # the parallels under the base's edges, along the clamping direction [m]


@dataclass(frozen=True)
class Vise:
    """Where the jaws close on the base.

    Attributes:
        centre: the base's centre between the jaws, world [m] (z: the jaws' mid-height).
        direction: unit horizontal clamping direction (world).
        half_width: half the base's width along `direction` [m].
        half_length: half the jaws' length across `direction` [m].
        half_height: half the jaws' height [m].
    """

    centre: np.ndarray
    direction: np.ndarray
    half_width: float
    half_length: float
    half_height: float

    @staticmethod
    def around(world_vertices: np.ndarray) -> Vise:
        """The vise for a base whose vertices (N,3) are where it will be held [m]: jaws along the
        narrowest of 36 horizontal directions, over the lowest JAW_HEIGHT_MAX of its sides."""
        V = np.asarray(world_vertices, float)
        angles = np.arange(0.0, np.pi, np.pi / 36)
        dirs = np.column_stack([np.cos(angles), np.sin(angles)])
        widths = np.ptp(V[:, :2] @ dirs.T, axis=0)
        d2 = dirs[int(np.argmin(widths))]
        n2 = np.array([-d2[1], d2[0]])
        a, b = V[:, :2] @ d2, V[:, :2] @ n2
        z0 = float(V[:, 2].min())
        h = min(JAW_HEIGHT_MAX, float(np.ptp(V[:, 2])))
        xy = 0.5 * (a.min() + a.max()) * d2 + 0.5 * (b.min() + b.max()) * n2
        return Vise(
            centre=np.array([xy[0], xy[1], z0 + 0.5 * h]),
            direction=np.array([d2[0], d2[1], 0.0]),
            half_width=0.5 * float(np.ptp(a)),
            half_length=0.5 * float(np.ptp(b)),
            half_height=0.5 * h,
        )

    def add_to(self, spec: mujoco.MjSpec) -> None:
        """The fixed jaw `vise_jaw_a_geom`, the moving jaw (body `vise_jaw_b`, joint and servo `vise_b`) and pedestals."""
        d = self.direction
        yaw = float(np.arctan2(d[1], d[0]))
        quat = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        size = [0.5 * JAW_THICKNESS, self.half_length + 0.005, self.half_height]
        contact = dict(
            contype=VISE_CONTYPE,
            conaffinity=VISE_CONAFFINITY,
            condim=4,
            friction=list(JAW_FRICTION),
            solref=[0.002, 1.0],
            solimp=[0.998, 0.999, 0.001, 0.5, 2.0],
            rgba=[0.35, 0.38, 0.42, 1.0],
        )
        for name, sign in (("a", 1.0), ("b", -1.0)):
            gap = 0.0 if name == "a" else JAW_OPEN
            pos = self.centre + sign * d * (self.half_width + gap + 0.5 * JAW_THICKNESS)
            if name == "a":  # the fixed jaw
                spec.worldbody.add_geom(
                    name="vise_jaw_a_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=size, pos=pos.tolist(), quat=quat, **contact
                )
            else:
                body = spec.worldbody.add_body(name="vise_jaw_b", pos=pos.tolist(), quat=quat)
                body.add_joint(
                    name="vise_b", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0], range=[-0.01, 0.03], damping=50.0
                )
                body.add_geom(name="vise_jaw_b_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=size, mass=0.5, **contact)
                act = spec.add_actuator(name="vise_b", target="vise_b", trntype=mujoco.mjtTrn.mjTRN_JOINT)
                act.set_to_position(kp=20000.0, kv=200.0)
                act.forcelimited = True
                act.forcerange = [-VISE_FORCE, VISE_FORCE]
            # A parallel under the base's edge beside the jaw, as a machinist's vise holds a plate:
            # clamped by its sides alone, a plate pressed near one end turned about the jaws.
            ped_h = 0.5 * max(self.centre[2] - self.half_height, 1e-4)  # up to the base's underside
            inner = self.centre + sign * d * (self.half_width - 0.5 * PARALLEL_WIDTH)
            spec.worldbody.add_geom(
                name=f"vise_parallel_{name}", type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.5 * PARALLEL_WIDTH, self.half_length, ped_h], pos=[inner[0], inner[1], ped_h], quat=quat,
                **contact,
            )  # fmt: skip
            spec.worldbody.add_geom(
                name=f"vise_pedestal_{name}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.5 * JAW_THICKNESS + 0.004, self.half_length + 0.01, ped_h],
                pos=[pos[0], pos[1], ped_h],
                quat=quat,
                contype=0,
                conaffinity=0,
                rgba=[0.28, 0.30, 0.33, 1.0],
            )

    @staticmethod
    def close(model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Command the moving jaw past the base's side: it stops on it and presses with VISE_FORCE."""
        data.ctrl[model.actuator("vise_b").id] = JAW_OPEN + JAW_TRAVEL
