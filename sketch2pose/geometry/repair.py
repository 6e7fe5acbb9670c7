"""Closing the cracks of exported meshes: T-junctions along edges.

Vendor STL files are often closed solids whose faces were tessellated apart: along an edge where
two faces meet, one side ends in a single long triangle edge and the other in several short ones
(a T-junction: the short edges' inner vertices lie on the long edge, which no face shares). The
mesh then has open edges though it has no hole, and is neither watertight nor a volume. Splitting
each long open edge at the open vertices lying on it, with a fan from the opposite corner of its
triangle, makes the two sides meet edge to edge; nothing moves, no triangle is added elsewhere.

A real hole (a missing face) is left as it is: its open vertices lie on no other open edge.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import cKDTree

CRACK_TOL = 1e-6  # an open vertex lies on an open edge within this share of the mesh's extent
MAX_PASSES = 8  # a triangle with several cracked edges is split once a pass


def close_cracks(mesh: trimesh.Trimesh, tol: float = CRACK_TOL) -> trimesh.Trimesh:
    """A copy of `mesh` with its T-junction cracks closed (see the module docstring).

    tol: distance of a vertex from an edge that counts as on it, as a share of the mesh's
    bounding-box diagonal. Returns the mesh unchanged (a copy) when it has no open edge.
    """
    vertices = np.asarray(mesh.vertices, float)
    faces = np.asarray(mesh.faces, np.int64).copy()
    eps = tol * float(np.linalg.norm(np.ptp(vertices, axis=0)) or 1.0)
    for _ in range(MAX_PASSES):
        edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
        sorted_edges = np.sort(edges, axis=1)
        open_rows = trimesh.grouping.group_rows(sorted_edges, require_count=1)
        if len(open_rows) == 0:
            break
        open_vertices = np.unique(edges[open_rows])
        P = vertices[open_vertices]
        # Only the open vertices within an edge's half length of its middle can lie on it: a
        # k-d tree keeps a mesh with many open edges (a surface, not a cracked solid) linear.
        a_all, b_all = vertices[edges[open_rows, 0]], vertices[edges[open_rows, 1]]
        radius = 0.5 * np.linalg.norm(b_all - a_all, axis=1) + eps
        near = cKDTree(P).query_ball_point(0.5 * (a_all + b_all), radius)
        replaced: dict[int, list[list[int]]] = {}
        for row, cand in zip(open_rows, near):
            face = int(row) // 3
            if len(cand) <= 2 or face in replaced:
                continue  # the edge's own ends only; or one split a face a pass (the rest next pass)
            u, v = edges[row]
            a, b = vertices[u], vertices[v]
            ab = b - a
            length2 = float(ab @ ab)
            if length2 <= eps * eps:
                continue
            idx = open_vertices[cand]
            Q = P[cand]
            t = (Q - a) @ ab / length2
            off = np.linalg.norm(Q - (a + np.outer(t, ab)), axis=1)
            on = (t > 1e-9) & (t < 1 - 1e-9) & (off <= eps) & (idx != u) & (idx != v)
            if not on.any():
                continue
            inner = idx[on][np.argsort(t[on])]
            c = int(faces[face][(int(row) % 3 + 2) % 3])  # the corner opposite edge (u, v)
            chain = [int(u), *map(int, inner), int(v)]
            replaced[face] = [[chain[i], chain[i + 1], c] for i in range(len(chain) - 1)]
        if not replaced:
            break
        keep = np.ones(len(faces), bool)
        keep[list(replaced)] = False
        faces = np.vstack([faces[keep], np.array([f for fan in replaced.values() for f in fan], np.int64)])
    return trimesh.Trimesh(vertices.copy(), faces, process=False)
