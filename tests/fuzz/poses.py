"""The poses family: the --poses file of `render`, which must refuse it or draw the poses: matrices
of the wrong shape, not rigid (scaled, sheared, reflected), non-finite or far out of view; unknown
or missing part names, wrong structure, broken encodings, folders and missing files.

Built around the sample's truth poses (tests/data/freecad_sample, goal_01.truth.json); a
rotation off by 1e-6 must pass and one off by 1e-3 must not, the tolerance between them.
"""

from __future__ import annotations

import copy
import json
from typing import Any

from hypothesis import strategies as st

from tests.fuzz.case import ROOT, Case, make_case
from tests.fuzz.documents import DEEP, RAW_VALUES, encode, mutated
from tests.fuzz.inputs import SAMPLE, render_argv, sample_files

I4 = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]


def _with(entry: tuple[int, int], value: Any, base: list | None = None) -> list:
    m = copy.deepcopy(base or I4)
    m[entry[0]][entry[1]] = value
    return m


POSE_VALUES: tuple[tuple[str, Any, bool | None], ...] = (
    ("3x3 identity", [[1, 0, 0], [0, 1, 0], [0, 0, 1]], True),
    ("4x5", [[*r, 0] for r in I4], True),
    ("16 numbers flat", [x for row in I4 for x in row], True),
    ("1x4x4", [I4], True),
    ("ragged rows", [I4[0], I4[1][:2], I4[2], I4[3]], True),
    ("scaled by 2", [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]], True),
    ("sheared", _with((0, 1), 0.5), True),
    ("a reflection (det -1)", _with((0, 0), -1.0), True),
    ("last row [0, 0, 0, 2]", _with((3, 3), 2.0), True),
    ("last row [1, 0, 0, 1]", _with((3, 0), 1.0), True),
    ("NaN entry", _with((0, 3), float("nan")), True),
    ("inf entry", _with((1, 3), float("inf")), True),
    ("string entry '1'", _with((0, 0), "1"), None),
    ("string entry 'x'", _with((0, 0), "x"), True),
    ("null entry", _with((0, 0), None), True),
    ("all strings", [["a"] * 4] * 4, True),
    ("null", None, True),
    ("{}", {}, True),
    ("[]", [], True),
    ("'identity'", "identity", True),
    ("true/false identity", [[c == r for c in range(4)] for r in range(4)], None),
    ("a 5001-digit translation", _with((0, 3), RAW_VALUES[2]), True),
    ("a 1e400 translation", _with((0, 3), RAW_VALUES[0]), True),
    ("translation 1e308", _with((0, 3), 1e308), None),
    ("translation 1e30", _with((0, 3), 1e30), None),
    ("translation -1e6 (out of view)", _with((2, 3), -1e6), None),
    ("rotation off by 1e-3", _with((0, 1), 1e-3), True),
    ("rotation off by 1e-6", _with((0, 1), 1e-6), False),
    (f"lists nested {DEEP} deep", RAW_VALUES[3], True),
    ("a mapping of rows", {"0": I4[0], "1": I4[1], "2": I4[2], "3": I4[3]}, True),
)


@st.composite
def poses_cases(draw: st.DrawFn, slow: bool = False) -> Case:
    """The --poses file of `render`: bad matrices, names, structure and encodings."""
    truth = json.loads((ROOT / SAMPLE / "problems" / "goal_01.truth.json").read_text())
    files = sample_files()
    mode = draw(st.sampled_from(("matrix",) * 4 + ("structure",) * 2 + ("random",)))
    suffix, expect = ".json", True
    if mode == "matrix":
        label, value, expect = draw(st.sampled_from(POSE_VALUES))
        who = draw(st.sampled_from(("peg", "peg", "plate")))
        truth["poses"][who] = copy.deepcopy(value)
        what, data = f"pose of {who}: {label}", encode(truth)
    elif mode == "random":
        doc, labels = draw(mutated(truth))
        what, data, expect = "; ".join(labels), encode(doc), None
    else:
        variants: tuple[tuple[str, Any, bool | None], ...] = (
            ("an unknown part name", {"poses": {**truth["poses"], "gear": I4}}, True),
            ("only an unknown part name", {"poses": {"gear": I4}}, True),
            ("the base part's pose too", {"poses": {**truth["poses"], "plate": I4}}, False),
            ("no peg pose", {"poses": {}}, True),
            ("no 'poses' key", {"pose": truth["poses"]}, True),
            ("'poses' a list", {"poses": [truth["poses"]["peg"]]}, True),
            ("'poses' null", {"poses": None}, True),
            ("a list at top level", [truth], True),
            ("a part name 5 (a number key in YAML)", None, True),
            ("empty file", b"", True),
            ("not JSON", b"poses: {peg: [[", True),
            ("non-UTF-8 bytes", b'{"poses": {"p\xffg": []}}', True),
            ("JSON cut in half", encode(truth)[:100], True),
            ("as YAML", None, False),
            ("a folder", ("dir",), True),
            ("does not exist", (), True),
            ("the problem file itself", "problem", True),
        )
        label, value, expect = draw(st.sampled_from(variants))
        what = f"poses file: {label}"
        if label.startswith("a part name 5"):
            suffix, data = ".yaml", b"poses:\n  5: " + json.dumps(I4).encode() + b"\n"
        elif label == "as YAML":
            suffix, data = ".yaml", encode(truth, "yaml")
        elif isinstance(value, bytes) or value == ("dir",) or value == ():
            data = value
        elif value == "problem":
            data = None
        else:
            data = encode(value)
    path = f"problems/t{suffix}"
    if data is None:
        poses = "{d}/problems/p.json"
    else:
        poses = "{d}/" + path
        if data == ("dir",):
            files[path] = ("dir",)
        elif data != ():
            files[path] = ("bytes", data)
    return make_case("poses", what, render_argv(poses=poses), files, expect)
