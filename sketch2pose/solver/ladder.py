"""The escalation ladder: a step's search widened, rung by rung, until its drawing explains the sketch.

The first rung is the configured search (`SolverConfig.method`, refinement by default; the
agent alone, method "agent", is judged but climbs no rung). Where its
final drawing does not explain the sketch (`solver.evidence`), the rungs of `SolverConfig.ladder`
follow in order, each a `Rung` that turns the configuration into a wider one:
  - "wide": starts spread over all of SO(3) (`SolverConfig.wide_grid` rotations scored by the
    shift search), free of the priors that narrow the first search (no mate starts: a part drawn
    tilted off its mate's axis is not started on it);
  - "agent": the thesis's agent, then refinement, from the coarse and wide starts.
The first rung whose drawing explains the sketch is taken (where it explains it only narrowly,
`Evidence.marginal`, the wide rung is tried too and replaces it where it explains the sketch
clearly better); none is climbed where the placed
parts do not explain their own lines (the camera is off, not the part's search); where none does, the best-explained
pose is kept and the step is `doubtful`. Every rung climbed is recorded (drawings, seconds,
whether it explained the sketch) in `StepResult.rungs`.
"""

from __future__ import annotations

import copy
import logging
import time
from dataclasses import dataclass, replace
from pathlib import Path

from sketch2pose.errors import Sketch2PoseError
from sketch2pose.solver.config import RUNGS, SolverConfig, StepResult
from sketch2pose.solver.evidence import CLEARLY, FLOOR_CAP
from sketch2pose.solver.step import solve_step

log = logging.getLogger(__name__)
TRAIN_AGENT = (
    "train the shipped recipe with `sketch2pose train agent_stage1` then "
    "`sketch2pose train agent_stage2 --ship assets/models/ppo_lstm`, or solve with --method refine"
)


@dataclass(frozen=True)
class Rung:
    """A rung of the ladder: how it widens the search.

    Attributes:
        name: as named in `SolverConfig.ladder`.
        method: the solver method it runs (None: the configuration's).
        mates: whether the mate starts stay (a prior: the part on a placed part's axis).
    """

    name: str
    method: str | None = None
    mates: bool = False

    def config(self, cfg: SolverConfig) -> SolverConfig:
        """The configuration this rung solves with."""
        return replace(
            cfg,
            method=self.method or cfg.method,
            grid=max(cfg.grid, cfg.wide_grid),
            starts=max(cfg.starts, 4),
            polish=max(cfg.polish, 4),
            mates=cfg.mates if self.mates else 0,
        )


LADDER = {"wide": Rung("wide"), "agent": Rung("agent", method="agent+refine", mates=True)}
assert tuple(LADDER) == RUNGS, "solver.config.RUNGS names the ladder's rungs in order"


class Agents:
    """The trained agent, loaded when a rung first needs it (torch and SB3 take seconds to import)."""

    def __init__(self, cfg: SolverConfig) -> None:
        self.cfg, self._runner, self.missing = cfg, None, ""

    def get(self):
        """The `AgentRunner`, or None where the model file is missing (`missing` says so)."""
        if self._runner is None and not self.missing:
            if not Path(self.cfg.model).is_file():
                self.missing = f"agent model not found: {self.cfg.model}"
                return None
            from sketch2pose.solver.agent_runner import AgentRunner

            self._runner = AgentRunner(self.cfg.model, self.cfg.agent_lookahead, self.cfg.seed)
        return self._runner

    def close(self) -> None:
        if self._runner is not None:
            self._runner.close()


def better(a: StepResult, b: StepResult) -> bool:
    """Whether a's pose explains its sketch better than b's: explained before not; between two
    explained, a must leave CLEARLY less unexplained both ways (missing + unexplained: the first
    search's pose stands against a look-alike); between two unexplained, less at all, then the
    smaller drawing distance."""
    ea, eb = a.evidence, b.evidence
    if ea.explained != eb.explained:
        return ea.explained
    if ea.explained:
        return ea.left < eb.left - CLEARLY
    return (round(ea.left, 3), a.distance_px) < (round(eb.left, 3), b.distance_px)


def climb(
    problem, k: int, poses: dict, scene, agents: Agents, cfg: SolverConfig, sr: StepResult, sketch, cam, wider: bool = True
) -> None:
    """Solve step k into `sr` up the ladder (see the module docstring; `wider` False: the first
    rung alone); `sr.status` becomes "doubtful" where no rung explains the sketch, and `sr.rung`
    names the rung taken."""
    rungs: list[tuple[str, SolverConfig]] = [(cfg.method, cfg)]
    # The agent alone (the thesis's setting, no refinement) is what is asked for: judged, not replaced.
    for name in cfg.ladder if wider and cfg.method != "agent" else ():
        rung = LADDER[name]
        if rung.method is not None and rung.method == cfg.method:
            continue  # the first search was this rung's already
        rungs.append((name, rung.config(cfg)))
    best, best_name, records, renders, agent_steps = None, "", [], 0, 0
    t_step = time.perf_counter()
    for i, (name, c) in enumerate(rungs):
        spent = time.perf_counter() - t_step
        if i > 0 and cfg.ladder_seconds and spent > cfg.ladder_seconds:
            # Anytime: the best pose so far stands when the step's budget is spent.
            records.append({"rung": name, "skipped": f"the step's budget spent ({spent:.1f} of {cfg.ladder_seconds:g} s)"})
            continue
        agent = None
        if c.method != "refine":
            agent = agents.get()
            if agent is None and i == 0:
                raise Sketch2PoseError(f"{agents.missing}; {TRAIN_AGENT}")
            if agent is None:
                records.append({"rung": name, "skipped": agents.missing})
                continue
        trial = copy.copy(sr)
        trial.agent_steps = 0  # this rung's own
        t0 = time.perf_counter()
        solve_step(problem, k, poses, scene, agent, c, trial, sketch, cam)
        ev = trial.evidence
        records.append(
            {
                "rung": name,
                "drawings": trial.renders,
                "agent_steps": trial.agent_steps,
                "seconds": time.perf_counter() - t0,
                "explained": ev.explained,
                "missing": ev.missing,
                "unexplained": ev.unexplained,
                "distance_px": trial.distance_px,
            }
        )
        renders += trial.renders
        agent_steps += trial.agent_steps
        log.info("step %d rung %s: %s", k, name, "explained" if ev.explained else ev.why)
        if best is None or better(trial, best):
            best, best_name = trial, name
        if best.evidence.explained and (not best.evidence.marginal or i > 0):
            break  # explained; narrowly explained, one rung further at most (the agent is not worth its cost there)
        if ev.floor.share > FLOOR_CAP:
            # The placed parts do not explain their own lines: the camera (or crop) is off, and a
            # wider search for the part cannot mend that (a refitted camera may).
            break
    sr.__dict__.update(best.__dict__)
    sr.renders, sr.agent_steps, sr.rung, sr.rungs = renders, agent_steps, best_name, records
    sr.status = "ok" if best.evidence.explained else "doubtful"
