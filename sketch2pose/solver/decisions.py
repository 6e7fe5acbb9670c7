"""The solver's decisions as typed records: a settled depth (`Depth`) and what each rule did (`Decision`).

`Depth.kind` says which rule decided the depth, in code; `Depth.text` is the same as a person reads
it (the step's `depth_rule`, written from the records, never parsed back).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

# Which rule settled a depth, from the best fit to the placed parts to none (`Depth.fit_rank`).
DEPTH_KINDS = {
    "clean seat": 0,  # fits into a placed part, free of penetration
    "loose seat": 1,  # a seat with overlap left (a pose a fraction of a degree off)
    "hovering": 1,  # off a seat along the part's axis: an exploded view (a convention)
    "coaxial": 1,  # on a placed part's axis: an exploded view (a convention)
    "crossing": 1,  # tilted, its axis through a placed part's it fits: on its way in (a convention)
    "contact": 2,  # touching a placed part
    "hidden lines": 3,  # no contact within reach: the hidden lines alone
    "first": 3,  # the first part: nothing to rest on
}
CONVENTIONS = {
    "coaxial": "the exploded-view rule (on a placed part's axis)",
    "hovering": "the exploded-view rule (off a seat along its axis)",
    "crossing": "the exploded-view rule (tilted, its axis through the hole it fits)",
}


@dataclass(frozen=True)
class Depth:
    """A pose with its depth along the view settled.

    Attributes:
        T: the pose (4 x 4, T_world_part).
        kind: the rule that decided the depth (a key of DEPTH_KINDS).
        text: the rule and every later note, as a person reads it.
        candidates: the depths the rule chose among.
        spread: the spread of the depths the hidden lines could not tell apart [units] (inf: the first part).
        partner: the placed part whose axis set the depth (the exploded-view rules; "": none named).
    """

    T: np.ndarray
    kind: str
    text: str
    candidates: int = 1
    spread: float = 0.0
    partner: str = ""

    def __post_init__(self) -> None:
        if self.kind not in DEPTH_KINDS:
            raise ValueError(f"unknown depth kind {self.kind!r}; valid choices: {', '.join(DEPTH_KINDS)}")

    @property
    def seated(self) -> bool:
        return self.kind in ("clean seat", "loose seat")

    @property
    def fit_rank(self) -> int:
        """How well the depth fits the placed parts: 0 a clean seat, 1 a seat with overlap left,
        hovered off one along the axis, or on a placed part's axis, 2 a contact, 3 neither."""
        return DEPTH_KINDS[self.kind]

    def noted(self, note: str) -> Depth:
        """The same depth with `note` added to its text."""
        return replace(self, text=self.text + note)

    def moved(self, T: np.ndarray) -> Depth:
        return replace(self, T=T)


@dataclass(frozen=True)
class Decision:
    """What one rule of a step did, in the order the rules ran (`StepResult.decisions`).

    Attributes:
        rule: the rule's name.
        changed: whether it moved the pose.
        distance_px: the drawing distance [px] before and after it.
        kind: the depth kind after it.
        overrode: what it replaced where it moved the pose to one that draws worse ("": none).
    """

    rule: str
    changed: bool
    distance_px: tuple[float, float]
    kind: str
    overrode: str = ""

    def to_json(self) -> dict:
        return {
            "rule": self.rule,
            "changed": self.changed,
            "distance_px": [float(x) for x in self.distance_px],
            "kind": self.kind,
            "overrode": self.overrode,
        }
