"""Stepping the physics along planned trajectories, with contacts, video frames and progress."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from robot_sim.arm import Cell
from robot_sim.planner import Trajectory
from robot_sim.reports import Contact
from robot_sim.video import Video
from sketch2pose.progress import Bar

ON_THE_WAY = ("lift", "carry", "turn", "pre_place", "pre_insert")  # moves on which the held part should touch nothing


class Runner:
    """Steps the physics along trajectories: servo commands, events, contacts, video, progress."""

    def __init__(self, cell: Cell, video: Video | None, fps: int, bar: Bar, close_video: Video | None = None) -> None:
        self.cell, self.video, self.bar, self.close_video = cell, video, bar, close_video
        self.dt = cell.model.opt.timestep
        self.frame_dt = 1.0 / fps
        self.next_frame = 0.0
        self.held: str | None = None  # the close-up camera follows it
        self.forces: list[tuple[float, float]] = []  # (time [s], axial force [N]) while inserting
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
        if held is not None:
            self.held = held
        if self.video is not None and cell.data.time + 1e-9 >= self.next_frame:
            self.video.frame(cell.data)
            if self.close_video is not None:
                self.close_video.frame(cell.data, force_strip(self.forces, cell.data.time, self.held, name))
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


def force_strip(
    forces: list[tuple[float, float]], now: float, part: str | None, phase: str, span: float = 4.0, top: float = 25.0
):
    """An annotate(image) for the close-up video: the axial insertion force of the last `span`
    seconds as a strip chart along the bottom (0 to `top` N), with the part, phase and force."""
    recent = [(t, f) for t, f in forces[-2000:] if t > now - span]
    label = f"{part or '-'}: {phase}" + (f"  {recent[-1][1]:5.1f} N" if recent and phase == "insert" else "")

    def annotate(image: np.ndarray) -> None:
        from PIL import Image, ImageDraw

        h, w = image.shape[:2]
        strip = max(30, h // 4)
        pil = Image.fromarray(image)
        draw = ImageDraw.Draw(pil)
        draw.rectangle([0, h - strip, w, h], fill=(20, 22, 26))
        draw.text((4, 2), label, fill=(255, 255, 255))
        draw.text((4, h - strip + 2), f"{top:.0f} N", fill=(150, 150, 150))
        if len(recent) > 1:
            pts = [(w * (t - now + span) / span, h - 2 - (strip - 4) * min(max(f, 0.0), top) / top) for t, f in recent]
            draw.line(pts, fill=(255, 170, 60), width=2)
        image[:] = np.asarray(pil)

    return annotate


def pose_error(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """Position [m] and rotation [deg] difference of two poses."""
    dp = float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3]))
    dr = float(np.degrees(Rotation.from_matrix(T_a[:3, :3].T @ T_b[:3, :3]).magnitude()))
    return dp, dr
