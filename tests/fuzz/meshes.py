"""The mesh family: one part of the sample problem given a bad mesh file, which `load_part` must
refuse or load: random bytes, empty files, single and degenerate triangles, open shells, the peg
scaled from 1e-9 to 1e300 or with non-finite vertices, ASCII STLs with unreadable numbers, binary
STLs whose header lies about the triangle count, OBJ and PLY files with bad indices or counts,
missing files, folders and files of another format.

The part's symmetry stays declared, except now and then, so that symmetry detection also sees the
bad mesh. The writers (`stl_binary`, `stl_ascii`, `ply_ascii`) and `mesh_case` are public because
the known root causes (tests/fuzz/families.py) are stated with them.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from functools import cache
from typing import Any

from hypothesis import strategies as st

from tests.fuzz.case import ROOT, Case, FileSpec, make_case
from tests.fuzz.documents import encode, short
from tests.fuzz.inputs import SAMPLE, base_problem, render_argv, sample_files, solve_argv


@cache
def _peg_mesh() -> tuple[Any, Any]:
    import trimesh

    m = trimesh.load(str(ROOT / SAMPLE / "parts" / "peg.stl"), force="mesh", process=False)
    return m.vertices.copy(), m.faces.copy()


def stl_binary(vertices: Any, faces: Any, count: int | None = None) -> bytes:
    """A binary STL of the faces; its header claims `count` triangles if given (a lie to test the reader)."""
    import numpy as np

    tri = np.asarray(vertices, np.float32)[np.asarray(faces)]
    rows = np.zeros((len(tri),), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rows["v"] = tri
    return b"\0" * 80 + struct.pack("<I", len(tri) if count is None else count) + rows.tobytes()


def stl_ascii(triangles: Iterable[Iterable[Iterable[str]]]) -> bytes:
    """An ASCII STL of the triangles, coordinates written as given (so that a bad number can be one)."""
    out = ["solid fuzz"]
    for tri in triangles:
        out += ["facet normal 0 0 0", "outer loop", *[f"vertex {' '.join(map(str, v))}" for v in tri], "endloop", "endfacet"]
    return ("\n".join([*out, "endsolid fuzz"]) + "\n").encode()


TETRA_V = ((0, 0, 0), (10, 0, 0), (0, 10, 0), (0, 0, 10))
TETRA_F = ((0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3))
MeshFile = tuple[str, str, "FileSpec | None", "bool | None"]


def _obj(vertices: Iterable[Iterable[Any]], faces: Iterable[Iterable[Any]]) -> bytes:
    lines = [f"v {' '.join(map(str, v))}" for v in vertices] + [f"f {' '.join(map(str, f))}" for f in faces]
    return ("\n".join(lines) + "\n").encode()


def ply_ascii(vertices: Iterable[Iterable[Any]], faces: Iterable[Iterable[Any]], n_vertices: int | None = None) -> bytes:
    """An ASCII PLY of the faces; its header claims `n_vertices` vertices if given."""
    vertices, faces = list(vertices), list(faces)
    head = [
        "ply",
        "format ascii 1.0",
        f"element vertex {len(vertices) if n_vertices is None else n_vertices}",
        "property float x",
        "property float y",
        "property float z",
        f"element face {len(faces)}",
        "property list uchar int vertex_indices",
        "end_header",
    ]
    body = [" ".join(map(str, v)) for v in vertices] + [f"{len(f)} {' '.join(map(str, f))}" for f in faces]
    return ("\n".join(head + body) + "\n").encode()


@st.composite
def mesh_files(draw: st.DrawFn) -> MeshFile:
    """Bad (and a few odd but valid) mesh files."""
    import numpy as np

    kind = draw(
        st.sampled_from(("garbage", "empty", "triangle", "scaled", "nonfinite", "ascii stl", "binary stl", "obj", "ply", "path"))
    )
    if kind == "garbage":
        suffix = draw(st.sampled_from((".stl", ".obj", ".ply", ".STL")))
        data = draw(st.binary(min_size=1, max_size=400))
        return (f"{len(data)} random bytes named {suffix}", suffix, ("bytes", data), True)
    if kind == "empty":
        suffix = draw(st.sampled_from((".stl", ".obj", ".ply")))
        data = draw(st.sampled_from((b"", b"\n\n", b"   ", b"solid x\nendsolid x\n")))
        return (f"{suffix} file holding {data!r}", suffix, ("bytes", data), True)
    if kind == "triangle":
        coord = st.floats(-50, 50, allow_nan=False)
        tri = [[draw(coord) for _ in range(3)] for _ in range(3)]
        variant = draw(st.sampled_from(("one slanted triangle", "one degenerate triangle", "open tetrahedron (3 faces)")))
        if variant == "one degenerate triangle":
            tri = [tri[0], tri[0], tri[0]]
        if variant == "open tetrahedron (3 faces)":
            return (variant, ".stl", ("bytes", stl_binary(TETRA_V, TETRA_F[:3])), None)
        return (f"{variant} {short(tri, 80)}", ".stl", ("bytes", stl_ascii([tri])), True)
    if kind == "scaled":
        v, f = _peg_mesh()
        s = draw(st.sampled_from((1e-9, 1e-6, 1e3, 1e6, 1e9, 1e30, 1e300, -1.0, 0.0)))
        if abs(s) > 1e30:
            data = stl_ascii([[[repr(float(x)) for x in v[i] * s] for i in face] for face in f])
        else:
            data = stl_binary(v * s, f)
        return (f"the peg scaled by {s:g}", ".stl", ("bytes", data), True if s == 0.0 else None)
    if kind == "nonfinite":
        v, f = _peg_mesh()
        v = v.copy()
        bad = draw(st.sampled_from((float("nan"), float("inf"), -float("inf"))))
        n = draw(st.sampled_from((1, len(v))))
        v[:n, draw(st.integers(0, 2))] = bad
        return (f"the peg with {n} vertex coordinate(s) = {bad}", ".stl", ("bytes", stl_binary(v, f)), True)
    if kind == "ascii stl":
        token = draw(st.sampled_from(("nan", "inf", "1e400", "abc", "1.0.0", "", "0x10", "1,5", "--1")))
        tris = [[[str(c) for c in TETRA_V[i]] for i in face] for face in TETRA_F]
        tris[0][1][draw(st.integers(0, 2))] = token
        return (f"ASCII STL tetrahedron with a coordinate written {token!r}", ".stl", ("bytes", stl_ascii(tris)), True)
    if kind == "binary stl":
        v, f = np.asarray(TETRA_V, float), np.asarray(TETRA_F)
        count = draw(st.sampled_from((0, 5, 1000, 2**32 - 1, 10**6)))
        data = stl_binary(v, f, count=count)
        return (f"binary STL tetrahedron whose header claims {count} triangles (4 written)", ".stl", ("bytes", data), True)
    if kind == "obj":
        variant = draw(
            st.sampled_from(
                (
                    ("face index out of range (f 1 2 99)", TETRA_V, [(1, 2, 99)]),
                    ("face index 0", TETRA_V, [(0, 1, 2)]),
                    ("negative index out of range (f -9 -8 -7)", TETRA_V, [(-9, -8, -7)]),
                    ("face index 10^20", TETRA_V, [(1, 2, 10**20)]),
                    ("vertices only", TETRA_V, []),
                    ("faces only", [], [(1, 2, 3)]),
                    ("non-numeric vertex", [("a", "b", "c"), *TETRA_V[1:]], [(1, 2, 3), (1, 2, 4), (1, 3, 4), (2, 3, 4)]),
                    ("2-coordinate vertices", [(0, 0), (1, 0), (0, 1)], [(1, 2, 3)]),
                    ("non-numeric face index", TETRA_V, [("a", "b", "c")]),
                    ("a valid tetrahedron", TETRA_V, [(a + 1, b + 1, c + 1) for a, b, c in TETRA_F]),
                )
            )
        )
        label, verts, faces = variant
        return (f"OBJ: {label}", ".obj", ("bytes", _obj(verts, faces)), label != "a valid tetrahedron")
    if kind == "ply":
        faces = list(TETRA_F)
        variant = draw(
            st.sampled_from(
                (
                    ("header claims 10^9 vertices", ply_ascii(TETRA_V, faces, 10**9), True),
                    ("header claims 2 vertices", ply_ascii(TETRA_V, faces, 2), True),
                    ("a coordinate written 'x'", ply_ascii([("x", 0, 0), *TETRA_V[1:]], faces), True),
                    ("face index out of range", ply_ascii(TETRA_V, [(0, 1, 99), *faces[1:]]), True),
                    ("truncated binary body", b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
                     b"property float y\nproperty float z\nend_header\n\x00\x00", True),
                    ("a valid tetrahedron", ply_ascii(TETRA_V, faces), False),
                )
            )
        )  # fmt: skip
        return (f"PLY: {variant[0]}", ".ply", ("bytes", variant[1]), variant[2])
    variant = draw(st.sampled_from(("missing", "dir", "step", "stl as obj")))
    if variant == "missing":
        return ("the mesh file does not exist", ".stl", None, True)
    if variant == "dir":
        return ("the mesh path is a folder", ".stl", ("dir",), True)
    if variant == "step":
        return ("notes named .step (not STEP)", ".step", ("bytes", b"my notes on the peg\n"), True)
    return ("a binary STL named .obj", ".obj", ("copy", f"{SAMPLE}/parts/peg.stl"), True)


@st.composite
def mesh_cases(draw: st.DrawFn, slow: bool = False) -> Case:
    """One part's mesh replaced by a bad one (symmetry declared, or now and then detected)."""
    label, suffix, spec, expect = draw(mesh_files())
    k = draw(st.integers(0, 1))
    detect = draw(st.integers(0, 7)) == 0
    solve = slow and draw(st.integers(0, 24)) == 0
    return mesh_case(label, suffix, spec, expect, k, detect, solve)


def mesh_case(
    label: str, suffix: str, spec: FileSpec | None, expect: bool | None, k: int = 1, detect: bool = False, solve: bool = False
) -> Case:
    """The sample problem with part k's mesh replaced by `spec` (None: no file)."""
    doc, files = base_problem(), sample_files()
    doc["parts"][k]["mesh"] = f"../parts/bad{suffix}"
    if detect:
        del doc["parts"][k]["symmetry"]
    if spec is not None:
        files[f"parts/bad{suffix}"] = spec
    files["problems/p.json"] = ("bytes", encode(doc))
    what = f"{doc['parts'][k]['name']} mesh: {label}" + ("; symmetry detected" if detect else "")
    return make_case("mesh", what, solve_argv() if solve else render_argv(), files, expect)
