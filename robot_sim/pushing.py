"""Pushing a part home: inserted in the hand as far as the fingers can go, then pushed.

A part whose mate swallows nearly all of it (a flanged bushing in its housing: only the 3 mm
flange stands above the housing when seated) can be held at its target by a sliver of its
height only; the pads then grip 1 mm of it and the part turns in them at the first contact. As
a person does, the arm then grasps it lower (as if its target lay `stage` higher, the pads
covering MIN_OVERLAP of it), inserts it in the hand down to that stage, lets go, lifts, closes
the fingers and pushes the part the rest of the way with the fingertips on its top, under the
same force control (robot_sim.insertion) as the held insertion.

Units: [m], [s], [N]; poses 4x4 in the world.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from robot_sim.arm import Cell
from robot_sim.assets import TCP_TO_FINGERTIP
from robot_sim.errors import PlanningError
from robot_sim.insertion import InsertionConfig, InsertionResult, insert
from robot_sim.kinematics import ArmKinematics
from robot_sim.planner import Grasp, PlannerConfig, Waypoint, plan_trajectory
from robot_sim.runner import Runner

MIN_OVERLAP = 0.006  # a grasp whose pads cover less of the part at its target than this is staged [m]
PUSH_LIFT = 0.012  # the open hand lifts this far above the released part before closing [m]
PUSH_CLEARANCE = 0.003  # the closed fingertips start this far above the part's top [m]


def stage_for(overlap: float) -> float:
    """How far above its target a part grasped with this pad overlap at the target [m] must be
    released for the pads to cover MIN_OVERLAP of it (0: inserted in the hand all the way)."""
    return max(0.0, MIN_OVERLAP - overlap)


def _raised(T: np.ndarray, dz: float) -> np.ndarray:
    T = T.copy()
    T[2, 3] += dz
    return T


def push_home(
    cell: Cell,
    kin: ArmKinematics,
    runner: Runner,
    T_goal: np.ndarray,
    q: np.ndarray,
    grasp: Grasp,
    part: str,
    top: float,
    config: InsertionConfig,
    planner: PlannerConfig,
    seed: int,
) -> tuple[InsertionResult, np.ndarray]:
    """Insert the held part down to grasp.stage above T_goal (the tcp pose at the part's target),
    release it and push it home with the closed fingertips; top: the part's highest point at its
    target (world z) [m]. Returns the two insertions as one result (traces joined, times from the
    first's start) and the last joint command [rad]; never raises for a push with no path (the
    result is then not seated, with the reason)."""
    t0 = cell.data.time
    first, q = insert(cell, kin, runner, _raised(T_goal, grasp.stage), q, grasp.width, part, config)
    if not first.seated:
        return first, q
    cell.holding(False)
    T_tcp = cell.tcp_pose()
    T_push = T_goal.copy()
    T_push[2, 3] = top + TCP_TO_FINGERTIP  # the fingertips on the part's top at its target
    wps = [
        Waypoint("release", T_tcp, grasp.width, "approach", planner.release_hold, "release", grasp.open_width),
        Waypoint("lift", _raised(T_tcp, PUSH_LIFT), grasp.open_width, "approach", planner.grasp_hold, None, 0.0),
        Waypoint("pre_push", _raised(T_push, PUSH_CLEARANCE), 0.0, "approach"),
    ]
    try:
        traj = plan_trajectory(kin, wps, q, part=part, t_start=cell.data.time, config=planner, seed=seed)
    except PlanningError as exc:  # the part stays where it was let go; the report says why
        why = f"let go {1e3 * grasp.stage:.1f} mm above its seat, then no path to push it home ({exc.waypoint}: {exc.reason})"
        return replace(first, seated=False, reason=why, depth_left=grasp.stage + first.depth_left), q
    runner.run(traj, part)
    t1 = cell.data.time
    second, q = insert(cell, kin, runner, T_push, traj.q_end, 0.0, part, config)
    shift = t1 - t0
    return (
        replace(
            second,
            peak_force=max(first.peak_force, second.peak_force),
            duration=second.duration + shift,
            searches=first.searches + second.searches,
            times=np.r_[first.times, second.times + shift],
            forces=np.r_[first.forces, second.forces],
            depths=np.r_[first.depths, second.depths],
            wrench=np.vstack([first.wrench, second.wrench]),
            offsets=np.vstack([first.offsets, second.offsets]),
            slip=np.r_[first.slip, second.slip],
            commands=np.r_[first.commands, second.commands],
        ),
        q,
    )
