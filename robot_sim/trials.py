"""Success rates as the insertion papers report them: N trials with disturbed targets and grasps.

Trial k (seeded by (seed, k)) gives every part after the base a target disturbed by `noise`:
a translation with independent normal components of standard deviation mm / sqrt(3) (so its
RMS length is `mm`) and a rotation about a random axis by |N(0, deg)|; the tcp-to-part pose the
arm believes after each grasp is disturbed alike. `offset` moves every such target a further
distance along a random direction of the table plane: a wrong solve, which must fail. Each
trial is judged against the true poses: a part is assembled when it rests within the executor's
tolerances of its true pose and touches a part placed before it.

The result JSON (`write`) holds the settings, `success_rate` (assembled parts over attempted
parts, all trials), per part its rate and reasons, and per trial every part's status, reason,
peak force, time to seat, and the welds active at its end (`active_welds`: declared
fastenings only). It is written after every trial; a run given the same file and settings goes
on from the trials already there.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from robot_sim.errors import RobotError
from robot_sim.executor import ExecutorConfig, assemble
from robot_sim.layout import choose_assembly_frame
from sketch2pose.cad.parts import unit_scale


@dataclass(frozen=True)
class TrialSettings:
    """What the trials disturb.

    Attributes:
        trials: how many.
        noise_mm: RMS length of the target and grasp translation error [mm].
        noise_deg: standard deviation of their rotation error [deg].
        offset_mm: every target moved this far in the table plane (a wrong solve) [mm].
        seed: trial k draws from numpy's default_rng((seed, k)).
    """

    trials: int
    noise_mm: float = 0.0
    noise_deg: float = 0.0
    offset_mm: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.trials < 1:
            raise RobotError(f"--trials must be >= 1, got {self.trials}")
        if self.noise_mm < 0 or self.noise_deg < 0 or self.offset_mm < 0:
            raise RobotError(f"noise and offset must be >= 0, got {self.noise_mm} mm, {self.noise_deg} deg, {self.offset_mm} mm")

    def key(self) -> dict:
        return {
            "trials": self.trials,
            "noise_mm": self.noise_mm,
            "noise_deg": self.noise_deg,
            "offset_mm": self.offset_mm,
            "seed": self.seed,
        }


def disturbed_targets(assembly, settings: TrialSettings, k: int) -> tuple[dict[str, np.ndarray], tuple[float, float]]:
    """Trial k's targets (name -> 4x4, part units) and grasp noise ((m, rad) standard deviations)."""
    rng = np.random.default_rng((settings.seed, k))
    parts = list(assembly.parts)
    truth = assembly.assembled
    to_m = {p.name: unit_scale(p.units, "m") for p in parts}
    metric = []
    for p in parts:
        T = np.asarray(truth[p.name], float).copy()
        T[:3, 3] *= to_m[p.name]
        metric.append(T)
    frame = choose_assembly_frame([_metric_mesh(p, to_m[p.name]) for p in parts], metric)
    R_aw = frame.T_world_assembly[:3, :3].T
    angle = rng.uniform(0.0, 2 * np.pi)
    shift_world = settings.offset_mm * 1e-3 * np.array([np.cos(angle), np.sin(angle), 0.0])
    sigma = settings.noise_mm * 1e-3 / np.sqrt(3.0)
    out = {parts[0].name: np.asarray(truth[parts[0].name], float)}
    for p in parts[1:]:
        T = np.asarray(truth[p.name], float).copy()
        d = rng.normal(0.0, sigma, 3) if sigma > 0 else np.zeros(3)
        axis = rng.normal(size=3)
        angle_rot = abs(rng.normal(0.0, np.radians(settings.noise_deg))) if settings.noise_deg > 0 else 0.0
        R = Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle_rot).as_matrix()
        T[:3, :3] = R @ T[:3, :3]
        T[:3, 3] += (d + R_aw @ shift_world) / to_m[p.name]
        out[p.name] = T
    return out, (sigma, np.radians(settings.noise_deg))


def _metric_mesh(p, s: float):
    m = p.mesh.copy()
    m.apply_scale(s)
    return m


def run_trials(
    assembly,
    settings: TrialSettings,
    json_path: Path | None = None,
    config: ExecutorConfig | None = None,
    on_trial: Callable[[int, dict], None] | None = None,
) -> dict:
    """Run the trials (resuming from json_path when it holds trials of the same settings) and
    return the result (see the module docstring); written to json_path after every trial."""
    done: list[dict] = []
    if json_path is not None and json_path.is_file():
        try:
            old = json.loads(json_path.read_text())
        except (OSError, json.JSONDecodeError):
            old = {}
        if old.get("assembly") == assembly.name and old.get("settings") == settings.key():
            done = list(old.get("trials_detail", []))
    for k in range(len(done), settings.trials):
        targets, grasp_noise = disturbed_targets(assembly, settings, k)
        t0 = time.perf_counter()
        r = assemble(
            list(assembly.parts), targets, T_check=assembly.assembled, seed=settings.seed * 1000 + k,
            grasp_noise=grasp_noise, fastened=assembly.fastened, progress=False, config=config,
        )  # fmt: skip
        row = {
            "trial": k,
            "success_rate": r.success_rate,
            "parts": [
                {
                    "name": p.name,
                    "status": p.status,
                    "assembled": p.status == "assembled",
                    "reason": p.failure_reason,
                    "error_mm": 1e3 * p.error_pos,
                    "error_deg": p.error_rot_deg,
                    "peak_force_n": None if p.insertion is None else p.insertion.peak_force,
                    "time_to_seat_s": None if p.insertion is None or not p.insertion.seated else p.insertion.duration,
                }
                for p in r.parts
            ],
            "active_welds": list(r.active_welds),
            "sim_s": r.sim_time,
            "wall_s": time.perf_counter() - t0,
        }
        done.append(row)
        result = summarise(assembly.name, settings, done)
        if json_path is not None:
            json_path.parent.mkdir(parents=True, exist_ok=True)
            tmp = json_path.with_suffix(".tmp")
            tmp.write_text(json.dumps(result, indent=1))
            tmp.replace(json_path)
        if on_trial is not None:
            on_trial(k, row)
    return summarise(assembly.name, settings, done)


def summarise(name: str, settings: TrialSettings, rows: list[dict]) -> dict:
    """The result dict from the trials' rows: success_rate = assembled / the parts after the base
    (the base is in its vise; a part the arm could not attempt, for want of an IK solution or a
    way in from above, counts as not assembled, its reason "not attempted: ..."), `attempted` the
    parts the arm tried; per part its rate and reasons."""
    per: dict[str, dict] = {}
    for row in rows:
        for p in row["parts"][1:]:
            d = per.setdefault(p["name"], {"parts": 0, "attempted": 0, "assembled": 0, "reasons": Counter(), "peak_force_n": []})
            d["parts"] += 1
            if p["status"] == "not attempted":
                d["reasons"]["not attempted: " + _kind(p["reason"])] += 1
                continue
            d["attempted"] += 1
            d["assembled"] += int(p["assembled"])
            if not p["assembled"]:
                d["reasons"][_kind(p["reason"])] += 1
            if p["peak_force_n"] is not None:
                d["peak_force_n"].append(p["peak_force_n"])
    attempted = sum(d["attempted"] for d in per.values())
    n_parts = sum(d["parts"] for d in per.values())
    assembled = sum(d["assembled"] for d in per.values())
    seat = [p["time_to_seat_s"] for row in rows for p in row["parts"] if p["time_to_seat_s"] is not None]
    sim, wall = sum(r["sim_s"] for r in rows), sum(r["wall_s"] for r in rows)
    return {
        "assembly": name,
        "settings": settings.key(),
        "trials": len(rows),
        "success_rate": assembled / n_parts if n_parts else None,
        "assembled": assembled,
        "parts_total": n_parts,
        "attempted": attempted,
        "parts": {
            n: {
                "assembled": d["assembled"] / d["parts"] if d["parts"] else None,
                "reasons": dict(d["reasons"]),
                "peak_force_n_median": float(np.median(d["peak_force_n"])) if d["peak_force_n"] else None,
            }
            for n, d in per.items()
        },
        "time_to_seat_s_median": float(np.median(seat)) if seat else None,
        "active_welds": [r["active_welds"] for r in rows],
        "real_time_factor": sim / wall if wall > 0 else None,
        "trials_detail": rows,
    }


def _kind(reason: str | None) -> str:
    """A failure reason's kind, for counting: the words before the first figure."""
    if not reason:
        return "unknown"
    first = reason.split(";")[0]
    words = []
    for w in first.split():
        if any(ch.isdigit() for ch in w):
            break
        words.append(w)
    return " ".join(words) or first
