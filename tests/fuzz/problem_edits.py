"""Targeted bad values for the problem family: one table per section of a problem file (camera,
parts and their symmetries, steps, top-level keys), each entry an `Edit` of the sample problem.

Each edit changes one thing, so that a failing case's label is its minimal reproduction. An edit's
expect_error is True where the problem is surely bad (success would mean it was accepted
unchecked), None where a loader may fairly accept it (a string "224" for a number, a key dropped
that has a default), False where it is valid. Kept apart from tests/fuzz/problems.py, which draws
from these tables, because the tables alone are most of the family's size.
"""

from __future__ import annotations

import copy
from collections.abc import Callable

from tests.fuzz.documents import RAW_VALUES, Edit, custom_edit, drop_edit, put_at, set_edit


def _camera_edits() -> list[Edit]:
    c = ("camera",)

    def copy_axis(src: str) -> Callable[[dict], None]:
        return lambda doc: put_at(doc, (*c, "view_dir"), list(doc["camera"][src]))

    def flip(key: str) -> Callable[[dict], None]:
        return lambda doc: put_at(doc, (*c, key), [-x for x in doc["camera"][key]])

    def scale(key: str, s: float) -> Callable[[dict], None]:
        return lambda doc: put_at(doc, (*c, key), [s * x for x in doc["camera"][key]])

    edits = [
        set_edit(*c, "view_dir", value=[0.0, 0.0, 0.0]),
        custom_edit("camera.view_dir = screen_right (parallel to a screen axis)", copy_axis("screen_right")),
        custom_edit("camera.view_dir = screen_up (parallel to a screen axis)", copy_axis("screen_up")),
        custom_edit("camera.view_dir flipped (left-handed axes)", flip("view_dir")),
        custom_edit("camera.screen_up flipped (left-handed axes)", flip("screen_up")),
        custom_edit("camera.view_dir scaled by 2 (not a unit vector)", scale("view_dir", 2.0)),
        custom_edit("camera.screen_right scaled by 1e308", scale("screen_right", 1e308)),
        set_edit(*c, "view_dir", value=[float("nan"), 0.0, 0.0]),
        set_edit(*c, "view_dir", value="iso"),
        set_edit(*c, "view_dir", value=[1.0, 1.0]),
        set_edit(*c, "view_dir", value=[[0.577, 0.577, 0.577]]),
        set_edit(*c, "view_dir", value={"x": 1}),
        set_edit(*c, "view_dir", value=[RAW_VALUES[2], 0, 0]),
        set_edit(*c, "screen_right", value=None),
        set_edit(*c, "image_size", value=[224.5, 224], expect=None),
        set_edit(*c, "image_size", value=[-224, 224]),
        set_edit(*c, "image_size", value=[0, 0]),
        set_edit(*c, "image_size", value=[10**9, 10**9]),
        set_edit(*c, "image_size", value=[1e308, 224]),
        set_edit(*c, "image_size", value=[float("inf"), 224]),
        set_edit(*c, "image_size", value=[float("nan"), 224]),
        set_edit(*c, "image_size", value=["224", "224"], expect=None),
        set_edit(*c, "image_size", value=["a", "b"]),
        set_edit(*c, "image_size", value=[None, None]),
        set_edit(*c, "image_size", value=[[224], [224]]),
        set_edit(*c, "image_size", value=224),
        set_edit(*c, "image_size", value="224x224"),
        set_edit(*c, "image_size", value=[224]),
        set_edit(*c, "image_size", value=[224, 224, 3]),
        set_edit(*c, "image_size", value=[True, True]),
        set_edit(*c, "image_size", value={"w": 224, "h": 224}),
        set_edit(*c, "image_size", value=[RAW_VALUES[0], 224]),
        set_edit(*c, "image_size", value=[RAW_VALUES[2], 224]),
        set_edit(*c, "image_size", value=[4096, 4096], expect=None),
        set_edit(*c, "units_per_px", value=1e-12),
        set_edit(*c, "units_per_px", value=1e-300),
        set_edit(*c, "units_per_px", value=1e-4, expect=None),
        set_edit(*c, "units_per_px", value=0),
        set_edit(*c, "units_per_px", value=-0.7),
        set_edit(*c, "units_per_px", value="0.7", expect=None),
        set_edit(*c, "units_per_px", value="abc"),
        set_edit(*c, "units_per_px", value=True),
        set_edit(*c, "units_per_px", value=None),
        set_edit(*c, "units_per_px", value=float("nan")),
        set_edit(*c, "units_per_px", value=float("inf")),
        set_edit(*c, "units_per_px", value=1e308, expect=None),
        set_edit(*c, "units_per_px", value=[0.7]),
        set_edit(*c, "units_per_px", value=RAW_VALUES[2]),
        set_edit(*c, "center_world", value=[1e308, 1e308, 1e308], expect=None),
        set_edit(*c, "center_world", value=[-1e308, 1e308, 0.0], expect=None),
        set_edit(*c, "center_world", value=[1e30, 0.0, 0.0], expect=None),
        set_edit(*c, "center_world", value=[float("nan"), 0.0, 0.0]),
        set_edit(*c, "center_world", value=[0.0, 0.0]),
        set_edit(*c, "center_world", value="origin"),
        set_edit(*c, "center_world", value=None),
        set_edit(*c, "center_world", value=[RAW_VALUES[0], 0, 0]),
        set_edit(*c, "projection", value="perspective"),
        set_edit(*c, "projection", value=None),
        set_edit(*c, "projection", value=5),
        set_edit(*c, "projection", value=["orthographic"]),
        set_edit(*c, "projection", value={"kind": "orthographic"}),
        set_edit("camera", value=[]),
        set_edit("camera", value="iso"),
        set_edit("camera", value=None),
        set_edit("camera", value=5),
        drop_edit(*c, "image_size", expect=None),  # then the sketch's own size
        drop_edit(*c, "view_dir"),
        drop_edit(*c, "screen_up"),
        drop_edit(*c, "units_per_px", expect=None),
        drop_edit(*c, "center_world", expect=None),
        set_edit(*c, "unknown_key", value=1, expect=None),
    ]
    return edits


SYMMETRY_BAD = (
    {"kind": "bogus"},
    {"kind": "nfold"},
    {"kind": "nfold", "n": 2.5},
    {"kind": "nfold", "n": "4"},
    {"kind": "nfold", "n": -3},
    {"kind": "nfold", "n": 1e308},
    {"kind": "nfold", "n": float("nan")},
    {"kind": "nfold", "n": float("inf")},
    {"kind": "nfold", "n": None},
    {"kind": "nfold", "n": [4]},
    {"kind": "nfold", "n": 10**30},
    {"kind": "continuous", "axis": [0, 0, 0]},
    {"kind": "continuous", "axis": [float("nan"), 0, 0]},
    {"kind": "continuous", "axis": "z"},
    {"kind": "continuous", "axis": [1, 2]},
    {"kind": "continuous", "axis": None},
    {"kind": "continuous", "axis": 5},
    {"kind": "continuous", "axis": [1e308, 1e308, 1e308]},
    {"kind": "continuous", "origin": [1, 2]},
    {"kind": "continuous", "origin": "o"},
    {"kind": "continuous", "origin": [float("nan"), 0, 0]},
    {"kind": "continuous", "origin": None},
    {"kind": "continuous", "origin": 5},
    {"kind": "continuous", "extra": 1},
    {"kind": None},
    {"kind": ["nfold"]},
    {"kind": {"nfold": 2}},
    "nfold",
    "continuous",
    5,
    [],
    ["none"],
    True,
)


def _part_edits() -> list[Edit]:
    edits: list[Edit] = []
    for k in (0, 1):
        p = ("parts", k)
        edits += [set_edit(*p, "symmetry", value=s) for s in SYMMETRY_BAD]
        edits += [
            set_edit(*p, "symmetry", value={}, expect=False),
            set_edit(*p, "symmetry", value={"axis": [0, 0, 1]}, expect=None),
            set_edit(*p, "name", value=5, expect=None),
            set_edit(*p, "name", value=None, expect=None),
            set_edit(*p, "name", value=[1], expect=None),
            set_edit(*p, "name", value={}, expect=None),
            set_edit(*p, "name", value="", expect=None),
            set_edit(*p, "mesh", value=5),
            set_edit(*p, "mesh", value=None),
            set_edit(*p, "mesh", value=[]),
            set_edit(*p, "mesh", value={"file": "x.stl"}),
            set_edit(*p, "mesh", value=""),
            set_edit(*p, "mesh", value="../parts"),
            set_edit(*p, "mesh", value="../parts/nonexistent.stl"),
            set_edit(*p, "mesh", value="../parts/peg.step", expect=None),  # a valid part, maybe the wrong one
            set_edit(*p, "mesh", value="../problems/p.json"),
            set_edit(*p, "mesh", value="/dev/null"),
            set_edit(*p, "mesh", value="../parts/peg.stl\x00.stl"),
            set_edit(*p, "pose", value=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
            set_edit(*p, "pose", value="identity"),
            set_edit(*p, "pose", value=[[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]),
            set_edit(*p, "pose", value=[[1, 0, 0, float("nan")], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
            set_edit(*p, "pose", value=[[1, 0, 0, RAW_VALUES[2]], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]),
            set_edit(*p, "pose", value=[[1, 0, 0, 1e308], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], expect=None),
            set_edit(*p, "pose", value=[["1", 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], expect=None),
            set_edit(*p, "pose", value=[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]),
            set_edit(*p, "pose", value=[[1, 0, 0, 0], [0, 1], [0, 0, 1, 0], [0, 0, 0, 1]]),
            set_edit(*p, "pose", value={"R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}),
            set_edit("parts", k, value=None),
            set_edit("parts", k, value="plate"),
            set_edit("parts", k, value=[]),
            drop_edit(*p, "mesh"),
            drop_edit(*p, "name"),
            set_edit(*p, "solid", value="plate"),  # a mesh holds one body
            set_edit(*p, "solid", value=5),
            set_edit(*p, "tolerance", value=-1.0),
            set_edit(*p, "tolerance", value="fine"),
            set_edit(*p, "tolerance", value=0.01, expect=None),
            set_edit(*p, "unknown", value=[1, 2], expect=None),
        ]
    edits += [
        set_edit("parts", 0, "pose", value=None, label="the base part's pose = null (nothing placed)"),
        custom_edit("both parts named 'plate'", lambda d: put_at(d, ("parts", 1, "name"), "plate")),
        custom_edit("the peg listed twice", lambda d: d["parts"].append(copy.deepcopy(d["parts"][1]))),
        custom_edit(
            "the peg has a pose too (nothing left to find)", lambda d: put_at(d, ("parts", 1, "pose"), d["parts"][0]["pose"])
        ),
        set_edit("parts", value=[]),
        set_edit("parts", value={}),
        set_edit("parts", value="plate"),
        set_edit("parts", value=None),
        set_edit("parts", value=5),
        set_edit("parts", value=[None]),
        set_edit("parts", value=[5]),
        set_edit("parts", value=RAW_VALUES[3]),
    ]
    return edits


def _step_edits() -> list[Edit]:
    s = ("steps", 0)
    return [
        custom_edit("the step added twice (two steps add the peg)", lambda d: d["steps"].append(copy.deepcopy(d["steps"][0]))),
        set_edit(*s, "adds", value="plate"),
        set_edit(*s, "adds", value="nonexistent"),
        set_edit(*s, "adds", value=5),
        set_edit(*s, "adds", value=None),
        set_edit(*s, "adds", value=[]),
        set_edit(*s, "adds", value=["peg"]),
        set_edit(*s, "adds", value={"peg": 1}),
        set_edit(*s, "sketch", value=5),
        set_edit(*s, "sketch", value=None),
        set_edit(*s, "sketch", value=[]),
        set_edit(*s, "sketch", value=""),
        set_edit(*s, "sketch", value="../sketches"),
        set_edit(*s, "sketch", value="../sketches/nonexistent.png"),
        set_edit(*s, "sketch", value="../parts/peg.stl"),
        set_edit(*s, "sketch", value="../problems/p.json"),
        set_edit(*s, "sketch", value="../parts/peg.stl\x00.png"),
        set_edit("steps", 0, value=None),
        set_edit("steps", 0, value=[]),
        set_edit("steps", 0, value="peg"),
        set_edit("steps", 0, value={}),
        drop_edit(*s, "adds"),
        drop_edit(*s, "sketch"),
        set_edit("steps", value=[]),
        set_edit("steps", value={}),
        set_edit("steps", value=None),
        set_edit("steps", value="x"),
        set_edit("steps", value=5),
        set_edit("steps", value=RAW_VALUES[3]),
        set_edit(*s, "extra", value=True, expect=None),
        set_edit(*s, "crop", value=[0, 0, 10]),
        set_edit(*s, "crop", value=[100, 100, 50, 50]),
        set_edit(*s, "crop", value=[0, 0, 100000, 100000]),
        set_edit(*s, "crop", value=[0.5, 0, 100, 100]),
        set_edit(*s, "crop", value="all"),
        set_edit(*s, "page", value=2),
        set_edit(*s, "page", value=0),
        set_edit(*s, "page", value="1"),
        set_edit(*s, "dpi", value=10),
        set_edit(*s, "dpi", value=float("nan")),
        set_edit(*s, "dpi", value=300, expect=None),
    ]


def _top_edits() -> list[Edit]:
    return [
        *[set_edit("units", value=v) for v in ("cm", "MM", "", None, 5, [], {}, ["mm"], 1e308, RAW_VALUES[2])],
        set_edit("units", value="m", expect=None),
        *[drop_edit(k) for k in ("units", "camera", "parts", "steps")],
        set_edit("extra", value={"a": [1, 2]}, expect=False),
        set_edit("base_sketch", value=5, expect=False),
    ]


PROBLEM_EDITS = _camera_edits() + _part_edits() + _step_edits() + _top_edits()
