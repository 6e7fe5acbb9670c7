"""Coarser copies of fine meshes, with a bounded error: vertex clustering.

A vendor's mesh of a small part may have hundreds of thousands of sliver triangles (a cylinder
tessellated in 25 000 steps); collision queries and depth buffers need far fewer. Clustering
merges the vertices within each cell of a cubic grid into their mean and drops the triangles that
collapse: every vertex moves by less than the cell's diagonal, it takes one pass over the mesh,
and it does not stall on slivers (quadric decimation, `fast_simplification`, returned such a mesh
unreduced after 70 s). The price: where a cell pinches a thin wall the copy may not be watertight
(the contact rule's inside test then errs on the few rays through that spot).
"""

from __future__ import annotations

import numpy as np
import trimesh


def cluster_vertices(mesh: trimesh.Trimesh, cell: float) -> trimesh.Trimesh:
    """The mesh with its vertices merged per cell of a grid of spacing `cell` [units] (see above)."""
    v = np.asarray(mesh.vertices, float)
    f = np.asarray(mesh.faces, np.int64)
    key = np.floor((v - v.min(axis=0)) / cell).astype(np.int64)
    _, cluster, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    cluster = cluster.ravel()
    merged = np.zeros((len(counts), 3))
    np.add.at(merged, cluster, v)
    merged /= counts[:, None]
    faces = cluster[f]
    keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    faces = faces[keep]
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)  # a face and its double
    return trimesh.Trimesh(merged, faces[np.sort(first)], process=True)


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
