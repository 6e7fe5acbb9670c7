"""The arm's plans for each part, as the executor runs them: the grasp and pick, the carry and
place, and the dry run that plans every part before the arm moves (robot_sim.executor).

Units: [m], [rad], [s]; poses 4x4 in the world.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from robot_sim.arm import Cell
from robot_sim.errors import GraspError, PlanningError
from robot_sim.kinematics import ArmKinematics
from robot_sim.layout import world_mesh
from robot_sim.planner import Grasp, PlannerConfig, Trajectory, pick_waypoints, place_waypoints, plan_grasp, plan_trajectory
from robot_sim.pushing import stage_for
from robot_sim.ways_in import WayIn

__all__ = ["plan_all", "plan_pick", "plan_place"]


def plan_pick(
    kin: ArmKinematics,
    p,
    T_now: np.ndarray,
    T_target: np.ndarray,
    placed: list,
    closing_ref: np.ndarray,
    q0: np.ndarray,
    t0: float,
    pcfg: PlannerConfig,
    seed: int,
    way: WayIn | None = None,
) -> tuple[Grasp, Trajectory]:
    """The grasp of part p lying at T_now [world, m] for its place at T_target, and the arm's
    trajectory from q0 [rad] at time t0 [s] to it. way: how it goes in (default from above)."""
    sideways = way is not None and way.sideways
    stroke = way.axis * way.backoff if sideways else None
    g = plan_grasp(
        p.mesh, T_now, T_target, placed, closing_ref=closing_ref, config=pcfg, name=p.name, search=sideways, stroke=stroke
    )
    stage = 0.0 if sideways else stage_for(g.overlap)
    if stage > 0.0:  # held by a sliver at its target: grasped lower, let go `stage` above it and pushed home
        T_staged = T_target.copy()
        T_staged[2, 3] += stage
        low = plan_grasp(p.mesh, T_now, T_staged, placed, closing_ref=closing_ref, config=pcfg, name=p.name)
        if low.overlap > g.overlap:
            g = replace(low, stage=stage)
    return g, plan_trajectory(kin, pick_waypoints(g, T_now, pcfg), q0, part=p.name, t_start=t0, config=pcfg, seed=seed)


def plan_place(
    kin: ArmKinematics,
    p,
    grasp: Grasp,
    pick: Trajectory,
    T_target: np.ndarray,
    placed: list,
    others: list,
    t0: float,
    pcfg: PlannerConfig,
    seed: int,
    way: WayIn | None = None,
) -> Trajectory:
    """The trajectory that carries part p, held by `grasp` where `pick` ended, to T_target [world, m]
    above everything else on the table (`others`: world meshes) and to where it goes into its
    place among `placed` (`way`, default from above)."""
    z_top = max(float(m.bounds[1, 2]) for m in others) if others else 0.0
    wps = place_waypoints(grasp, pick.segments[-1].T_world_tcp, T_target, placed, z_top, p.mesh, pcfg, way)
    return plan_trajectory(kin, wps, pick.q_end, part=p.name, t_start=t0, config=pcfg, seed=seed)


def plan_all(kin: ArmKinematics, cell: Cell, mparts, T_wt, q_home, pcfg: PlannerConfig, seed: int, ways=None):
    """The dry run: for each part, (pick planner, planned duration, PlanningError or None), with
    plan_pick and plan_place as the run uses them, chaining the arm's configuration from part to
    part as the execution will. The base (mparts[0]) is in the vise already: (None, 0.0, None).
    ways: name -> WayIn (robot_sim.ways_in; default: every part from above)."""
    ways = ways or {}
    out: list = [(None, 0.0, None)]
    q = q_home.copy()
    placed: list = [world_mesh(mparts[0].mesh, T_wt[mparts[0].name])]
    start = {p.name: cell.part_pose(p.name) for p in mparts}
    closing_ref = kin.fk(q_home)[:3, 1]

    def make_pick(p, placed_now):
        way = ways.get(p.name)
        return lambda t0, T_now, q0: plan_pick(kin, p, T_now, T_wt[p.name], placed_now, closing_ref, q0, t0, pcfg, seed, way)

    failed = False
    for p in mparts[1:]:
        pick = make_pick(p, list(placed))
        if failed:
            out.append((pick, None, None))
            continue
        try:
            g, traj = pick(0.0, start[p.name], q)
            others = [world_mesh(m.mesh, start[m.name]) for m in mparts if m.name != p.name] + placed
            traj2 = plan_place(kin, p, g, traj, T_wt[p.name], placed, others, 0.0, pcfg, seed, ways.get(p.name))
        except GraspError as exc:
            out.append((pick, None, PlanningError(p.name, "grasp", str(exc))))
            failed = True
            continue
        except PlanningError as exc:
            out.append((pick, None, exc))
            failed = True
            continue
        out.append((pick, traj.duration + traj2.duration, None))
        q = traj2.q_end
        placed.append(world_mesh(p.mesh, T_wt[p.name]))
    return out
