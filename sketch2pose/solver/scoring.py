"""Scorer: full-size drawings of a step's parts and their distance to the step's sketch."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sketch2pose.drawing.centres import centre_lines
from sketch2pose.drawing.distance import distance_to_lines, moved_part_distance
from sketch2pose.drawing.render import LineRenderer, LineStyle
from sketch2pose.drawing.scene import Scene
from sketch2pose.drawing.shift_search import ShiftSearch, shift_step
from sketch2pose.drawing.sketch import canonical_lines, despeckle, skeleton, split_dashed
from sketch2pose.solver.evidence import Evidence, evidence, line_width, noise_floor, with_parts_to_come


def unexplained_px(width: float) -> float:
    """How far [px] a sketch's centre line must lie from every placed part's for no placed part to
    explain it, for lines `width` px wide: 0.75 w, at least 1.5 px (a redrawn line moves by up to
    a pixel)."""
    return max(1.5, 0.75 * width)


HIDDEN_PX_MIN = 20  # the placed parts' hidden lines must be this long [px] to tell whether the sketch draws any
HIDDEN_FOUND = 0.5  # a sketch in which less of them than this is found draws no hidden lines
# A step adding several parts: the sketch's lines farther than this from the moved part's drawing
# count this much wherever it is [px] (the parts still to come are not its to explain).
PENDING_REVERSE_CAP_PX = 6.0


class Scorer:
    """Full-size drawings of the step's parts and their distance to the step's sketch.

    `Scorer.observer`, when set (a benchmark's accuracy-against-drawings curves), is called as
    observer(scorer, distance, T) after every distance computed, in the order the solver asks.
    """

    observer = None

    def __init__(
        self, scene: Scene, placed: list[str], moved: str, sketch_lines: np.ndarray, raw_lines: np.ndarray | None = None,
        hidden_lines: bool | None = None,
    ) -> None:  # fmt: skip
        """hidden_lines: whether the sketch draws hidden lines (the problem's `style`); None:
        told from the placed parts' hidden lines, found in the sketch or not."""
        self.scene, self.moved = scene, moved
        self.renderer = LineRenderer(scene)
        self.renders = 0
        self.pending = 0  # parts of the same step still to come: drawn in the sketch, not yet placed (`expect`)
        self.reverse_cap: float | None = None
        self.agent_drawings = 0  # the agent's own drawings for this step (its environment's), for the record
        self.on_score = Scorer.observer
        names = [*placed, moved]
        scene.set_visible(placed)
        width = LineStyle.for_image(sketch_lines.shape[0]).visible_width_px
        placed_lines = np.zeros_like(sketch_lines)
        if placed:
            placed_lines = canonical_lines(self.renderer.draw(parts=placed).lines, width)[0]
        placed_dt = distance_to_lines(placed_lines)
        self.placed_dt = placed_dt if placed else None
        scene.set_visible(names)
        self.names = names
        self.width = width
        self.sketch = sketch_lines
        self.sketch_dt = distance_to_lines(sketch_lines)
        self.index = [p.name for p in scene.parts].index(moved)
        centre = skeleton(sketch_lines)
        self.sketch_centre = centre
        style = LineStyle.for_image(sketch_lines.shape[0])
        # The sketch's own line width (as read, before redrawing): a thick-lined scan widens the band.
        measured = line_width(raw_lines) if raw_lines is not None else float(width)
        self.floor = noise_floor(centre, skeleton(placed_lines) if placed else None, measured, style.dash_off_px)
        # The evidence compares like with like: where the sketch lacks the placed parts' hidden
        # lines (many manuals draw none), the evidence draws without them.
        self.evidence_hidden = hidden_lines is not False
        self.placed_centre: np.ndarray | None = None
        if placed:
            seen = canonical_lines(self.renderer.draw(parts=placed, hidden=False).lines, width)[0]
            hidden_only = skeleton(placed_lines) & (distance_to_lines(seen) > width)
            if hidden_lines is None and hidden_only.sum() >= HIDDEN_PX_MIN:
                found = float((distance_to_lines(centre)[hidden_only] <= self.floor.tolerance_px).mean())
                self.evidence_hidden = found >= HIDDEN_FOUND
            if not self.evidence_hidden:
                # A sketch without hidden lines is matched by drawings without them, everywhere:
                # the placed parts' hidden lines explain none of its lines, the moved part's are
                # not missing from it.
                self.floor = noise_floor(centre, skeleton(seen), measured, style.dash_off_px)
                placed_lines = seen
                self.placed_dt = placed_dt = distance_to_lines(placed_lines)
            self.placed_centre = skeleton(placed_lines)
        self.hidden = self.evidence_hidden  # what every drawing of the step draws
        scene.set_visible(names)
        # The lines no placed part explains, told apart on centre lines: a part's line a few
        # pixels beside a placed one (a bearing's rim beside its bore's) is its own, where the
        # lines' widths would merge the two.
        placed_centre_dt = distance_to_lines(skeleton(placed_lines)) if placed else placed_dt
        own = centre & (placed_centre_dt > unexplained_px(width))
        self.residual = sketch_lines & (distance_to_lines(own) <= 0.5 * width)
        self.solid, self.dashed = split_dashed(centre)
        self.dt_solid, self.dt_dashed = distance_to_lines(self.solid), distance_to_lines(self.dashed)
        # Where the sketch's lines run to a fraction of a pixel, for edge tracking (the lines as
        # read when given: the canonical redrawing moves them by up to a pixel).
        self.centres = centre_lines(centre, centre if raw_lines is None else raw_lines, width)
        r, c = self.centres.pixels.T
        self.unexplained = self.centres.subset(placed_centre_dt[r, c] > unexplained_px(width))
        self._search: ShiftSearch | None = None
        self._scores: dict[bytes, float] = {}
        self._evidence: dict = {}  # the last pose's evidence

    def expect(self, pending: int) -> None:
        """`pending` more parts of this step are in the sketch: their lines left unexplained are
        neither held against a pose (the distance's sketch-to-drawing term capped at
        PENDING_REVERSE_CAP_PX) nor against the evidence (`with_parts_to_come`)."""
        self.pending = int(pending)
        self.reverse_cap = PENDING_REVERSE_CAP_PX if pending else None
        self._search, self._scores, self._evidence = None, {}, {}

    @property
    def shift_search(self) -> ShiftSearch:
        """The step's `ShiftSearch` (the moved part's lines slid over the sketch), made once."""
        if self._search is None:
            step = shift_step(self.sketch.shape)
            self._search = ShiftSearch(self.sketch_dt, self.residual, self.placed_dt, step=step, reverse_cap=self.reverse_cap)
        return self._search

    def draw(self, T: np.ndarray):
        self.renders += 1
        return self.renderer.draw({self.moved: T}, parts=self.names, owners=True, hidden=self.hidden)

    def draw_alone(self, T: np.ndarray) -> np.ndarray:
        """The moved part's canonical lines at T, drawn without the placed parts."""
        self.renders += 1
        return canonical_lines(self.renderer.draw({self.moved: T}, parts=[self.moved], hidden=self.hidden).lines, self.width)[0]

    def canonical(self, d) -> tuple[np.ndarray, np.ndarray]:
        """(all lines, the moved part's lines) of a drawing in the sketch's canonical form
        (centre lines redrawn at one width, as `load_sketch` does): like is compared with like,
        so the true pose scores 0 on our own drawings, where the raw render's 1-px hidden and 2-px
        visible lines leave a bias that grows with line density (a small gear's teeth)."""
        lines = canonical_lines(d.lines, self.width)[0]
        moved = canonical_lines(d.lines & (d.owners == self.index), self.width)[0] & lines
        return lines, moved

    def score(self, d, T: np.ndarray | None = None) -> float:
        """`moved_part_distance` of a drawing (made at T) to the sketch [px]."""
        distance = moved_part_distance(self.sketch_dt, self.residual, *self.canonical(d), reverse_cap=self.reverse_cap)
        if self.on_score is not None and T is not None:
            self.on_score(self, distance, T)
        return distance

    def __call__(self, T: np.ndarray) -> float:
        # The step's scene is fixed, so a pose drawn before scores the same: asked again (a
        # rule's record of what it changed), it costs no drawing.
        key = np.asarray(T, float).tobytes()
        if key not in self._scores:
            if len(self._scores) >= 256:
                self._scores.clear()
            self._scores[key] = self.score(self.draw(T), T)
        return self._scores[key]

    def evidence(self, T: np.ndarray) -> Evidence:
        """`solver.evidence.evidence` of the drawing at T: the step's parts against the sketch,
        both ways, within the sketch's noise floor (hidden lines drawn where the sketch has them:
        `evidence_hidden`)."""
        # Asked of the same pose twice (the drawing-first rule, then the step's record): drawn once.
        key = np.asarray(T, float).tobytes()
        if key not in self._evidence:
            self.renders += 1
            d = self.renderer.draw({self.moved: T}, parts=self.names, owners=True, hidden=self.evidence_hidden)
            lines, moved = self.canonical(d)
            ev = evidence(self.sketch_centre, skeleton(lines), skeleton(moved), self.floor, self.placed_centre)
            if self.pending:
                ev = with_parts_to_come(ev, self.pending)
            self._evidence = {key: replace(ev, hidden_lines=self.evidence_hidden)}
        return self._evidence[key]

    def line_type_mismatch(self, T: np.ndarray) -> float:
        """Disagreement of line types between the drawing at T and the sketch, both split into
        solid and dashed the same way (`split_dashed` on their centre lines, so that the split's
        own errors, such as dashes merged into a solid line they touch, cancel): over the centre
        pixels of either within 3 px of the other, the fraction whose nearest line in the other
        is of the other type. The hidden-line evidence that settles depth and mirror twins.
        The drawing takes the sketch's own path first (specks dropped, lines redrawn at one
        width, as `load_sketch` does): redrawn, a dash one pixel from a solid line joins it, and
        a raw render compared with the redrawn sketch put the gear-and-shaft's true depth behind
        a wrong one (0.018 against 0.003)."""
        d = self.draw(T)
        redrawn = canonical_lines(despeckle(d.lines), self.width)[0]
        solid, dashed = split_dashed(skeleton(redrawn))
        dt_solid, dt_dashed = distance_to_lines(solid), distance_to_lines(dashed)
        bad = total = 0
        for (s_mine, d_mine), (dt_s, dt_d) in (
            ((solid, dashed), (self.dt_solid, self.dt_dashed)),
            ((self.solid, self.dashed), (dt_solid, dt_dashed)),
        ):
            near = np.minimum(dt_s, dt_d) <= 3.0
            to_dash = dt_d < dt_s
            bad += int((s_mine & near & to_dash).sum() + (d_mine & near & ~to_dash).sum())
            total += int(((s_mine | d_mine) & near).sum())
        return float(bad / max(total, 1))
