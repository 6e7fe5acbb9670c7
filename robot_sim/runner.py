"""Stepping the physics along planned trajectories, with contacts, video frames and progress."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation
from tqdm import tqdm

from robot_sim.arm import Cell
from robot_sim.planner import Trajectory
from robot_sim.reports import Contact
from robot_sim.video import Video

ON_THE_WAY = ("lift", "carry", "turn", "pre_place", "pre_insert")  # moves on which the held part should touch nothing


class Runner:
    """Steps the physics along trajectories: servo commands, events, contacts, video, progress."""

    def __init__(self, cell: Cell, video: Video | None, fps: int, bar: tqdm) -> None:
        self.cell, self.video, self.bar = cell, video, bar
        self.dt = cell.model.opt.timestep
        self.frame_dt = 1.0 / fps
        self.next_frame = 0.0
        self.contacts: dict[tuple[str, str, str], float] = {}
        self.part_contacts: list[tuple[str, str]] = []
        self.steps = 0

    def tick(self, name: str, held: str | None) -> None:
        """One physics step; `name` is the waypoint (or phase) it belongs to, `held` the part in the hand."""
        cell = self.cell
        mujoco.mj_step(cell.model, cell.data)
        self.steps += 1
        if cell.data.ncon:
            for a, b in cell.arm_contacts(held):
                self.contacts.setdefault((a, b, name), float(cell.data.time))
            # The held part meeting another part before its insertion is a collision on the way.
            if held is not None and name in ON_THE_WAY and self.steps % 5 == 0:
                for other in cell.touching(held):
                    if other not in ("arm", "table", "floor") and (name, other) not in self.part_contacts:
                        self.part_contacts.append((name, other))
        if self.video is not None and cell.data.time + 1e-9 >= self.next_frame:
            self.video.frame(cell.data)
            self.next_frame += self.frame_dt

    def hold(self, duration: float, q: np.ndarray, opening: float, name: str = "settle") -> None:
        self.cell.command(q, opening)
        n = round(duration / self.dt)
        for _ in range(n):
            self.tick(name, None)
        self.bar.update(n * self.dt)

    def run(self, traj: Trajectory, part: str | None) -> None:
        """Follow the trajectory; `part` is the one being picked and placed (the gripper touching
        it is not a contact worth reporting)."""
        cell, lead = self.cell, self.cell.servo_lead
        for seg in traj.segments:
            t_now = cell.data.time
            n = round((seg.t1 - t_now) / self.dt)
            if n <= 0:
                continue
            ts = t_now + self.dt * np.arange(1, n + 1)  # the time each step ends at
            u = seg.q(ts) + lead[None] * seg.qd(ts)
            w = seg.opening(ts)
            for k in range(n):
                cell.command(u[k], w[k])
                self.tick(seg.name, part)
            self.bar.update(n * self.dt)

    def take_part_contacts(self) -> list[tuple[str, str]]:
        """(waypoint, other part) pairs the held part touched on the way since the last call."""
        out, self.part_contacts = self.part_contacts, []
        return out

    def take_contacts(self) -> tuple[Contact, ...]:
        out = tuple(Contact(a, b, w, t) for (a, b, w), t in sorted(self.contacts.items(), key=lambda kv: kv[1]))
        self.contacts = {}
        return out


def pose_error(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """Position [m] and rotation [deg] difference of two poses."""
    dp = float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3]))
    dr = float(np.degrees(Rotation.from_matrix(T_a[:3, :3].T @ T_b[:3, :3]).magnitude()))
    return dp, dr
