"""CAD files (STEP): the solids, their placements and units, tessellated by OpenCASCADE.

`cascadio` (OpenCASCADE built into one small wheel) reads the file, converts it to metres from
the unit the file declares, places every solid of an assembly where its placement says, and
tessellates each BREP face, recording which face each triangle came from and the exact surface
normal at each vertex: that is what `sketch2pose.cad.edges.brep_edges` needs to draw a solid's
true edges. (cadquery-ocp, the full binding, is a 450 MB install with VTK for the same data.)
"""

from __future__ import annotations

import io
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from sketch2pose.errors import MeshError, UnitsError

# IGES is not read: cascadio converts IGES without its unit (a millimetre file came out 1000x
# too large) and leaves its faces unsewn (no closed solid).
CAD_FORMATS = (".step", ".stp")
MAX_CAD_BYTES = 512 * 2**20
# Default tessellation: the chord of a curved edge within 0.1 % of its length, and at most
# 0.1 rad (5.7 deg) between a curve's segments: a 22 mm peg's circle in 63 segments, 0.02 px off
# the true circle at 0.7 mm/px.
RELATIVE_TOLERANCE, ANGULAR_TOLERANCE_RAD = 0.001, 0.1
# STEP length units as ISO 10303-41 names them (SI prefixes of METRE, or a named conversion).
_SI_PREFIX = {"$": ("m", 1.0), ".MILLI.": ("mm", 1e-3), ".CENTI.": ("cm", 1e-2), ".DECI.": ("dm", 0.1), ".MICRO.": ("um", 1e-6)}
_NAMED_LENGTH = {"INCH": 0.0254, "FOOT": 0.3048, "MILLIMETRE": 1e-3, "METRE": 1.0, "MIL": 2.54e-5}
_ENTITY = re.compile(r"#\d+\s*=\s*\((?P<body>[^;]*?LENGTH_UNIT\s*\(\s*\)[^;]*)\)\s*;", re.S)


@dataclass(frozen=True, eq=False)
class CadSolid:
    """One solid of a CAD file, tessellated.

    Attributes:
        name: the solid's name in the file (its product or instance name).
        vertices: (V, 3) in the solid's own frame [caller's units], shared between faces.
        faces: (T, 3) vertex ids.
        face_ids: (T,) the BREP face of each triangle.
        normals: (T, 3, 3) the exact surface normal of each triangle's face at its corners.
        T_file_solid: (4, 4) the solid's placement in the file's frame [caller's units].
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    face_ids: np.ndarray
    normals: np.ndarray
    T_file_solid: np.ndarray


@dataclass(frozen=True, eq=False)
class CadFile:
    """A read CAD file: its declared length unit ("mm", "inch", ...; its size in metres) and solids."""

    path: Path
    unit: str
    unit_m: float
    solids: tuple[CadSolid, ...]

    def solid(self, name: str | None) -> CadSolid:
        """The solid named `name`, or the only one when `name` is None."""
        names = [s.name for s in self.solids]
        if name is None:
            if len(self.solids) != 1:
                raise MeshError(
                    f"{self.path} holds {len(self.solids)} solids ({', '.join(names)[:200]}); "
                    "name the one this part is with 'solid'"
                )
            return self.solids[0]
        for s in self.solids:
            if s.name == name:
                return s
        raise MeshError(f"{self.path} holds no solid named {name!r}; its solids: {', '.join(names)[:200]}")


def step_length_unit(text: str, path: Path) -> tuple[str, float]:
    """The length unit a STEP file declares ("mm", 1e-3), from its LENGTH_UNIT entity.

    A file with none is refused: OpenCASCADE would silently take millimetres, and a part in
    inches would come out 25.4 times too small.
    """
    found = []
    for m in _ENTITY.finditer(text):
        body = m.group("body").upper()
        si = re.search(r"SI_UNIT\s*\(\s*(\$|\.\w+\.)\s*,\s*\.METRE\.\s*\)", body)
        if si:
            if si.group(1) not in _SI_PREFIX:
                raise UnitsError(f"{path}: unsupported length unit {si.group(1)} METRE; expected {', '.join(_SI_PREFIX)} METRE")
            found.append(_SI_PREFIX[si.group(1)])
            continue
        named = re.search(r"CONVERSION_BASED_UNIT\s*\(\s*'([^']*)'", body)
        if named:
            label = named.group(1).strip().upper()
            if label not in _NAMED_LENGTH:
                raise UnitsError(f"{path}: unknown length unit {label!r}; expected one of {', '.join(_NAMED_LENGTH)}")
            found.append((label.lower(), _NAMED_LENGTH[label]))
    if not found:
        raise UnitsError(
            f"STEP file {path} declares no length unit (no LENGTH_UNIT entity); re-export it from CAD with its units "
            "(e.g. millimetres)"
        )
    return found[0]


def _check_file(path: Path) -> bytes:
    if not path.is_file():
        raise MeshError(f"CAD file not found: {path}; expected an existing {'/'.join(CAD_FORMATS)} file")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(f"CAD file {path} is empty (0 bytes)")
    if size > MAX_CAD_BYTES:
        raise MeshError(f"CAD file {path} is {size / 2**20:.0f} MiB, over the {MAX_CAD_BYTES // 2**20} MiB limit")
    return path.read_bytes()


def _merge(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vertices shared across BREP faces (OpenCASCADE gives each face its own copy of the points
    on a shared edge: the same coordinates); triangles that collapse are dropped."""
    unique, inverse = np.unique(vertices, axis=0, return_inverse=True)
    merged = inverse.reshape(-1)[faces]
    ok = (merged[:, 0] != merged[:, 1]) & (merged[:, 1] != merged[:, 2]) & (merged[:, 0] != merged[:, 2])
    return unique, merged[ok], normals[faces[ok]], ok


def check_references(text: str, path: Path) -> None:
    """Refuse a STEP file whose entities refer to entities it does not define (a file cut short
    or edited by hand): OpenCASCADE reads past them and returns part of a solid."""
    body = re.sub(r"'(?:[^']|'')*'", "''", text)  # names and descriptions may hold a '#'
    defined = {int(n) for n in re.findall(r"^\s*#(\d+)\s*=", body, re.M)}
    missing = {int(n) for n in re.findall(r"#(\d+)", body)} - defined
    if missing:
        raise MeshError(
            f"STEP file {path} is damaged: it refers to {len(missing)} entities it does not define "
            f"(#{min(missing)} first); export the part again"
        )


def read_cad(path: str | Path, to_units: float, tolerance: float | None = None) -> CadFile:
    """Read a STEP file's solids.

    Args:
        path: the file.
        to_units: the caller's units per metre (1000 for "mm").
        tolerance: the tessellation's largest chord deviation [caller's units]; None: 0.1 % of
            each edge's length.
    """
    import cascadio  # OpenCASCADE: loaded only for CAD files

    path = Path(path)
    data = _check_file(path)
    head = data[:4096].lstrip(b"\xef\xbb\xbf \t\r\n")
    if not head.startswith(b"ISO-10303-21"):
        raise MeshError(f"{path} is not a STEP file (it does not start with 'ISO-10303-21;'); export the part as STEP")
    text = data.decode("latin-1")
    if not re.search(r"MANIFOLD_SOLID_BREP|BREP_WITH_VOIDS|FACETED_BREP", text, re.I):
        raise MeshError(f"STEP file {path} holds no solid (only curves or surfaces); export the part as a solid body")
    check_references(text, path)
    unit, unit_m = step_length_unit(text, path)
    if tolerance is None:
        tol, relative = RELATIVE_TOLERANCE, True
    else:
        tol, relative = tolerance / to_units * 1e3, False  # cascadio's linear tolerance is in millimetres
    try:
        glb = cascadio.load(data, file_type="step", tol_linear=tol, tol_angular=ANGULAR_TOLERANCE_RAD, tol_relative=relative,
                            merge_primitives=True, include_brep=True, use_parallel=False)  # fmt: skip
    except Exception as exc:  # the C++ reader raises on malformed files
        raise MeshError(f"could not read CAD file {path}: {exc}; expected a valid STEP file") from None
    if not glb:
        raise MeshError(f"could not read CAD file {path}: OpenCASCADE found no shape in it; expected a valid STEP file")
    scene = trimesh.load(io.BytesIO(glb), file_type="glb", process=False)
    solids: list[CadSolid] = []
    names: dict[str, int] = {}
    # The solids in the file's order (the glTF's node order; trimesh's graph does not keep it).
    header = json.loads(glb[20 : 20 + int.from_bytes(glb[12:16], "little")])
    order = {str(n.get("name")): i for i, n in enumerate(header.get("nodes", []))}
    for node in sorted(scene.graph.nodes_geometry, key=lambda n: order.get(str(n), len(order))):
        T, geom_name = scene.graph[node]
        geom = scene.geometry[geom_name]
        ids = getattr(geom, "face_attributes", {}).get("brep_index")
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0 or ids is None:
            continue
        vertices = np.asarray(geom.vertices, float) * to_units
        normals = np.asarray(geom.vertex_normals, float)
        v, f, n, ok = _merge(vertices, np.asarray(geom.faces), normals)
        T = np.array(T, float)
        T[:3, 3] *= to_units
        label = str(node) if len(scene.graph.nodes_geometry) > 1 else path.stem
        names[label] = names.get(label, 0) + 1
        if names[label] > 1:
            label = f"{label}_{names[label]}"
        solids.append(CadSolid(label, v, f, np.asarray(ids)[ok], n, T))
    if not solids:
        raise MeshError(f"CAD file {path} holds no solid with faces; export the part as a solid body")
    return CadFile(path, unit, unit_m, tuple(solids))
