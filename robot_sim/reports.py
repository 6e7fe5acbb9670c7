"""What an assembly run reports: per part and for the whole run (units in each field's docstring)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Contact:
    """An arm geom touching something during a motion.

    Attributes:
        arm_geom: the arm's geom.
        other_geom: the table, floor or a part's geom.
        waypoint: the waypoint being moved to or held at.
        time: first sim time the pair touched in that waypoint [s].
    """

    arm_geom: str
    other_geom: str
    waypoint: str
    time: float


@dataclass(frozen=True)
class PartReport:
    """How one part went.

    Attributes:
        name: the part.
        placed: it was released at its place pose.
        error_pos: |t_achieved - t_target| in the assembly frame [m] (NaN if not placed).
        error_pos_units: the same in the part's units.
        units: the part's units.
        error_rot_deg: rotation angle between achieved and target orientation [deg].
        within_tolerance: placed and both errors within the executor's tolerances.
        contacts: contacts of arm geoms with the table or parts during its pick and place.
        sim_time: simulated time of its pick and place [s].
        wall_time: wall-clock time of its pick and place, video included [s].
        failure_waypoint: the waypoint that could not be planned (None when planned).
        failure_reason: why (None when planned).
        T_assembly_part: the achieved pose in the assembly frame [part units] (None if not placed).
        grasp_overlap: how far the pads reached over the part [m].
        pushed_from: how far above its target the part was let go and pushed home by the
            closed fingertips [m] (0: inserted in the hand; robot_sim.pushing).
        status: "assembled", "fixtured" (the base in the vise), "infeasible" (its target overlaps a
            placed part or the insertion jammed), "failed" or "not attempted".
        mate: the earlier part it touches at rest (None: none).
        slip: how far it moved in the hand between the grasp and the insertion [m].
        insertion: the force-controlled insertion (robot_sim.insertion.InsertionResult; None: none).
        penetration: how deep its target overlaps a placed part [m] (0: not at all).
    """

    name: str
    placed: bool
    error_pos: float
    error_pos_units: float
    units: str
    error_rot_deg: float
    within_tolerance: bool
    contacts: tuple[Contact, ...] = ()
    sim_time: float = 0.0
    wall_time: float = 0.0
    failure_waypoint: str | None = None
    failure_reason: str | None = None
    T_assembly_part: np.ndarray | None = None
    grasp_overlap: float = float("nan")
    pushed_from: float = 0.0
    status: str = "not attempted"
    mate: str | None = None
    slip: float = float("nan")
    insertion: Any = None
    penetration: float = 0.0


@dataclass(frozen=True)
class ExecutionReport:
    """The whole run.

    Attributes:
        parts: one report per part, in manual order.
        T_world_assembly: where the assembly frame was put [m].
        flipped: the assembly was not built upright.
        up: the assembly axis that pointed up.
        success: every part placed within tolerance.
        sim_time: simulated time [s].
        wall_time: wall-clock time, planning and video included [s].
        plan_time: wall-clock time spent planning [s].
        video_path: the MP4 written (None without video).
        frames: video frames written.
        home_contacts: arm contacts while going home after the last part.
        active_welds: weld equalities on at the end (declared fastenings only).
        close_up_path: the close-up MP4 of the insertions (None without video).
    """

    parts: tuple[PartReport, ...]
    T_world_assembly: np.ndarray
    flipped: bool
    success: bool
    sim_time: float
    wall_time: float
    plan_time: float
    video_path: Path | None = None
    frames: int = 0
    home_contacts: tuple[Contact, ...] = ()
    active_welds: tuple[str, ...] = ()
    close_up_path: Path | None = None

    @property
    def contacts(self) -> tuple[Contact, ...]:
        return tuple(c for p in self.parts for c in p.contacts) + self.home_contacts

    @property
    def success_rate(self) -> float:
        """Assembled parts over the parts after the base (held by the vise); a part not attempted
        counts as not assembled."""
        rest = self.parts[1:]
        return sum(p.status == "assembled" for p in rest) / len(rest) if rest else float("nan")

    def summary(self) -> str:
        """A plain-text table of the run."""
        rows = [
            f"{'part':<12} {'status':<11} {'pos [mm]':>9} {'rot [deg]':>9} {'peak [N]':>8} {'seat [s]':>8} {'slip [mm]':>9}  note"
        ]
        for p in self.parts:
            ins = p.insertion
            peak = f"{ins.peak_force:8.1f}" if ins is not None else f"{'-':>8}"
            seat = f"{ins.duration:8.2f}" if ins is not None and ins.seated else f"{'-':>8}"
            note = p.failure_reason or (f"touches {p.mate}" if p.mate else "")
            rows.append(
                f"{p.name:<12} {p.status:<11} {1e3 * p.error_pos:>9.3f} {p.error_rot_deg:>9.3f} {peak} {seat} "
                f"{1e3 * p.slip:>9.3f}  {note}"
            )
        rows.append(
            f"{'all assembled' if self.success else 'NOT all assembled'} ({self.success_rate:.0%} of the parts tried); "
            f"{'upside down' if self.flipped else 'upright'} at {np.round(self.T_world_assembly[:3, 3], 4).tolist()} m; "
            f"sim {self.sim_time:.1f} s, wall {self.wall_time:.1f} s (planning {self.plan_time:.2f} s, "
            f"real-time factor {self.sim_time / max(self.wall_time, 1e-9):.2f}), {self.frames} frames; "
            f"welds on at the end: {list(self.active_welds) or 'none'}"
        )
        return "\n".join(rows)

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "success": self.success,
            "success_rate": self.success_rate,
            "flipped": self.flipped,
            "T_world_assembly": self.T_world_assembly.tolist(),
            "sim_time_s": self.sim_time,
            "wall_time_s": self.wall_time,
            "real_time_factor": self.sim_time / max(self.wall_time, 1e-9),
            "plan_time_s": self.plan_time,
            "video": None if self.video_path is None else str(self.video_path),
            "close_up_video": None if self.close_up_path is None else str(self.close_up_path),
            "frames": self.frames,
            "active_welds": list(self.active_welds),
            "parts": [_part_dict(p) for p in self.parts],
            "home_contacts": [c.__dict__ for c in self.home_contacts],
        }


def _part_dict(p: PartReport) -> dict:
    ins = p.insertion
    return {
        "name": p.name,
        "status": p.status,
        "assembled": p.status == "assembled",
        "reason": p.failure_reason,
        "placed": p.placed,
        "error_pos_m": p.error_pos,
        "error_pos_units": p.error_pos_units,
        "units": p.units,
        "error_rot_deg": p.error_rot_deg,
        "within_tolerance": p.within_tolerance,
        "mate": p.mate,
        "slip_m": p.slip,
        "penetration_m": p.penetration,
        "insertion": None
        if ins is None
        else {
            "seated": ins.seated,
            "peak_force_n": ins.peak_force,
            "time_to_seat_s": ins.duration if ins.seated else None,
            "searches": ins.searches,
            "depth_left_m": ins.depth_left,
        },
        "contacts": [c.__dict__ for c in p.contacts],
        "sim_time_s": p.sim_time,
        "wall_time_s": p.wall_time,
        "failure_waypoint": p.failure_waypoint,
        "grasp_overlap_m": p.grasp_overlap,
        "pushed_from_m": p.pushed_from,
    }
