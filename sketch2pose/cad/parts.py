"""Parts: meshes in their file's own frame, their units, symmetries and drawable edges."""

from __future__ import annotations

import logging
import warnings
import weakref
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import trimesh

from sketch2pose.cad.decimate import decimate
from sketch2pose.errors import MeshError, UnitsError, choices_message
from sketch2pose.geometry.symmetry import Symmetry

log = logging.getLogger(__name__)

UNITS_TO_METRES = {"mm": 1e-3, "m": 1.0}
MESH_FORMATS = (".stl", ".obj", ".ply")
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


@dataclass(frozen=True)
class EdgeSet:
    """The drawable edges of a mesh, in the part frame.

    Attributes:
        vertices: (V, 3) positions of the vertices the edges use [part units] (not the mesh's
            numbering: only the vertices of drawable edges are kept).
        feature: (F, 2) vertex ids of feature and boundary edges, chained: consecutive rows of a
            chain share a vertex (row i's end is row i+1's start).
        feature_chain_start: (F,) True where a new chain starts.
        silhouette_candidates: (S, 2) vertex ids of smooth (non-feature, non-flat) edges.
        silhouette_normals: (S, 2, 3) unit normals of the two faces beside each candidate.
    """

    vertices: np.ndarray
    feature: np.ndarray
    feature_chain_start: np.ndarray
    silhouette_candidates: np.ndarray
    silhouette_normals: np.ndarray


def _chain_edges(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Order and orient undirected edges into chains; returns (edges (E,2), chain_start (E,))."""
    if len(edges) == 0:
        return edges.reshape(0, 2), np.zeros(0, bool)
    adjacency: dict[int, list[int]] = {}
    for i, (a, b) in enumerate(edges):
        adjacency.setdefault(int(a), []).append(i)
        adjacency.setdefault(int(b), []).append(i)
    used = np.zeros(len(edges), bool)
    out: list[tuple[int, int]] = []
    start: list[bool] = []
    # Open chains start at ends or junctions (degree != 2); what is left are closed loops.
    seeds = [v for v, es in adjacency.items() if len(es) != 2] + list(adjacency)
    for seed in seeds:
        for first in adjacency[seed]:
            if used[first]:
                continue
            v, e, new = seed, first, True
            while e is not None and not used[e]:
                used[e] = True
                a, b = (int(x) for x in edges[e])
                nxt_v = b if a == v else a
                out.append((v, nxt_v))
                start.append(new)
                new = False
                v = nxt_v
                nbrs = adjacency[v]
                e = next((x for x in nbrs if not used[x]), None) if len(nbrs) == 2 else None
    return np.asarray(out, dtype=np.int64), np.asarray(start, bool)


def _open_edges_to_draw(mesh: trimesh.Trimesh, feature_angle_deg: float) -> np.ndarray:
    """Open (one-face) edges worth drawing.

    Exported meshes often have T-junctions: an edge of one triangle meets two shorter edges of
    its neighbours, so all three look open although the surface is closed there. Such an edge is
    covered by collinear open edges; it is drawn only when the faces meeting along it form a
    crease. Truly open boundaries are always drawn.
    """
    groups = trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
    if len(groups) == 0:
        return np.zeros((0, 2), np.int64)
    edges = mesh.edges_sorted[groups]
    normals = mesh.face_normals[mesh.edges_face[groups]]
    v = np.asarray(mesh.vertices, float)
    a, b = v[edges[:, 0]], v[edges[:, 1]]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    u = d / np.maximum(length, 1e-300)[:, None]
    tol = 1e-6 * float(np.linalg.norm(mesh.extents))
    keep = np.ones(len(edges), bool)
    cos_crease = np.cos(np.radians(feature_angle_deg))
    for start in range(0, len(edges), 512):
        i = np.arange(start, min(start + 512, len(edges)))
        # Distance of the other edges' endpoints from edge i's line, and their extent along it.
        ra, rb = a[None] - a[i, None], b[None] - a[i, None]
        ta, tb = (ra * u[i, None]).sum(-1), (rb * u[i, None]).sum(-1)
        off_a = np.linalg.norm(ra - ta[..., None] * u[i, None], axis=-1)
        off_b = np.linalg.norm(rb - tb[..., None] * u[i, None], axis=-1)
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
        overlap = np.minimum(hi, length[i, None]) - np.maximum(lo, 0.0)
        partner = (off_a < tol) & (off_b < tol) & (overlap > tol)
        partner[np.arange(len(i)), i] = False
        covered = np.where(partner, overlap, 0.0).sum(1) >= length[i] - 10 * tol
        flat = np.where(partner, normals[i] @ normals.T >= cos_crease, True).all(1)
        keep[i[covered & flat]] = False
    return edges[keep]


def extract_edges(mesh: trimesh.Trimesh, feature_angle_deg: float = 30.0) -> EdgeSet:
    """Feature edges (dihedral angle above the threshold, plus open boundaries) and the smooth
    edges that may become silhouettes. Edges between coplanar triangles are never drawn."""
    angles = np.degrees(mesh.face_adjacency_angles)
    adj_edges = mesh.face_adjacency_edges
    # A 180 deg "crease" is two coplanar faces folded onto each other (a degenerate sliver or
    # doubled face in an exported mesh), never a visible edge of a solid.
    folded = angles > 179.0
    is_feature = (angles > feature_angle_deg) & ~folded
    boundary = _open_edges_to_draw(mesh, feature_angle_deg)
    feature = np.concatenate([adj_edges[is_feature], boundary.reshape(-1, 2)]).astype(np.int64)
    feature, chain_start = _chain_edges(feature)
    # Coplanar triangles (subdivided flat faces) never make a silhouette; the finest real curved
    # tessellations (a million-triangle sphere) still bend by a few hundredths of a degree.
    smooth = (~is_feature) & (angles > 1e-3) & ~folded
    normals = mesh.face_normals[mesh.face_adjacency[smooth]]
    silhouette = adj_edges[smooth].astype(np.int64)
    # Only the vertices of drawable edges are kept (renumbered): a drawing projects every vertex
    # of the set, and most of a fine mesh's vertices lie inside flat or smooth patches.
    used = np.unique(np.concatenate([feature.ravel(), silhouette.ravel()]))
    renumber = np.zeros(len(mesh.vertices), np.int64)
    renumber[used] = np.arange(len(used))
    return EdgeSet(
        vertices=np.asarray(mesh.vertices, float)[used],
        feature=renumber[feature],
        feature_chain_start=chain_start,
        silhouette_candidates=renumber[silhouette],
        silhouette_normals=np.asarray(normals, float),
    )


@dataclass(frozen=True, eq=False)
class Part:
    """A rigid part. Its frame is the mesh file's own frame: poses map file coordinates to world.

    Attributes:
        name: unique name in an assembly.
        mesh: the mesh in the file frame [units].
        units: "mm" or "m".
        symmetry: the declared rotational symmetry.
        source: the file it came from (None for meshes made in code).
        feature_angle_deg: dihedral angle above which an edge is drawn [deg].
    """

    name: str
    mesh: trimesh.Trimesh
    units: str = "mm"
    symmetry: Symmetry = field(default_factory=Symmetry)
    source: Path | None = None
    feature_angle_deg: float = 30.0

    @cached_property
    def edges(self) -> EdgeSet:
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
        return Part(self.name, mesh, units, sym, self.source, self.feature_angle_deg)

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


def _read_mesh(path: Path) -> trimesh.Trimesh:
    if not path.is_file():
        raise MeshError(f"mesh file not found: {path}; expected an existing {'/'.join(MESH_FORMATS)} file")
    if path.suffix.lower() not in MESH_FORMATS:
        raise MeshError(choices_message("mesh format", path.suffix, MESH_FORMATS) + f" (file {path})")
    size = path.stat().st_size
    if size == 0:
        raise MeshError(f"mesh file {path} is empty (0 bytes); expected triangles")
    if size > MAX_MESH_BYTES:
        raise MeshError(f"mesh file {path} is {size / 2**20:.0f} MiB, over the {MAX_MESH_BYTES // 2**20} MiB limit; decimate it")
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types on corrupt input
        raise MeshError(f"could not read mesh {path}: {exc}; expected a valid {path.suffix.upper()[1:]} file") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(getattr(loaded, "faces", ())) == 0:
        raise MeshError(f"mesh {path} holds no triangles; expected a surface mesh")
    if len(loaded.faces) > MAX_TRIANGLES:
        raise MeshError(f"mesh {path} has {len(loaded.faces)} triangles, over the {MAX_TRIANGLES} limit; decimate it")
    return loaded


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
    clean = trimesh.Trimesh(vertices, faces, process=True, validate=False)
    clean.remove_unreferenced_vertices()
    extent = clean.bounds[1] - clean.bounds[0]
    if len(clean.faces) == 0 or np.sort(extent)[0] <= 1e-9 * max(extent.max(), 1e-30):
        raise MeshError(f"{label} has zero volume (extent {extent.tolist()} {units}); expected a solid")
    centred = clean.vertices - clean.vertices.mean(axis=0)
    spread = np.linalg.svd(centred[:: max(1, len(centred) // 20000)], compute_uv=False)
    if len(spread) < 3 or spread[2] <= 1e-9 * spread[0]:
        raise MeshError(f"{label} is flat (all its vertices lie in one plane); expected a solid")
    if clean.is_watertight and abs(clean.volume) <= 1e-12 * extent.prod():
        raise MeshError(f"{label} has zero volume; expected a closed solid")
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
) -> Part:
    """Load an STL, OBJ or PLY mesh as a Part in the file's own frame.

    Args:
        path: the mesh file.
        units: the unit of the file's coordinates, "mm" or "m".
        name: the part name (default: the file stem).
        symmetry: the declared symmetry (default none).
        feature_angle_deg: dihedral angle above which an edge is drawn [deg].
    """
    check_units(units)
    path = Path(path)
    mesh = _read_mesh(path)
    return make_part(name or path.stem, mesh, units, symmetry, path, feature_angle_deg)
