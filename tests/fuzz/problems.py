"""The problem family: problem files that `render` (which reads a problem as `solve` does) must
refuse or draw, built around the sample problem of tests/fuzz/inputs.py.

`problem_cases` mixes five modes: a targeted bad value (tests/fuzz/problem_edits.py), random edits
anywhere in the document, broken encodings of the whole file (empty, cut, BOMs, YAML tags and alias
bombs, deep nesting), bad `assembly.yaml` files of a bundled assembly, and odd but valid problems
(axis-aligned or randomly turned cameras, extreme scales, roles swapped) that get past every check
into drawing, and in the long profile now and then into the solver.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from functools import cache

import yaml
from hypothesis import strategies as st

from tests.fuzz.case import ROOT, Case, FileSpec, make_case
from tests.fuzz.documents import DEEP, HUGE, Edit, custom_edit, drop_edit, encode, mutated, put_at, set_edit
from tests.fuzz.inputs import ASSEMBLY, base_problem, render_argv, sample_files, solve_argv
from tests.fuzz.problem_edits import PROBLEM_EDITS


def _odd_edits() -> list[Edit]:
    """Valid but unusual problems: they get past every check, into drawing (and, in the long
    profile, now and then into the solver)."""
    c = ("camera",)

    def view(v: list[float], r: list[float], u: list[float]) -> Callable[[dict], None]:
        def edit(doc: dict) -> None:
            doc["camera"].update({"view_dir": v, "screen_right": r, "screen_up": u})

        return edit

    def swap(doc: dict) -> None:
        plate, peg = doc["parts"]
        peg["pose"], plate["pose"] = [[1, 0, 0, 15.0], [0, 1, 0, 0], [0, 0, 1, 1.43], [0, 0, 0, 1]], None
        doc["steps"][0]["adds"] = "plate"

    def many(doc: dict) -> None:
        extra = [{"name": f"peg{i}", "mesh": "../parts/peg.stl", "symmetry": "none"} for i in range(12)]
        doc["parts"] += extra
        doc["steps"] += [{"sketch": "../sketches/s.png", "adds": e["name"]} for e in extra]

    return [
        custom_edit("camera looking down z (axis-aligned: faces edge-on)", view([0, 0, 1], [1, 0, 0], [0, 1, 0]), None),
        custom_edit("camera looking along x (axis-aligned)", view([1, 0, 0], [0, 1, 0], [0, 0, 1]), None),
        custom_edit("camera looking up from below (-z)", view([0, 0, -1], [1, 0, 0], [0, -1, 0]), None),
        *[set_edit(*c, "units_per_px", value=v, expect=None) for v in (0.01, 100.0, 1e3, 1e6)],
        set_edit(*c, "center_world", value=[1e6, 0.0, 0.0], expect=None),
        set_edit(*c, "center_world", value=[0.0, 0.0, 1e9], expect=None, label="center_world moved 1e9 along z (draws the same)"),
        custom_edit("roles swapped: the peg placed, the plate to find", swap, None),
        custom_edit("12 more pegs, one step each, all on the same sketch", many, None),
        set_edit("units", value="m", expect=None, label="units m with mm meshes (parts 1000x too big)"),
    ]


@st.composite
def turned_camera(draw: st.DrawFn) -> Edit:
    """The sample's camera turned as a whole by a random rotation: still orthonormal and right-handed."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    q = [draw(st.floats(-1, 1, allow_nan=False)) for _ in range(4)]
    if sum(x * x for x in q) < 1e-6:
        q = [1.0, 0.0, 0.0, 0.0]
    R = Rotation.from_quat(q).as_matrix()

    def edit(doc: dict) -> None:
        for key in ("view_dir", "screen_right", "screen_up"):
            doc["camera"][key] = (R @ np.asarray(doc["camera"][key])).tolist()

    return (f"camera turned by quaternion xyzw {[round(x, 3) for x in q]}", edit, None)


ODD_EDITS = _odd_edits()


def _raw_problem_variants() -> list[tuple[str, Callable[[bytes, bytes], bytes], bool | None, str]]:
    """(label, (json bytes, yaml bytes) -> file bytes, expect_error, suffix)."""
    bomb = b"a: &a [x, x, x, x, x, x, x, x, x, x]\n"
    for name, prev in zip("bcde", "abcd"):
        bomb += f"{name}: &{name} [{', '.join([f'*{prev}'] * 10)}]\n".encode()
    return [
        ("empty file", lambda j, y: b"", True, ".json"),
        ("whitespace only", lambda j, y: b" \n\t\n", True, ".json"),
        ("empty YAML file", lambda j, y: b"", True, ".yaml"),
        ("UTF-8 BOM before the JSON", lambda j, y: b"\xef\xbb\xbf" + j, None, ".json"),
        ("UTF-16 encoded JSON", lambda j, y: j.decode().encode("utf-16"), True, ".json"),
        ("non-UTF-8 byte in a part name (JSON)", lambda j, y: j.replace(b'"plate"', b'"pl\xffate"'), True, ".json"),
        ("Latin-1 byte in a part name (YAML)", lambda j, y: y.replace(b"plate", b"pl\xe9te"), True, ".yaml"),
        ("JSON cut in half", lambda j, y: j[: len(j) // 2], True, ".json"),
        ("trailing garbage after the JSON", lambda j, y: j + b"}}x", True, ".json"),
        ("JSON with a // comment", lambda j, y: b"// a comment\n" + j, True, ".json"),
        ("YAML python tag", lambda j, y: b"!!python/object/apply:os.getcwd []\n", True, ".yaml"),
        ("YAML multi-document", lambda j, y: y + b"---\n" + y, True, ".yaml"),
        ("YAML tab indentation", lambda j, y: y.replace(b"\n  ", b"\n\t"), True, ".yaml"),
        ("YAML alias bomb (10^5 references) as units", lambda j, y: bomb + y.replace(b"units: mm", b"units: *e"), True, ".yaml"),
        ("YAML alias bomb as parts", lambda j, y: bomb + y.replace(b"\nparts:", b"\nparts: *e\nx:"), True, ".yaml"),
        ("JSON array at top level", lambda j, y: b"[1, 2]", True, ".json"),
        ("JSON string at top level", lambda j, y: b'"units"', True, ".json"),
        ("YAML scalar at top level", lambda j, y: b"just text\n", True, ".yaml"),
        (f"JSON nested {DEEP} deep", lambda j, y: b"[" * DEEP + b"]" * DEEP, True, ".json"),
        (f"YAML nested {DEEP} deep", lambda j, y: b"units: " + b"[" * DEEP + b"]" * DEEP + b"\n", True, ".yaml"),
        ("a 5001-digit units_per_px", lambda j, y: j.replace(b'"units_per_px": 0.7', b'"units_per_px": 1' + HUGE), True, ".json"),
        (".yml suffix", lambda j, y: y, False, ".yml"),
        (".YAML suffix", lambda j, y: y, False, ".YAML"),
        (".txt suffix (not a problem suffix)", lambda j, y: j, True, ".txt"),
        ("no suffix (read as YAML)", lambda j, y: j, None, ""),
        ("duplicate key in the JSON", lambda j, y: j.replace(b'"units": "mm"', b'"units": "mm", "units": "cm"'), True, ".json"),
        ("NUL bytes in the JSON", lambda j, y: j.replace(b'"mm"', b'"m\x00m"'), True, ".json"),
    ]


RAW_PROBLEM_VARIANTS = _raw_problem_variants()


@cache
def _base_assembly_text() -> str:
    return (ROOT / ASSEMBLY / "assembly.yaml").read_text()


ASSEMBLY_EDITS: list[Edit] = [
    set_edit("parts", value=5),
    set_edit("parts", value=None),
    set_edit("parts", value="plate"),
    set_edit("parts", value=[]),
    set_edit("parts", value={"plate": {}}),
    set_edit("parts", 0, "name", value=[1], expect=None),
    set_edit("parts", 0, "name", value=5, expect=None),
    set_edit("parts", 0, "name", value=None, expect=None),
    set_edit("parts", 0, "mesh", value=5),
    set_edit("parts", 0, "mesh", value=None),
    set_edit("parts", 0, "mesh", value="nonexistent.stl"),
    set_edit("parts", 0, "pose", value="identity"),
    set_edit("parts", 0, "pose", value=None),
    set_edit("parts", 1, "pose", value=[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]),
    custom_edit("both parts named 'plate'", lambda d: put_at(d, ("parts", 1, "name"), "plate")),
    set_edit("parts", 1, "symmetry", value={"kind": "nfold", "n": float("nan")}),
    set_edit("split", value="bogus"),
    set_edit("split", value=["seen"]),
    set_edit("units", value="cm"),
    set_edit("units", value=None),
    set_edit("name", value=["x"], expect=None),
    set_edit("description", value={"a": 1}, expect=None),
    drop_edit("parts"),
    drop_edit("units"),
]


@st.composite
def _assembly_case(draw: st.DrawFn, family: str) -> Case:
    base = yaml.safe_load(_base_assembly_text())
    files: dict[str, FileSpec] = {f"asm/{m}": ("copy", f"{ASSEMBLY}/{m}") for m in ("plate.stl", "peg.stl")}
    if draw(st.booleans()):
        label, edit, expect = draw(st.sampled_from(ASSEMBLY_EDITS))
        doc = copy.deepcopy(base)
        edit(doc)
        labels = [label]
    else:
        doc, labels = draw(mutated(base))
        expect = None
    files["asm/assembly.yaml"] = ("bytes", encode(doc, "yaml"))
    argv = ("render", "{d}/asm/assembly.yaml", "--out", "{d}/out", "--size", "64")
    return make_case(family, "assembly.yaml: " + "; ".join(labels), argv, files, expect)


@st.composite
def problem_cases(draw: st.DrawFn, slow: bool = False) -> Case:
    """Problem files: targeted bad values, random edits, broken encodings, and assembly.yaml files."""
    family = "problem"
    mode = draw(st.sampled_from(("targeted",) * 5 + ("random",) * 3 + ("raw",) * 2 + ("assembly", "odd")))
    if mode == "assembly":
        return draw(_assembly_case(family))
    base = base_problem()
    if mode == "raw":
        label, make, expect, suffix = draw(st.sampled_from(RAW_PROBLEM_VARIANTS))
        name = f"problems/p{suffix}"
        files = sample_files(make(encode(base), encode(base, "yaml")), name)
        what = label
    else:
        if mode in ("targeted", "odd"):
            odd = st.one_of(st.sampled_from(ODD_EDITS), turned_camera())
            pool = st.sampled_from(PROBLEM_EDITS) if mode == "targeted" else odd
            label, edit, expect = draw(pool)
            doc = copy.deepcopy(base)
            edit(doc)
            labels = [label]
        else:
            doc, labels = draw(mutated(base))
            expect = None
        fmt = draw(st.sampled_from(("json", "json", "json", "yaml")))
        name = "problems/p.json" if fmt == "json" else "problems/p.yaml"
        files = sample_files(encode(doc, fmt), name)
        what = f"{fmt}: " + "; ".join(labels)
    if draw(st.integers(0, 19)) == 0:
        files["problems/p.json"] = ("dir",)
        name, what, expect = "problems/p.json", "the problem path is a folder", True
    solvable = mode == "odd" and "12 more pegs" not in what  # 13 steps would take minutes
    if slow and draw(st.integers(0, 3 if solvable else 24)) == 0:
        argv = solve_argv("{d}/" + name)
    else:
        argv = render_argv("{d}/" + name, poses=None if draw(st.integers(0, 9)) == 0 else "{d}/problems/truth.json")
    return make_case(family, what, argv, files, expect)
