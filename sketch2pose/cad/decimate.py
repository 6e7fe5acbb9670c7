"""Coarser copies of fine meshes, with a bounded error: vertex clustering.

A vendor's mesh of a small part may have hundreds of thousands of sliver triangles (a cylinder
tessellated in 25 000 steps); collision queries and depth buffers need far fewer. Clustering
merges the vertices within each cell of a cubic grid into their mean and drops the triangles that
collapse: every vertex moves by less than the cell's diagonal, it takes one pass over the mesh,
and it does not stall on slivers (quadric decimation, `fast_simplification`, returned such a mesh
unreduced after 70 s). The price: where a cell pinches a thin wall the copy may not be watertight
(the contact rule's inside test then errs on the few rays through that spot).

Also here: the merge of an STL's per-face vertex copies into a shared-vertex mesh.
"""

from __future__ import annotations

import numpy as np
import trimesh


def merge_vertices(vertices: np.ndarray, faces: np.ndarray, digits: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) with the vertices equal to `digits` decimals merged (the per-face copies
    of an STL), kept in order of first use and at their first coordinates: what trimesh's
    process=True gives, to the bit, by one stable lexsort (trimesh hashes float rows, ~3x slower
    on a 300k-triangle part). Unreferenced vertices are dropped."""
    v = np.asarray(vertices, float)
    used = np.flatnonzero(np.bincount(np.asarray(faces, np.int64).ravel(), minlength=len(v)))
    q = np.round(v[used] * 10.0**digits).astype(np.int64)
    order = np.lexsort((q[:, 2], q[:, 1], q[:, 0]))  # stable: a group's first row is its first use
    qs = q[order]
    new = np.ones(len(q), bool)
    new[1:] = (qs[1:] != qs[:-1]).any(axis=1)
    gid = np.empty(len(q), np.int64)
    gid[order] = np.cumsum(new) - 1
    first = order[new]  # per group, the smallest index into `used`
    by_use = np.argsort(first)
    rank = np.empty_like(by_use)
    rank[by_use] = np.arange(len(by_use))
    remap = np.full(len(v), -1, np.int64)
    remap[used] = rank[gid]
    return v[used[first[by_use]]], remap[np.asarray(faces, np.int64)]


def cluster_vertices(mesh: trimesh.Trimesh, cell: float) -> trimesh.Trimesh:
    """The mesh with its vertices merged per cell of a grid of spacing `cell` [units] (see above)."""
    v = np.asarray(mesh.vertices, float)
    f = np.asarray(mesh.faces, np.int64)
    cells = np.floor((v - v.min(axis=0)) / cell).astype(np.int64)
    n = cells.max(axis=0) + 1
    # One integer per cell (and per sorted face below): 1-D np.unique is ~30x faster than rows,
    # and orders them the same way (lexicographically).
    if float(n.prod()) < 2.0**62:
        key = (cells[:, 0] * n[1] + cells[:, 1]) * n[2] + cells[:, 2]
        _, cluster, counts = np.unique(key, return_inverse=True, return_counts=True)
    else:
        _, cluster, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    cluster = cluster.ravel()
    merged = np.zeros((len(counts), 3))
    np.add.at(merged, cluster, v)
    merged /= counts[:, None]
    faces = cluster[f]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    faces = faces[keep]
    s = np.sort(faces, axis=1)
    m = len(counts)
    rows = (s[:, 0] * m + s[:, 1]) * m + s[:, 2] if float(m) ** 3 < 2.0**62 else s
    _, first = np.unique(rows, axis=0 if rows.ndim == 2 else None, return_index=True)  # a face and its double
    # The cluster means are distinct points and the faces distinct, non-degenerate triangles:
    # trimesh's processing (a float merge of the vertices) would find nothing to do.
    out = trimesh.Trimesh(merged, faces[np.sort(first)], process=False)
    out.remove_unreferenced_vertices()
    return out


def decimate(mesh: trimesh.Trimesh, max_faces: int) -> trimesh.Trimesh:
    """A copy with at most `max_faces` triangles (the mesh itself when it has no more): clustered
    on the coarsest grid needed, starting from the cell that leaves about max_faces triangles on
    its surface area (2 A / cell^2) and growing it by 20 % until few enough remain."""
    if len(mesh.faces) <= max_faces:
        return mesh
    cell = float(np.sqrt(2.0 * mesh.area / max_faces))
    out = cluster_vertices(mesh, cell)
    while len(out.faces) > max_faces:
        cell *= 1.2
        out = cluster_vertices(mesh, cell)
    return out
