"""The solver's settings and what it returns."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from sketch2pose.agents.shipped import DEFAULT_MODEL
from sketch2pose.errors import Sketch2PoseError, choices_message
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_to_dict

METHODS = ("agent+refine", "agent", "refine")
REFINERS = ("edges", "nelder-mead")
RUNGS = ("wide", "agent")  # the ladder's rungs after the first search, in the order climbed (solver.ladder)


@dataclass(frozen=True)
class SolverConfig:
    """Settings of the solver.

    Attributes:
        method: "refine" (default: edge tracking from the coarse multi-start, no agent),
            "agent+refine" (the thesis's agent first, then the refinement) or "agent" (no refinement).
            The agent adds drawings and no accuracy the refinement lacks (docs/solver.md).
        model: the agent's model.zip.
        starts: coarse starts handed to the agent / optimiser.
        grid: rotations spread over all of SO(3) scored by the coarse search besides the quarter
            turns of the known frames (`solver.coarse.uniform_rotations`; 0: the quarter turns alone).
        agent_steps: most agent steps per start.
        agent_lookahead: candidates per agent step (`sketch2pose.agents.lookahead`: the policy's mean
            action and samples of its Gaussian, each drawn in the agent's view box, the closest
            to the sketch taken); 1: the policy alone.
        refiner: "edges" (default: Levenberg-Marquardt edge tracking, `sketch2pose.solver.edge_tracking`)
            or "nelder-mead" (the optimiser on the drawing distance; the refiner of 0.1.0).
        track_renders: most depth renders of the main edge-tracking run; the short polish of
            each candidate gets a quarter, the polish at the settled depth and each seat
            alternative half (at least 2 each).
        refine_renders: the same budgets in drawings for "nelder-mead".
        finish_renders: drawings of the last polish of each step with "edges" (`refine.finish`; 0: none).
        polish: how many of the candidates (agent results and starts, best drawn first) get the
            short polish; the rest stay alternatives for the seat rule.
        depth_samples: surface samples per part for the contact rule.
        clearance_px: interpenetration the contact rule tolerates (the in-plane uncertainty) [px].
        twin_margin: how much lower a mirror twin's line-type mismatch must be to replace the pose.
        seat_margin_px: how much worse [px] another candidate pose may draw and still replace the
            best one because it seats (fits into a placed part) where the best one only touches.
        max_hover: how far along its symmetry axis a part that seats nowhere along the view is
            searched for a seat it hovers off (an exploded view, `solver.hover`) [part sizes];
            0: not searched. A scan that finds nothing costs about 1 s a part size.
        mate_reach: how far past both cylinders' lengths a mate start slides its part off the
            seat along the axis [part sizes]; shorter than `max_hover`, as a start slid far out
            wins over the drawn pose on outlines that are heavy or gapped (docs/experiments.md).
        max_hover_square: the same along each of the product's axes for a square part resting on
            a contact that is no seat (`rules.ExplodedSeat`) [part sizes]; shorter, as every axis
            is scanned; 0: not searched.
        coaxial: whether a part whose depth the drawing leaves open is put on the axis of a
            placed part it is drawn in line with (an exploded view, `solver.hover`).
        mates: starts with one of the part's cylinders on a free bore or shaft of a placed part
            (`solver.mates`), the best this many, each polished besides the coarse starts; 0: none.
        ladder: the rungs climbed after the first search when its final drawing does not explain
            the sketch (RUNGS: "wide" starts spread over SO(3) free of the
            placed parts' frames and mates, "agent" the thesis's agent with refinement from them);
            (): none.
        wide_grid: rotations over SO(3) of the "wide" and "agent" rungs (`solver.coarse.uniform_rotations`).
        ladder_seconds: no further rung starts once a step has spent this long [s] (the best pose
            so far stands: the ladder is anytime); 0: no limit.
        seed: seed of the sampling.
    """

    method: str = "refine"
    model: Path = DEFAULT_MODEL
    starts: int = 3
    grid: int = 0
    agent_steps: int = 30
    agent_lookahead: int = 1
    refiner: str = "edges"
    track_renders: int = 12
    refine_renders: int = 120
    finish_renders: int = 30
    polish: int = 3
    depth_samples: int = 800
    clearance_px: float = 2.0
    twin_margin: float = 0.03
    seat_margin_px: float = 0.2
    max_hover: float = 1.5
    max_hover_square: float = 0.5
    mate_reach: float = 0.5
    coaxial: bool = True
    mates: int = 2
    ladder: tuple[str, ...] = ("wide", "agent")
    wide_grid: int = 288
    ladder_seconds: float = 60.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise Sketch2PoseError(choices_message("method", self.method, METHODS))
        if self.refiner not in REFINERS:
            raise Sketch2PoseError(choices_message("refiner", self.refiner, REFINERS))
        if self.track_renders < 2:
            raise Sketch2PoseError(f"SolverConfig.track_renders must be >= 2, got {self.track_renders}")
        if self.agent_lookahead < 1:
            raise Sketch2PoseError(
                f"SolverConfig.agent_lookahead must be >= 1 (1 = the policy alone), got {self.agent_lookahead}"
            )
        if isinstance(self.mates, bool) or not isinstance(self.mates, int) or self.mates < 0:
            raise Sketch2PoseError(f"SolverConfig.mates must be a whole number >= 0 (0: no mate starts), got {self.mates!r}")
        if self.polish < 1 or self.starts < 1:
            raise Sketch2PoseError(f"SolverConfig.starts and .polish must be >= 1, got {self.starts} and {self.polish}")
        if self.refine_renders < 4:
            raise Sketch2PoseError(
                f"SolverConfig.refine_renders must be >= 4 (a quarter goes to each short polish), got {self.refine_renders}"
            )
        ladder = (self.ladder,) if isinstance(self.ladder, str) else tuple(self.ladder)
        object.__setattr__(self, "ladder", ladder)
        for rung in ladder:
            if rung not in RUNGS:
                raise Sketch2PoseError(choices_message("ladder rung", rung, RUNGS))
        if self.ladder_seconds < 0:
            raise Sketch2PoseError(f"SolverConfig.ladder_seconds must be >= 0 (0: no limit), got {self.ladder_seconds}")
        if self.wide_grid < 1:
            raise Sketch2PoseError(f"SolverConfig.wide_grid must be >= 1, got {self.wide_grid}")
        for name in ("twin_margin", "seat_margin_px", "clearance_px", "max_hover", "max_hover_square", "mate_reach"):
            if getattr(self, name) < 0:
                raise Sketch2PoseError(f"SolverConfig.{name} must be >= 0, got {getattr(self, name)}")


@dataclass
class StepResult:
    """What one step of the solve did (units: the problem's)."""

    index: int
    part: str
    group: int | None = None  # the problem file's step (one that adds several parts has a StepResult each)
    subassembly: str = ""  # the sub-assembly whose own step it is ("": a step of the main assembly)
    status: str = "ok"  # "ok" (its drawing explains the sketch), "doubtful" (it does not), "failed"
    error: str | None = None
    agent_steps: int = 0
    renders: int = 0
    distance_px: float = float("nan")
    seconds: float = 0.0
    depth_rule: str = ""
    depth_candidates: int = 0
    depth_uncertainty: float = 0.0
    undetermined: str = ""  # why the drawing does not fix the pose ("": it does)
    depth_from: str = ""  # the placed part whose axis set its depth (an exploded view's rules; "": none)
    evidence: object = None  # solver.evidence.Evidence of the final drawing
    depth_interval: list[float] | None = None  # depths [units, offsets along view_dir] the hidden lines allow (solver.occlusion)
    decisions: list[dict] = field(default_factory=list)  # each rule that ran: solver.decisions.Decision
    rung: str = ""  # the ladder's rung whose pose was taken
    rungs: list[dict] = field(default_factory=list)  # each rung climbed: name, drawings, seconds, explained
    pose: np.ndarray | None = None
    camera: CameraSpec | None = None  # the step's camera (fitted when the file left keys out)
    camera_given: list[str] = field(default_factory=list)  # camera keys the problem file gave
    camera_fitted: list[str] = field(default_factory=list)  # keys fitted to the step's sketch
    camera_read: list[str] = field(default_factory=list)  # keys read off the step's sketch (its image_size)
    camera_fit: dict = field(default_factory=dict)  # roll_deg [deg], residual_px [px], renders, seconds [s]
    sketch_box: tuple[int, int, int, int] | None = None  # crop of the page the sketch shows [page px]
    sketch_scale: float = 1.0  # sketch px per page px (< 1: a large crop read down)


@dataclass
class SolveResult:
    poses: dict[str, np.ndarray]
    steps: list[StepResult] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    camera: CameraSpec | None = None  # the camera used (fitted when the problem gave no scale)
    # Per scope ("": the main assembly; else a sub-assembly): its problem and every pose in its frame.
    scopes: dict = field(default_factory=dict)

    def to_json(self, units: str) -> dict:
        steps = []
        for s in self.steps:
            d = {k: v for k, v in asdict(s).items() if k not in ("pose", "camera", "evidence")}
            d["evidence"] = s.evidence.to_json() if s.evidence is not None else None
            d["camera"] = s.camera.to_dict() if s.camera is not None else None
            if s.camera is not None and s.sketch_scale != 1.0:
                # The same scale in px of the page as read (the crop's own pixels).
                d["camera"]["units_per_page_px"] = float(s.camera.units_per_px * s.sketch_scale)
            steps.append(d)
        return {
            "units": units,
            "parts": {name: pose_to_dict(T) for name, T in self.poses.items()},
            "steps": steps,
            "notes": self.notes,
            "camera": self.camera.to_dict() if self.camera is not None else None,
        }
