"""The drawable edges of a part: feature edges of a mesh (dihedral angle test) or of a CAD solid's
boundary representation (every non-smooth boundary between two faces), and the smooth edges
that become silhouettes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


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
    """Order and orient undirected edges into chains; returns (edges (E,2), chain_start (E,)).

    A chain runs through vertices of degree 2 and ends at ends and junctions; chains are found
    from those (the vertex named first by `edges` first, there by edge order), then the closed
    loops (from their first-named vertex, along their lower edge). All in array operations
    (pointer jumping): a fine mesh has 10^5 feature edges."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n_e = len(edges)
    if n_e == 0:
        return edges.reshape(0, 2), np.zeros(0, bool)
    flat = edges.ravel()  # incidence k: edge k // 2 at vertex flat[k]; k ^ 1 is the edge's other end
    ks = np.arange(2 * n_e)
    deg = np.bincount(flat)
    uniq, first_seen = np.unique(flat, return_index=True)
    rank = np.zeros(len(deg), np.int64)
    rank[uniq] = first_seen  # the order in which the edges name the vertices
    order = np.argsort(flat, kind="stable")
    v_sorted = flat[order]
    head = np.flatnonzero(np.r_[True, v_sorted[1:] != v_sorted[:-1]])
    two = head[deg[v_sorted[head]] == 2]
    pair = np.full(2 * n_e, -1, np.int64)  # the other incidence at a vertex of degree 2
    pair[order[two]], pair[order[two + 1]] = order[two + 1], order[two]
    a, b = order[two] // 2, order[two + 1] // 2
    _, comp_of_edge = connected_components(coo_matrix((np.ones(len(a)), (a, b)), shape=(n_e, n_e)), directed=False)
    comp = comp_of_edge[ks // 2]
    # Each chain starts at an end or junction (degree != 2), the first-named vertex first and
    # there the lowest edge; a closed loop at its first-named vertex, by its lower edge.
    is_end = deg[flat] != 2
    n_c = int(comp_of_edge.max()) + 1
    has_end = np.bincount(comp[is_end], minlength=n_c) > 0
    cand = is_end | ~has_end[comp]
    best = np.full(n_c, np.iinfo(np.int64).max)
    np.minimum.at(best, comp[cand], (rank[flat] * (2 * n_e) + ks)[cand])
    start_k = best % (2 * n_e)
    loop = ~has_end
    cut = start_k[loop]  # a loop is cut open at its start vertex
    other = pair[cut]
    pair[cut] = -1
    pair[other[other >= 0]] = -1
    succ = pair[ks ^ 1]  # leave edge k // 2 by its other end and enter the next edge there
    # List ranking by pointer jumping: steps to the chain's end, and its last incidence.
    dist = (succ >= 0).astype(np.int64)
    last = np.where(succ >= 0, succ, ks)
    jump = succ.copy()
    ok = jump >= 0
    while ok.any():
        j = jump[ok]
        dist[ok] += dist[j]
        last[ok] = last[j]
        jump[ok] = jump[j]
        ok = jump >= 0
    # The chains in the order they were found: those with ends first, by their start.
    found = np.lexsort((start_k // 2, rank[flat[start_k]], loop))
    chain_no = np.full(2 * n_e, -1, np.int64)
    chain_no[last[start_k[found]]] = np.arange(n_c)
    c = chain_no[last]
    sel = np.flatnonzero(c >= 0)  # the incidences walked from each start (not the chains run backwards)
    sel = sel[np.lexsort((-dist[sel], c[sel]))]
    cs = c[sel]
    return np.stack([flat[sel], flat[sel ^ 1]], axis=1), np.r_[True, cs[1:] != cs[:-1]]


# Feature edges beyond which a part is a fine (vendor) tessellation whose chains are simplified.
FINE_FEATURE_EDGES = 20_000
SIMPLIFY_TOLERANCE = 1e-4  # the simplified chains' largest deviation [part sizes]: 0.05 px at 448 px


def _kept_points(pts: np.ndarray, tol: float) -> np.ndarray:
    """Douglas-Peucker on one open polyline (N, 3): the indices kept so that every dropped point
    lies within tol of the segment between its kept neighbours [units]."""
    keep = np.zeros(len(pts), bool)
    keep[[0, -1]] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, d = pts[i], pts[j] - pts[i]
        q = pts[i + 1 : j] - a
        dd = float(d @ d)
        if dd > 0:
            t = np.clip(q @ d / dd, 0.0, 1.0)
            off = np.linalg.norm(q - t[:, None] * d, axis=1)
        else:
            off = np.linalg.norm(q, axis=1)
        k = int(np.argmax(off))
        if off[k] > tol:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return np.flatnonzero(keep)


def simplify_chains(
    vertices: np.ndarray, feature: np.ndarray, chain_start: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """Chained feature edges (as `chain_edges` gives them) with each chain's points thinned by
    Douglas-Peucker to within tol [units]: a fine tessellation's circle of 25 000 sub-pixel edges
    becomes about a hundred, drawn the same. A closed chain keeps its start and its farthest point."""
    starts = np.flatnonzero(chain_start)
    ends = np.append(starts[1:], len(feature))
    out_e, out_s = [], []
    for a, b in zip(starts, ends, strict=True):
        ids = np.append(feature[a:b, 0], feature[b - 1, 1])
        pts = vertices[ids]
        if ids[0] == ids[-1] and len(ids) > 3:  # a loop: split where it is farthest from its start
            m = int(np.argmax(np.linalg.norm(pts - pts[0], axis=1)))
            kept = np.concatenate([_kept_points(pts[: m + 1], tol), m + _kept_points(pts[m:], tol)[1:]])
        else:
            kept = _kept_points(pts, tol)
        k = ids[kept]
        out_e.append(np.stack([k[:-1], k[1:]], axis=1))
        out_s.append(np.arange(len(k) - 1) == 0)
    return np.concatenate(out_e), np.concatenate(out_s)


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
    if len(feature) > FINE_FEATURE_EDGES:
        size = float(np.linalg.norm(mesh.extents))
        feature, chain_start = simplify_chains(np.asarray(mesh.vertices, float), feature, chain_start, SIMPLIFY_TOLERANCE * size)
    silhouette = mesh.face_adjacency_edges[smooth].astype(np.int64)
    # Only the vertices of drawable edges are kept (renumbered): a drawing projects every vertex
    # of the set, and most of a fine mesh's vertices lie inside flat or smooth patches.
    used = np.flatnonzero(np.bincount(np.concatenate([feature.ravel(), silhouette.ravel()]), minlength=len(mesh.vertices)))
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
