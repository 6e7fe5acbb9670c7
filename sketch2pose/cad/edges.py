"""The drawable edges of a part: feature edges of a mesh (dihedral angle test) or of a CAD solid's
boundary representation (every non-smooth boundary between two faces), and the smooth edges
that become silhouettes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh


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


def chain_edges(edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def open_edges_to_draw(mesh: trimesh.Trimesh, feature_angle_deg: float) -> np.ndarray:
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


def _edge_set(mesh: trimesh.Trimesh, feature: np.ndarray, smooth: np.ndarray) -> EdgeSet:
    """The EdgeSet of `feature` edges (vertex pairs, chained here) and the adjacency edges marked `smooth`."""
    feature, chain_start = chain_edges(feature.astype(np.int64))
    silhouette = mesh.face_adjacency_edges[smooth].astype(np.int64)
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
        silhouette_normals=np.asarray(mesh.face_normals[mesh.face_adjacency[smooth]], float),
    )


def extract_edges(mesh: trimesh.Trimesh, feature_angle_deg: float = 30.0) -> EdgeSet:
    """Feature edges (dihedral angle above the threshold, plus open boundaries) and the smooth
    edges that may become silhouettes. Edges between coplanar triangles are never drawn."""
    angles = np.degrees(mesh.face_adjacency_angles)
    # A 180 deg "crease" is two coplanar faces folded onto each other (a degenerate sliver or
    # doubled face in an exported mesh), never a visible edge of a solid.
    folded = angles > 179.0
    is_feature = (angles > feature_angle_deg) & ~folded
    boundary = open_edges_to_draw(mesh, feature_angle_deg)
    feature = np.concatenate([mesh.face_adjacency_edges[is_feature], boundary.reshape(-1, 2)])
    # Coplanar triangles (subdivided flat faces) never make a silhouette; the finest real curved
    # tessellations (a million-triangle sphere) still bend by a few hundredths of a degree.
    return _edge_set(mesh, feature, (~is_feature) & (angles > 1e-3) & ~folded)


def brep_edges(mesh: trimesh.Trimesh, face_ids: np.ndarray, normals: np.ndarray, sharp_deg: float = 1.0) -> EdgeSet:
    """The drawable edges of a CAD solid's tessellation: the boundaries between two BREP faces
    where the surface bends (not the 30 deg dihedral test of a mesh: a fillet's tangent edge is
    not drawn, a 5 deg chamfer edge is), the open boundaries, and every other non-flat edge as a
    silhouette candidate.

    Args:
        mesh: the tessellation with vertices shared between faces (merged), in the part frame.
        face_ids: (T,) the BREP face each triangle belongs to.
        normals: (T, 3, 3) the exact surface normal of each triangle's face at each of its
            corners (from the CAD kernel: across a face boundary the two faces' normals at a
            shared point say whether the boundary is sharp, which tessellated normals cannot).
        sharp_deg: a face boundary is drawn where the two faces' normals differ by more [deg].
    """
    face_ids = np.asarray(face_ids)
    pairs, shared = mesh.face_adjacency, mesh.face_adjacency_edges
    across = np.flatnonzero(face_ids[pairs[:, 0]] != face_ids[pairs[:, 1]])
    faces = np.asarray(mesh.faces)
    bend = np.zeros(len(pairs))
    for k in range(2):  # each end of the shared edge
        v = shared[across, k]
        n0, n1 = (normals[pairs[across, side], np.argmax(faces[pairs[across, side]] == v[:, None], axis=1)] for side in range(2))
        cos = np.einsum("ij,ij->i", n0, n1) / np.maximum(np.linalg.norm(n0, axis=1) * np.linalg.norm(n1, axis=1), 1e-300)
        bend[across] = np.maximum(bend[across], np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    is_feature = bend > sharp_deg
    angles = np.degrees(mesh.face_adjacency_angles)
    boundary = open_edges_to_draw(mesh, 30.0)
    feature = np.concatenate([shared[is_feature], boundary.reshape(-1, 2)])
    return _edge_set(mesh, feature, ~is_feature & (angles > 1e-3) & (angles <= 179.0))
