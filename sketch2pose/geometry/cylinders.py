"""Cylindrical surfaces of a mesh: the bores and the shafts that parts mate on.

Two adjacent facets of a faceted cylinder bend about a line parallel to its axis: their normals
n_1, n_2 are square to the axis a, so a is along n_1 x n_2, and both normal lines p_i + t_i n_i
(p_i a facet's centroid) pass through the axis. Seen along a they meet at the axis point c, at
t_1 = t_2 = +r from a bore's facets (their normals point into the hole, toward the axis) and -r
from a shaft's (outward). Every pair of adjacent facets that bends a little gives one such
(a, c, r, sign); the pairs of one cylinder agree, so cylinders are the clusters of that vote
(within a hundredth of the part's size and two degrees), kept where their facets go at least
half way round. Planes do not vote (no bend), sharp edges neither (over MAX_BEND_DEG), and a
sphere's or a cone's pairs scatter. A frame-free test: a vendor's mesh in any frame works alike.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

MIN_BEND_DEG, MAX_BEND_DEG = 0.5, 40.0  # bends of adjacent facets that vote [deg]
AXIS_TOL_DEG = 2.0  # votes this close in direction belong to one axis [deg]
POINT_TOL = 0.01  # ... and this close in axis point and radius [part sizes]
MIN_VOTES = 6  # fewer agreeing pairs: a fillet's strip or noise
MIN_COVERAGE = 0.5  # the part of a full turn (in 10 deg sectors) a cylinder's facets must cover
MAX_FACES = 60000  # larger meshes are searched on a decimated copy (`solver.mates.part_cylinders`)
# Votes are signed by a fixed direction (a and -a are one axis); one no CAD axis lies square to.
_REFERENCE = np.array([0.5773, 0.6123, 0.5404]) / np.linalg.norm([0.5773, 0.6123, 0.5404])


@dataclass(frozen=True)
class Cylinder:
    """A cylindrical surface of a part.

    Attributes:
        point: the axis point half-way along the surface [units].
        axis: the unit axis direction (sign arbitrary).
        radius: [units].
        length: the surface's extent along the axis [units].
        hole: True for a bore (the surface faces its axis), False for a shaft or boss.
        coverage: the part of a full turn its facets cover (0-1].
    """

    point: np.ndarray
    axis: np.ndarray
    radius: float
    length: float
    hole: bool
    coverage: float

    def moved(self, T: np.ndarray) -> Cylinder:
        """This cylinder of a part posed at T (4x4, the part's frame in the world)."""
        R, t = T[:3, :3], T[:3, 3]
        return Cylinder(R @ self.point + t, R @ self.axis, self.radius, self.length, self.hole, self.coverage)

    def coaxial(self, other: Cylinder, tolerance: float, angle_deg: float = 5.0) -> bool:
        """Whether the two axes lie on one line: parallel within angle_deg [deg] and each axis
        point within `tolerance` [units] of the other's line."""
        if abs(float(self.axis @ other.axis)) < np.cos(np.radians(angle_deg)):
            return False
        w = other.point - self.point
        return float(np.linalg.norm(w - (w @ self.axis) * self.axis)) <= tolerance

    def overlap(self, other: Cylinder) -> float:
        """How long the two surfaces run side by side along this axis [units]."""
        s = float((other.point - self.point) @ self.axis)
        return max(0.0, min(0.5 * self.length, s + 0.5 * other.length) - max(-0.5 * self.length, s - 0.5 * other.length))


def find_cylinders(mesh) -> list[Cylinder]:
    """The cylindrical surfaces of a triangle mesh (trimesh.Trimesh), largest area first."""
    normals = np.asarray(mesh.face_normals, float)
    centroids = np.asarray(mesh.triangles_center, float)
    size = float(np.linalg.norm(mesh.extents))
    pairs = np.asarray(mesh.face_adjacency)
    if len(pairs) == 0 or size <= 0:
        return []
    bend = np.degrees(np.asarray(mesh.face_adjacency_angles))
    pairs = pairs[(bend >= MIN_BEND_DEG) & (bend <= MAX_BEND_DEG)]
    if len(pairs) < MIN_VOTES:
        return []
    n1, n2 = normals[pairs[:, 0]], normals[pairs[:, 1]]
    a = np.cross(n1, n2)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    a *= np.where(a @ _REFERENCE < 0, -1.0, 1.0)[:, None]
    # Seen along a: p1 + t1 n1 = p2 + t2 n2, solved for (t1, t2) by least squares (n_i square to a).
    d = centroids[pairs[:, 1]] - centroids[pairs[:, 0]]
    d -= np.einsum("ij,ij->i", d, a)[:, None] * a
    c12 = np.einsum("ij,ij->i", n1, n2)
    b1, b2 = np.einsum("ij,ij->i", n1, d), np.einsum("ij,ij->i", n2, d)
    det = 1.0 - c12**2  # > 0: the normals bend by at least MIN_BEND_DEG
    t1 = (b1 - c12 * b2) / det
    t2 = (c12 * b1 - b2) / det
    c = centroids[pairs[:, 0]] + t1[:, None] * n1
    r = 0.5 * (np.abs(t1) + np.abs(t2))
    consistent = (np.sign(t1) == np.sign(t2)) & (np.abs(np.abs(t1) - np.abs(t2)) <= 0.1 * r) & (r < size)
    foot = c - np.einsum("ij,ij->i", c, a)[:, None] * a  # the axis line's point nearest the origin
    tol = POINT_TOL * size
    scale = tol / np.radians(AXIS_TOL_DEG)
    out = []
    for hole in (True, False):
        keep = np.flatnonzero(consistent & ((t1 > 0) == hole))
        if len(keep) < MIN_VOTES:
            continue
        features = np.hstack([a[keep] * scale, foot[keep], r[keep, None]])
        edges = cKDTree(features).query_pairs(tol * np.sqrt(3.0), output_type="ndarray")
        n = len(keep)
        graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n)) if len(edges) else coo_matrix((n, n))
        _, label = connected_components(graph, directed=False)
        for k in np.unique(label):
            votes = keep[label == k]
            if len(votes) >= MIN_VOTES:
                found = _fit(mesh, pairs[votes], a[votes], c[votes], hole)
                out += [(cyl.radius * cyl.length * cyl.coverage, cyl) for cyl in found]
    return [cyl for _, cyl in sorted(out, key=lambda x: -x[0])]


def _fit(mesh, pairs: np.ndarray, a: np.ndarray, c: np.ndarray, hole: bool) -> list[Cylinder]:
    """The cylinders of one cluster of votes: the mean axis through the mean axis point, split
    where its facets leave a gap along the axis (two bores on one line are two seats), each with
    the median distance of its facets' vertices from the line as radius and kept where its facets
    are square to the axis (nine in ten: a cone's are not, nor a sphere's band's) and cover at
    least MIN_COVERAGE of a turn."""
    axis = a.mean(axis=0)
    axis /= np.linalg.norm(axis)
    centre = c.mean(axis=0)
    faces = np.unique(pairs)
    tri = np.asarray(mesh.triangles, float)[faces]
    along = (tri - centre) @ axis  # (F, 3)
    lo, hi = along.min(axis=1), along.max(axis=1)
    order = np.argsort(lo)
    reach = np.maximum.accumulate(hi[order])
    gap = POINT_TOL * float(np.linalg.norm(mesh.extents))
    cuts = np.flatnonzero(lo[order][1:] > reach[:-1] + gap) + 1
    u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    out = []
    for seg in np.split(order, cuts):
        square = np.abs(np.asarray(mesh.face_normals, float)[faces[seg]] @ axis)
        if np.percentile(square, 90) > np.sin(np.radians(2.0 * AXIS_TOL_DEG)):
            continue  # a cone's facets, or a sphere's band's: not all square to the axis
        w = tri[seg].reshape(-1, 3) - centre
        radial = w - (w @ axis)[:, None] * axis
        radius = float(np.median(np.linalg.norm(radial, axis=1)))
        # Coverage: the 10 deg sectors about the axis that the facets' centroids fall in.
        p = tri[seg].mean(axis=1) - centre
        coverage = len(np.unique((np.degrees(np.arctan2(p @ v, p @ u)) // 10.0).astype(int))) / 36.0
        if coverage < MIN_COVERAGE or radius <= 0:
            continue
        s0, s1 = float(lo[seg].min()), float(hi[seg].max())
        out.append(Cylinder(centre + 0.5 * (s0 + s1) * axis, axis, radius, s1 - s0, hole, coverage))
    return out


# The cylinders of each mesh object (weak keys: they go with the mesh).
_FOUND: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def mesh_cylinders(mesh) -> list[Cylinder]:
    """`find_cylinders(mesh)`, once per mesh object."""
    if mesh not in _FOUND:
        _FOUND[mesh] = find_cylinders(mesh)
    return _FOUND[mesh]
