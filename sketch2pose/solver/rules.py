"""The rules that settle a step's pose after refinement, as objects run in a declared order.

Each `Rule` takes the step's `StepContext` and the `Depth` so far and returns the next one; the
step runs `RULES` in order (`settle`), each where it `applies`, and records a `Decision` per rule
that ran. The priors (seats before shape, square turns, exploded views, mirror twins by fit)
break ties among poses that draw about as well; `DrawingFirst`, last, enforces that: where the
priors' pose does not explain the sketch (`solver.evidence`) and the best-drawn pose, its depth
by contact alone, does, the best-drawn pose is kept. A new rule is one class and one line in RULES.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import shifted
from sketch2pose.solver.config import SolverConfig
from sketch2pose.solver.decisions import Decision, Depth
from sketch2pose.solver.depth import UNDETERMINED_DEPTH, choose_twin, mirror_twins, prefer_seated, settle_depth
from sketch2pose.solver.hover import axis_line, hover_seat, part_axis
from sketch2pose.solver.occlusion import OFF_SQUARE_DEG, TIE, DepthInterval, depth_interval, off_square_deg
from sketch2pose.solver.refine import best_equivalent, finish, refine
from sketch2pose.solver.scoring import Scorer
from sketch2pose.solver.square import prefer_aligned, prefer_square

OFF_SQUARE = "off square to the placed parts"  # the note where a part rests on no contact


@dataclass
class StepContext:
    """What the rules of one step share.

    Attributes:
        scorer: the step's drawings and their distance to the sketch.
        part: the added part; placed: (part, T_world_part) of the parts placed before.
        cam: the step's camera; cfg: the solver's settings.
        aligned: orientations square to the placed parts' principal axes (`coarse.principal_alignments`).
        R_principal: the world's and the placed parts' principal axes (rotations).
        d_best: the best candidate's drawing distance after refinement [px].
        alternatives: the other candidates (distance [px], T), for the seat rule.
        square: orientations square to the product: `aligned` and the quarter turns of the
            world's and the known parts' frames (a part in them may rest on a contact).
        reference: the best-drawn pose with its depth by contact alone (set by the first rule).
        interval: the depths the hidden lines allow (set by `RestInterval`).
    """

    scorer: Scorer
    part: object
    placed: list
    cam: CameraSpec
    cfg: SolverConfig
    aligned: np.ndarray
    R_principal: list
    d_best: float
    alternatives: list = field(default_factory=list)
    square: np.ndarray | None = None
    reference: Depth | None = None
    interval: DepthInterval | None = None

    @property
    def refines(self) -> bool:
        return self.cfg.method != "agent"


class Rule:
    """A rule of the step: `applies` says where it runs; calling it returns the next `Depth`."""

    name = "rule"

    def applies(self, ctx: StepContext, depth: Depth) -> bool:
        return True

    def __call__(self, ctx: StepContext, depth: Depth) -> Depth:
        raise NotImplementedError


@dataclass(frozen=True)
class SettleDepth(Rule):
    """Depth along the view by seats, contacts and hidden lines (`depth.settle_depth`); with
    `hover`, exploded views too (a convention, flagged where it decides)."""

    hover: bool = False

    @property
    def name(self) -> str:
        return "depth with exploded views" if self.hover else "depth"

    def applies(self, ctx, depth):
        return not self.hover or (ctx.refines and bool(ctx.placed))

    def __call__(self, ctx, depth):
        out = settle_depth(ctx.scorer, depth.T, ctx.part, ctx.placed, ctx.cam, ctx.cfg, hover=self.hover)
        if ctx.reference is None:
            ctx.reference = out
        return out


class SeatBeforeShape(Rule):
    """Among poses that draw about as well, the one that seats (`depth.prefer_seated`)."""

    name = "seat before shape"

    def applies(self, ctx, depth):
        return ctx.refines and bool(ctx.placed) and depth.kind != "clean seat"

    def __call__(self, ctx, depth):
        return prefer_seated(ctx.scorer, ctx.d_best, depth, ctx.alternatives, ctx.part, ctx.placed, ctx.cam, ctx.cfg)


class SquareToAxes(Rule):
    """A part whose depth is open, turned square to a placed part or onto its axis (`square.prefer_aligned`)."""

    name = "square to the placed parts' axes"

    def applies(self, ctx, depth):
        return ctx.refines and bool(ctx.placed) and depth.kind != "clean seat"

    def __call__(self, ctx, depth):
        return prefer_aligned(ctx.scorer, depth, ctx.part, ctx.placed, ctx.cam, ctx.cfg, ctx.aligned)


class PolishAtDepth(Rule):
    """The depth changes which lines are hidden, and so the in-plane optimum: a polish at the
    settled depth, then the finish (`refine.finish`) from the symmetric turn that draws best."""

    name = "polish at depth"

    def applies(self, ctx, depth):
        return ctx.refines

    def __call__(self, ctx, depth):
        T = depth.T
        if ctx.placed:
            _, T = refine(ctx.scorer, T, ctx.part, ctx.cam, ctx.cfg, 0.5)
        _, T = finish(ctx.scorer, best_equivalent(ctx.scorer, T, ctx.part), ctx.part, ctx.cam, ctx.cfg)
        return depth.moved(T)


class SquareTurn(Rule):
    """A pose a few degrees off square with the placed parts, turned square (`square.prefer_square`)."""

    name = "square turn"

    def applies(self, ctx, depth):
        return ctx.refines and bool(ctx.placed)

    def __call__(self, ctx, depth):
        return prefer_square(ctx.scorer, depth, ctx.part, ctx.placed, ctx.cam, ctx.cfg, ctx.R_principal)


class ExplodedSeat(Rule):
    """A square part settled on a contact that is no seat may be drawn hovering off its seat
    along one of the product's axes (an exploded view of a block over its pocket):
    where such a seat exists within `max_hover_square` and its hidden lines draw as well, the hover is
    taken, and named, with the contact's depth as its doubt: the drawing cannot tell the two apart."""

    name = "exploded seat"

    def applies(self, ctx, depth):
        return (
            ctx.refines
            and bool(ctx.placed)
            and ctx.cfg.max_hover_square > 0
            and depth.kind == "contact"
            and off_square_deg(depth.T, ctx.part, ctx.square) <= OFF_SQUARE_DEG
        )

    def __call__(self, ctx, depth):
        s, part, cfg = ctx.scorer, ctx.part, ctx.cfg
        v = np.asarray(ctx.cam.view_dir, float)
        clearance = cfg.clearance_px * ctx.cam.units_per_px
        reach = part.size + max(p.size for p, _ in ctx.placed)
        mismatch = s.line_type_mismatch(depth.T)
        directions = {tuple(np.round(R[:, i], 6)) for R in ctx.R_principal for i in range(3)}
        if part_axis(part) is not None:
            directions.add(tuple(np.round(axis_line(part, depth.T)[1], 6)))
        best = hover_seat(part, depth.T, ctx.placed, v, sorted(directions), reach, cfg.max_hover_square * part.size,
                          max(clearance, 0.02 * part.size), clearance, cfg.depth_samples, cfg.seed)  # fmt: skip
        if best is None or abs(best.t) <= UNDETERMINED_DEPTH * part.size:
            return depth
        T_h = shifted(depth.T, best.t * v)
        if s.line_type_mismatch(T_h) > mismatch + TIE:
            return depth  # the hidden lines tell the hover from the contact: the contact stands
        text = (
            f"hovering {abs(best.s):.1f} {part.units} off a clean seat along a product axis (an exploded view; "
            f"or resting on a contact {abs(best.t):.1f} {part.units} along the view)"
        )
        return Depth(T_h, "hovering", text, 2, abs(best.t))


class MirrorTwins(Rule):
    """A mirror twin draws the same wireframe; its hidden lines, at its own depth, decide (`depth.choose_twin`)."""

    name = "mirror twins"

    def applies(self, ctx, depth):
        return bool(ctx.placed)

    def __call__(self, ctx, depth):
        s = ctx.scorer
        twins = mirror_twins(depth.T, ctx.part, np.asarray(ctx.cam.view_dir))
        if not twins:
            return depth
        options = [(s.line_type_mismatch(depth.T), depth, False)]
        mismatch = [s.line_type_mismatch(Tw) for Tw in twins]
        lowest = min([options[0][0], *mismatch])
        for Tw, m in zip(twins, mismatch):
            # A twin whose hidden lines are worse than the best by over the margin can be neither
            # chosen nor tied (`choose_twin`): its depth is not worth settling (a hover scan costs
            # seconds), and leaving it out changes nothing.
            if m > lowest + ctx.cfg.twin_margin:
                continue
            # A twin hovering off a seat cannot outrank the pose's own seat: searched only where it has none.
            tw = settle_depth(s, Tw, ctx.part, ctx.placed, ctx.cam, ctx.cfg, hover=not depth.seated)
            options.append((m, tw, True))
        chosen, was_twin, why = choose_twin(options, ctx.cfg.twin_margin)
        if not s.evidence_hidden and why == "hidden lines":
            why = "line types, the sketch drawing no hidden lines (twins without hidden lines draw alike)"
        return chosen.noted(f"; mirror twin {'chosen' if was_twin else 'rejected'} by {why} ({len(twins)} twin(s))")


class RestInterval(Rule):
    """A part neither seated cleanly nor square to the placed parts rests on no contact: its
    depth is what the hidden lines allow (`occlusion.depth_interval`), a doubt where that is wide."""

    name = "rest"

    def applies(self, ctx, depth):
        # An axis (coaxial, hovering) already fixes the depth or names its convention.
        return bool(ctx.placed) and depth.kind not in ("clean seat", "coaxial", "crossing", "hovering")

    def __call__(self, ctx, depth):
        square = ctx.aligned if ctx.square is None else ctx.square
        iv = depth_interval(ctx.scorer, depth.T, ctx.part, ctx.placed, ctx.cam, ctx.cfg, square)
        ctx.interval = iv
        wide = iv.width > UNDETERMINED_DEPTH * ctx.part.size or iv.better is not None
        if iv.off_square_deg <= OFF_SQUARE_DEG or not wide:
            return depth
        note = (
            f"; {OFF_SQUARE} ({iv.off_square_deg:.1f} deg): the hidden lines allow {iv.lo:+.1f} to {iv.hi:+.1f} {ctx.part.units}"
        )
        note += f", draw best at {iv.better:+.1f}" if iv.better is not None else ""
        spread = max(depth.spread, iv.width, abs(iv.better or 0.0))
        return Depth(depth.T, depth.kind, depth.text + note, depth.candidates, spread, depth.partner)


class DrawingFirst(Rule):
    """Priors break ties only: where the pose the priors chose does not explain the sketch and
    the best-drawn pose (finished, its depth by seats and contacts alone) does, that one is kept."""

    name = "drawing first"

    def applies(self, ctx, depth):
        return ctx.refines and bool(ctx.placed) and ctx.reference is not None

    def __call__(self, ctx, depth):
        s = ctx.scorer
        if s.evidence(depth.T).explained or np.allclose(depth.T, ctx.reference.T):
            return depth
        _, T = finish(s, best_equivalent(s, ctx.reference.T, ctx.part), ctx.part, ctx.cam, ctx.cfg)
        drawn = settle_depth(s, T, ctx.part, ctx.placed, ctx.cam, ctx.cfg)
        if not s.evidence(drawn.T).explained:
            return depth
        return drawn.noted("; the best-drawn pose kept: the priors' pose did not explain the sketch")


RULES: tuple[Rule, ...] = (
    SettleDepth(),
    SeatBeforeShape(),
    SquareToAxes(),
    PolishAtDepth(),
    SettleDepth(hover=True),
    SquareTurn(),
    ExplodedSeat(),
    MirrorTwins(),
    RestInterval(),
    DrawingFirst(),
)


def settle(ctx: StepContext, T: np.ndarray, rules: tuple[Rule, ...] = RULES) -> tuple[Depth, list[Decision]]:
    """Run `rules` in order from the refined pose T: the settled `Depth` and a `Decision` for
    each rule that ran (distances drawn only where a rule moved the pose)."""
    depth, decisions = Depth(T, "first", "", 0, float("inf")), []
    for rule in rules:
        if not rule.applies(ctx, depth):
            continue
        out = rule(ctx, depth)
        changed = not np.allclose(out.T, depth.T)
        d = (ctx.scorer(depth.T), ctx.scorer(out.T)) if changed and depth.text else (np.nan, np.nan)
        overrode = f"a pose drawing {d[0]:.3f} px (now {d[1]:.3f})" if changed and d[1] > d[0] else ""
        decisions.append(Decision(rule.name, changed, d, out.kind, overrode))
        depth = out
    return depth, decisions
