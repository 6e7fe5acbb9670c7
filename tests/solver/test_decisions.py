"""solver.decisions: the typed records of a step's decisions."""

import numpy as np
import pytest

from sketch2pose.solver.decisions import CONVENTIONS, DEPTH_KINDS, Decision, Depth


def test_a_depth_knows_its_kind_and_how_well_it_fits():
    T = np.eye(4)
    assert Depth(T, "clean seat", "seat").fit_rank == 0 and Depth(T, "clean seat", "seat").seated
    assert Depth(T, "loose seat", "seat").seated and Depth(T, "loose seat", "seat").fit_rank == 1
    assert Depth(T, "contact", "contact").fit_rank == 2 and not Depth(T, "contact", "contact").seated
    assert set(CONVENTIONS) <= set(DEPTH_KINDS)
    with pytest.raises(ValueError, match="valid choices: clean seat, loose seat"):
        Depth(T, "seat", "a seat")


def test_a_note_adds_to_the_text_and_keeps_the_rest():
    d = Depth(np.eye(4), "contact", "contact", 3, 1.5).noted("; mirror twin rejected")
    assert d.text == "contact; mirror twin rejected" and (d.kind, d.candidates, d.spread) == ("contact", 3, 1.5)
    moved = d.moved(np.diag([1.0, 1.0, 1.0, 1.0]) + np.eye(4) * 0)
    assert moved.text == d.text


def test_a_decision_is_json():
    out = Decision("square turn", True, (0.2, 0.25), "clean seat", "a pose drawing 0.200 px (now 0.250)").to_json()
    assert out == {"rule": "square turn", "changed": True, "distance_px": [0.2, 0.25], "kind": "clean seat",
                   "overrode": "a pose drawing 0.200 px (now 0.250)"}  # fmt: skip
