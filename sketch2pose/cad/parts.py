"""Parts: meshes in their file's own frame, their units, symmetries and drawable edges."""

from __future__ import annotations

import logging
import warnings
import weakref
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import numpy as np
import trimesh

from sketch2pose import schema
from sketch2pose.cad.decimate import decimate, merge_vertices
from sketch2pose.cad.edges import EdgeSet, brep_edges, extract_edges
from sketch2pose.cad.step import CAD_FORMATS, CadSolid, read_cad
from sketch2pose.errors import MeshError, ProblemError, UnitsError, choices_message
from sketch2pose.geometry.repair import close_cracks
from sketch2pose.geometry.symmetry import Symmetry

log = logging.getLogger(__name__)

UNITS_TO_METRES = {"mm": 1e-3, "m": 1.0}
MESH_FORMATS = (".stl", ".obj", ".ply")
PART_FORMATS = MESH_FORMATS + CAD_FORMATS  # meshes, and CAD solids drawn by their exact edges
# A vendor mesh of a small part has a few hundred thousand triangles; beyond these limits the
# edge extraction and drawing would take minutes and GBs (decimate such a mesh first).
MAX_TRIANGLES = 5_000_000
MAX_MESH_BYTES = 1024 * 2**20
# Plausible part sizes (bounding-box diagonal) [m]: a 0.2 mm speck to a 5 m beam.
PLAUSIBLE_SIZE_M = (2e-4, 5.0)


class MeshWarning(UserWarning):
    """A mesh loaded but looks suspicious (not watertight, implausible size for its units)."""


def check_units(units: object) -> str:
    """Return `units` when valid ("mm" or "m"), else raise UnitsError listing the choices."""
    if not isinstance(units, str) or units not in UNITS_TO_METRES:
        raise UnitsError(choices_message("units", units, UNITS_TO_METRES))
    return str(units)


def unit_scale(from_units: str, to_units: str) -> float:
    """Factor converting lengths in `from_units` into `to_units`."""
    return UNITS_TO_METRES[check_units(from_units)] / UNITS_TO_METRES[check_units(to_units)]


@dataclass(frozen=True, eq=False)
class Part:
    """A rigid part. Its frame is the mesh file's own frame: poses map file coordinates to world.

    Attributes:
        name: unique name in an assembly.
        mesh: the mesh in the file frame [units].
        units: "mm" or "m".
        symmetry: the declared rotational symmetry.
        source: the file it came from (None for meshes made in code).
        feature_angle_deg: dihedral angle above which an edge of a mesh is drawn [deg].
        cad_edges: a CAD solid's drawable edges (its BREP's sharp face boundaries); None for a
            mesh, whose edges come from the dihedral angle test.
        solid: a CAD part's solid name in its file (None for a mesh): with `source`, where it came from.
        tolerance: a CAD part's tessellation tolerance [units] (None: the default).
    """

    name: str
    mesh: trimesh.Trimesh
    units: str = "mm"
    symmetry: Symmetry = field(default_factory=Symmetry)
    source: Path | None = None
    feature_angle_deg: float = 30.0
    cad_edges: EdgeSet | None = None
    solid: str | None = None
    tolerance: float | None = None

    def cad_keys(self) -> dict:
        """The problem-file keys that find this part again in its CAD file (`solid`, `tolerance`),
        those that are set."""
        keys = {"solid": self.solid, "tolerance": self.tolerance}
        return {k: v for k, v in keys.items() if v is not None}

    @cached_property
    def edges(self) -> EdgeSet:
        if self.cad_edges is not None:
            return self.cad_edges
        return extract_edges(self.mesh, self.feature_angle_deg)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds in the part frame [units]."""
        return np.asarray(self.mesh.bounds, float)

    @property
    def size(self) -> float:
        """Bounding-box diagonal [units]."""
        return float(np.linalg.norm(self.bounds[1] - self.bounds[0]))

    @property
    def centre(self) -> np.ndarray:
        """Bounding-box centre in the part frame [units]."""
        return self.bounds.mean(axis=0)

    def in_units(self, units: str) -> Part:
        """The same part with coordinates converted to `units` (scaled about the file origin)."""
        s = unit_scale(self.units, units)
        if s == 1.0:
            return self
        mesh = self.mesh.copy()
        mesh.apply_scale(s)
        sym = self.symmetry
        if sym.kind != "none":
            sym = Symmetry(sym.kind, sym.axis, tuple(np.asarray(sym.origin) * s), sym.n)
        edges = self.cad_edges
        if edges is not None:
            edges = replace(edges, vertices=edges.vertices * s)
        return Part(self.name, mesh, units, sym, self.source, self.feature_angle_deg, edges)

    def physics_mesh(self, max_faces: int = 20000) -> trimesh.Trimesh:
        """A decimated copy (at most `max_faces` triangles, `sketch2pose.cad.decimate`) for physics,
        collision queries and depth buffers; the lines are drawn from the real mesh. Made once per
        mesh and size."""
        if len(self.mesh.faces) <= max_faces:
            return self.mesh
        made = _DECIMATED.setdefault(self.mesh, {})
        if max_faces not in made:
            made[max_faces] = decimate(self.mesh, max_faces)
        return made[max_faces]


# Decimated copies per mesh object (weak keys: they go with the mesh).
_DECIMATED: weakref.WeakKeyDictionary[trimesh.Trimesh, dict[int, trimesh.Trimesh]] = weakref.WeakKeyDictionary()


def _export_hint(path: Path) -> str:
    """What to do with a CAD file of a kind not read (IGES loses its unit, BREP has none)."""
    return "; export the part from CAD as STEP (.step)" if path.suffix.lower() in (".iges", ".igs", ".brep", ".brp") else ""


def _read_mesh(path: Path) -> trimesh.Trimesh:
    if not path.is_file():
        raise MeshError(f"mesh file not found: {path}; expected an existing {'/'.join(PART_FORMATS)} file")
    if path.suffix.lower() not in MESH_FORMATS:
        raise MeshError(choices_message("part file format", path.suffix, PART_FORMATS) + f" (file {path}){_export_hint(path)}")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(f"mesh file {path} is empty (0 bytes); expected triangles")
    if size > MAX_MESH_BYTES:
        raise MeshError(f"mesh file {path} is {size / 2**20:.0f} MiB, over the {MAX_MESH_BYTES // 2**20} MiB limit; decimate it")
    try:
        kw: dict = {}
        if path.suffix.lower() == ".stl":
            # trimesh.load makes a Scene and copies it into one mesh: a third of a fine part's load.
            with path.open("rb") as f:
                kw = trimesh.exchange.stl.load_stl(f)
        if "vertices" in kw:
            loaded = trimesh.Trimesh(vertices=kw["vertices"], faces=kw["faces"], process=False)
        else:  # other formats, and an ASCII STL of several solids (joined into one mesh)
            loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types on corrupt input
        raise MeshError(f"could not read mesh {path}: {exc}; expected a valid {path.suffix.upper()[1:]} file") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(getattr(loaded, "faces", ())) == 0:
        raise MeshError(f"mesh {path} holds no triangles; expected a surface mesh")
    if len(loaded.faces) > MAX_TRIANGLES:
        raise MeshError(f"mesh {path} has {len(loaded.faces)} triangles, over the {MAX_TRIANGLES} limit; decimate it")
    return loaded


def _signed_volume(mesh: trimesh.Trimesh) -> float:
    """The enclosed volume [units^3] by the divergence theorem (trimesh's mass_properties also
    integrates the inertia, 10x the work)."""
    t = np.asarray(mesh.vertices, float)[np.asarray(mesh.faces)]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def make_part(
    name: str,
    mesh: trimesh.Trimesh,
    units: str = "mm",
    symmetry: Symmetry | None = None,
    source: Path | None = None,
    feature_angle_deg: float = 30.0,
) -> Part:
    """Validate a mesh and wrap it as a Part (vertices merged; coordinates untouched)."""
    units = check_units(units)
    label = f"part '{name}'" + (f" ({source})" if source else "")
    vertices = np.asarray(mesh.vertices, float)
    faces = np.asarray(mesh.faces)
    if len(faces) == 0 or len(vertices) == 0:
        raise MeshError(f"{label} has no triangles; expected a surface mesh")
    if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
        raise MeshError(f"{label}: faces must be triangles of vertex indices, got an array of shape {faces.shape}")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(
            f"{label}: a face refers to vertex {int(faces.max() if faces.max() >= len(vertices) else faces.min())}, "
            f"but the mesh has {len(vertices)} vertices (0 to {len(vertices) - 1}); the file is inconsistent"
        )
    if not np.isfinite(vertices).all():
        raise MeshError(f"{label} has non-finite vertex coordinates")
    # Merge the per-face duplicate vertices of STL so edges have two faces; keeps coordinates.
    clean = trimesh.Trimesh(*merge_vertices(vertices, faces), process=False)
    extent = clean.bounds[1] - clean.bounds[0]
    if len(clean.faces) == 0 or np.sort(extent)[0] <= 1e-9 * max(extent.max(), 1e-30):
        raise MeshError(f"{label} has zero volume (extent {extent.tolist()} {units}); expected a solid")
    centred = clean.vertices - clean.vertices.mean(axis=0)
    spread = np.linalg.svd(centred[:: max(1, len(centred) // 20000)], compute_uv=False)
    if len(spread) < 3 or spread[2] <= 1e-9 * spread[0]:
        raise MeshError(f"{label} is flat (all its vertices lie in one plane); expected a solid")
    if clean.is_watertight and abs(_signed_volume(clean)) <= 1e-12 * extent.prod():
        raise MeshError(f"{label} has zero volume; expected a closed solid")
    if not clean.is_watertight:  # T-junction cracks of an exported solid close without moving a vertex
        closed = close_cracks(clean)
        clean = closed if closed.is_watertight else clean
    if not clean.is_watertight:
        warnings.warn(f"{label} is not watertight: hidden lines and contacts may be unreliable", MeshWarning, stacklevel=3)
    size_m = float(np.linalg.norm(extent)) * UNITS_TO_METRES[units]
    lo, hi = PLAUSIBLE_SIZE_M
    if not lo <= size_m <= hi:
        other = "m" if units == "mm" else "mm"
        warnings.warn(
            f"{label} is {size_m:.3g} m across with units='{units}', implausible for a part; are its units '{other}'?",
            MeshWarning,
            stacklevel=3,
        )
    return Part(name, clean, units, symmetry or Symmetry(), source, feature_angle_deg)


def load_part(
    path: str | Path,
    units: str,
    name: str | None = None,
    symmetry: Symmetry | None = None,
    feature_angle_deg: float = 30.0,
    solid: str | None = None,
    tolerance: float | None = None,
) -> Part:
    """Load a part in the file's own frame: an STL, OBJ or PLY mesh, or a solid of a STEP
    file (drawn by its exact edges; see `cad_parts`).

    Args:
        path: the mesh or CAD file.
        units: the unit of the part's coordinates, "mm" or "m" (a mesh's file coordinates are in
            it; a CAD file declares its own unit and is converted).
        name: the part name (default: the file stem, or the solid's name).
        symmetry: the declared symmetry (default none).
        feature_angle_deg: dihedral angle above which an edge of a mesh is drawn [deg].
        solid: for a CAD file of several solids, the one to load (its name in the file).
        tolerance: a CAD file's tessellation tolerance [units] (None: 0.1 % of each edge).
    """
    check_units(units)
    path = Path(path)
    if path.suffix.lower() in CAD_FORMATS:
        cad = _read_cad_cached(path, units, tolerance)
        found = cad.solid(solid)
        return replace(cad_part(found, units, name or found.name, symmetry, path), tolerance=tolerance)
    if solid is not None:
        raise MeshError(f"part file {path} is a mesh, which holds one body: 'solid' is for STEP files")
    mesh = _read_mesh(path)
    return make_part(name or path.stem, mesh, units, symmetry, path, feature_angle_deg)


def cad_options(spec: dict, where: str, units: str) -> dict:
    """The CAD keys of a part entry (`solid`: which solid of the file; `tolerance` [units]),
    validated, as keyword arguments of `load_part`."""
    out: dict = {}
    if spec.get("solid") is not None:
        out["solid"] = schema.string(spec["solid"], f"{where}.solid", ProblemError, max_len=500)
    if spec.get("tolerance") is not None:
        # Finer than a micrometre (millions of triangles) or coarser than 0.1 m, it is a mistake.
        um = 1e-6 / UNITS_TO_METRES[units]
        out["tolerance"] = schema.number(spec["tolerance"], f"{where}.tolerance [{units}]", ProblemError, lo=um, hi=1e5 * um)
    return out


def cad_part(solid: CadSolid, units: str, name: str, symmetry: Symmetry | None = None, source: Path | None = None) -> Part:
    """A CAD solid as a Part in the solid's own frame, drawn by its BREP edges."""
    mesh = trimesh.Trimesh(solid.vertices, solid.faces, process=False)
    edges = brep_edges(mesh, solid.face_ids, solid.normals)
    return replace(make_part(name, mesh, units, symmetry, source), cad_edges=edges, solid=solid.name)


def cad_parts(path: str | Path, units: str, tolerance: float | None = None) -> list[tuple[Part, np.ndarray]]:
    """Every solid of a STEP file (an assembly export) as (Part, T_file_part [units]): the
    parts in their own frames and where the file places them."""
    path = Path(path)
    if path.suffix.lower() not in CAD_FORMATS:
        raise MeshError(choices_message("CAD file format", path.suffix, CAD_FORMATS) + f" (file {path}){_export_hint(path)}")
    cad = _read_cad_cached(path, check_units(units), tolerance)
    return [(replace(cad_part(s, units, s.name, None, path), tolerance=tolerance), s.T_file_solid) for s in cad.solids]


def cad_solid_placement(part: Part) -> np.ndarray:
    """T_file_solid [units]: where the CAD file the part came from places its solid."""
    return _read_cad_cached(Path(part.source), part.units, part.tolerance).solid(part.solid).T_file_solid


def _read_cad_cached(path: Path, units: str, tolerance: float | None):
    stat = path.stat() if path.is_file() else None
    key = (str(path.resolve()), stat and (stat.st_mtime_ns, stat.st_size), units, tolerance)
    if key not in _CAD_FILES:
        if len(_CAD_FILES) >= 8:  # an assembly's parts share one file; keep a few files read
            _CAD_FILES.pop(next(iter(_CAD_FILES)))
        _CAD_FILES[key] = read_cad(path, 1.0 / UNITS_TO_METRES[units], tolerance)
    return _CAD_FILES[key]


_CAD_FILES: dict[tuple, object] = {}
