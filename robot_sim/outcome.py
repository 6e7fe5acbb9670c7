"""How a part came out: judged where it rests, and why it is not assembled when it is not.

Units: [m], [deg] as named.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from robot_sim.arm import Cell
from robot_sim.reports import PartReport
from robot_sim.runner import pose_error
from sketch2pose.geometry.symmetry import nearest_equivalent_pose

SLIP_LIMIT = 0.001  # the part moving this far in the hand between grasp and insertion is a slip [m]
# A part this close to its mate touches it: a leg resting in its socket on contacts at zero depth
# drops out of the contact list for a step now and then (3 of 20 table trials were judged at one).
TOUCH_TOL = 1e-4  # [m]


def disturbance(rng: np.random.Generator, sigma_pos: float, sigma_rot: float) -> np.ndarray:
    """A random pose: translation N(0, sigma_pos) per axis [m], rotation about a random axis by
    |N(0, sigma_rot)| [rad]."""
    D = np.eye(4)
    if sigma_pos > 0:
        D[:3, 3] = rng.normal(0.0, sigma_pos, 3)
    if sigma_rot > 0:
        axis = rng.normal(size=3)
        D[:3, :3] = Rotation.from_rotvec(axis / np.linalg.norm(axis) * abs(rng.normal(0.0, sigma_rot))).as_matrix()
    return D


def judged(cell: Cell, p, T_wa, T_chk, cfg, mates: list[str], fixtured: bool = False) -> PartReport:
    """The part's report from where it rests now, against T_chk (assembly frame, m), up to the
    part's symmetry (the pose its symmetry makes identical nearest T_chk)."""
    T_ach = np.linalg.inv(T_wa) @ cell.part_pose(p.name)
    # Up to the part's symmetry: a leg turned about its own axis in its socket is where it belongs.
    T_same = nearest_equivalent_pose(T_ach, p.symmetry, T_chk[p.name][:3, :3])
    dp, dr = pose_error(T_same, T_chk[p.name])
    T_units = T_ach.copy()
    T_units[:3, 3] /= p.to_m
    touching = cell.touching(p.name)
    mate = next((m for m in mates if m in touching), None)
    if mate is None:
        mate = next((m for m in mates if cell.gap(p.name, m, TOUCH_TOL) < TOUCH_TOL), None)
    if mate is None and mates and cell.is_fastened(p.name):
        mate = cell.part_names[0]  # a fastener is held to the base by its (unsimulated) thread
    ok = dp <= cfg.tol_pos and dr <= cfg.tol_rot_deg and (fixtured or mate is not None)
    return PartReport(
        p.name, True, dp, dp / p.to_m, p.units, dr, ok, T_assembly_part=T_units, mate=mate,
        status=("fixtured" if ok else "failed") if fixtured else ("assembled" if ok else "failed"),
        failure_reason=None if ok or not fixtured else f"moved in the vise: {1e3 * dp:.2f} mm, {dr:.2f} deg",
    )  # fmt: skip


def is_infeasible(ins, overlap) -> bool:
    return (overlap is not None) or (not ins.seated and "jammed" in (ins.reason or ""))


def why_not(r: PartReport, ins, slip: float, collided, overlap, cfg) -> str | None:
    """Why the part is not assembled (None when it is), most telling cause first."""
    if r.within_tolerance:
        return None
    why = []
    if not ins.seated:
        why.append(ins.reason)
    if overlap is not None:
        why.append(f"its target overlaps {overlap[0]} by {1e3 * overlap[1]:.2f} mm")
    if slip > SLIP_LIMIT:
        why.append(f"slipped {1e3 * slip:.2f} mm in the grasp")
    if collided:
        w, other = collided[0]
        why.append(f"collided with {other} on the way ({w})")
    if r.mate is None and r.error_pos <= cfg.tol_pos:
        why.append("rests at its target but touches no part placed before it")
    else:
        why.append(f"came to rest {1e3 * r.error_pos:.2f} mm, {r.error_rot_deg:.2f} deg off its target")
    return "; ".join(why)
