"""Mirror planes of a part: reflections x -> S (x - o) + o that map its surface onto itself.

A part drawn in orthographic projection and the same part reflected through the drawing plane
and back onto itself by one of its mirror planes draw the same wireframe (only the hidden lines
differ): the solver's mirror twins. A part may come in any frame (a vendor's mesh, a random one),
so the planes are searched where a symmetric part has them, not only square to its frame:

- the frame's coordinate planes through the bounding-box centre (a part modelled square to it);
- the planes square to the principal axes of its surface's second moment through its surface
  centroid: a mirror plane of a body is square to one of them wherever they are distinct;
- with a declared symmetry axis, the plane square to the axis through the centroid and the planes
  through the axis (any one for a round part, all being alike; for an n-fold part those found on
  a scan of the angle about the axis over one period, each polished to its best angle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from sketch2pose.geometry.symmetry import SurfaceDistance, Symmetry

SCAN_STEP_DEG = 1.5  # the scan of planes through an n-fold axis; each hit polished within a step


@dataclass(frozen=True)
class Mirror:
    """A reflection across the plane through `origin` square to `normal`, in the part frame.

    Attributes:
        normal: unit normal of the plane.
        origin: a point of the plane [part units].
    """

    normal: np.ndarray
    origin: np.ndarray

    @property
    def S(self) -> np.ndarray:
        """The reflection's linear part, I - 2 n n^T (3x3)."""
        return np.eye(3) - 2.0 * np.outer(self.normal, self.normal)

    def apply(self, points: np.ndarray) -> np.ndarray:
        """The points (N, 3) reflected across the plane [part units]."""
        return (points - self.origin) @ self.S + self.origin


def surface_axes(mesh) -> tuple[np.ndarray, np.ndarray]:
    """(centroid, axes): the area-weighted centroid of the surface and the eigenvectors (rows) of
    its second moment about it, exact over the triangles: for a triangle of area A and vertices
    v_i, the integral of x x^T is A / 12 (sum v_i v_i^T + (sum v_i)(sum v_i)^T)."""
    tri = np.asarray(mesh.triangles, float)
    area = np.asarray(mesh.area_faces, float)
    c = (area[:, None] * tri.mean(axis=1)).sum(0) / area.sum()
    v = tri - c
    s = v.sum(axis=1)
    M = np.einsum("f,fij->ij", area / 12.0, np.einsum("fki,fkj->fij", v, v) + np.einsum("fi,fj->fij", s, s))
    return c, np.linalg.eigh(M)[1].T


FACE_AXIS_DEG = 10.0  # faces whose normals lie this close to a principal axis pull it onto them [deg]


def principal_frame(mesh) -> np.ndarray:
    """R_part_principal (3, 3): the principal axes of the surface (`surface_axes`, smallest second
    moment first) as columns, a right-handed frame, each pulled onto the area-weighted mean normal
    of the faces within FACE_AXIS_DEG of it (the axes of a box with a boss off centre tilt a little
    from its faces' normals; the faces are what parts lie square on), the axis with the most such
    face area kept first and the others made square to it. Parts of a product lie square to each
    other's principal axes whatever frames their files use."""
    P = surface_axes(mesh)[1].T.copy()
    n = np.asarray(mesh.face_normals, float)
    w = np.asarray(mesh.area_faces, float)
    pulled, support = P.copy(), np.zeros(3)
    for i in range(3):
        c = n @ P[:, i]
        near = np.abs(c) >= np.cos(np.radians(FACE_AXIS_DEG))
        m = (w[near] * np.sign(c[near]))[:, None] * n[near]
        if near.any() and np.linalg.norm(m.sum(0)) > 0:
            pulled[:, i] = m.sum(0) / np.linalg.norm(m.sum(0))
            support[i] = w[near].sum()
    order = np.argsort(-support, kind="stable")
    a = pulled[:, order[0]]
    b = pulled[:, order[1]] - (pulled[:, order[1]] @ a) * a
    b /= np.linalg.norm(b)
    R = np.empty((3, 3))
    R[:, order[0]], R[:, order[1]] = a, b
    R[:, order[2]] = np.cross(a, b)
    if np.linalg.det(R) < 0:
        R[:, order[2]] *= -1.0
    return R


def _basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = axis / np.linalg.norm(axis)
    e1 = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(a, e1)


def mirror_planes(
    mesh, symmetry: Symmetry, box_centre: np.ndarray, tolerance: float = 0.005, samples: int = 1000
) -> list[Mirror]:
    """The mirror planes of the mesh (see the module docstring): those whose reflection puts the
    surface samples within `tolerance` x the size of the surface (mean; 4 x that for the 99th
    percentile), one of each plane found twice."""
    pts = np.asarray(mesh.sample(samples, seed=0))
    size = float(np.linalg.norm(np.ptp(np.asarray(mesh.bounds, float), axis=0)))
    nearest = SurfaceDistance(mesh)
    centroid, axes = surface_axes(mesh)
    candidates = [Mirror(e, np.asarray(box_centre, float)) for e in np.eye(3)]
    a = o = None
    if symmetry.kind != "none":
        a = np.asarray(symmetry.axis, float) / np.linalg.norm(symmetry.axis)
        o = np.asarray(symmetry.origin, float)
        o = o + ((centroid - o) @ a) * a
        # About a symmetry axis the second moment is round: the principal axes square to it lie
        # anywhere, and a plane a fraction of a degree off a mirror plane would pass the test.
        axes = [e for e in axes if abs(e @ a) > 0.1]
        candidates += [Mirror(a, o), Mirror(_basis(a)[0], o)] if symmetry.kind == "continuous" else [Mirror(a, o)]
    candidates += [Mirror(e, centroid) for e in axes]
    found: list[Mirror] = []

    def test(m: Mirror) -> None:
        if any(abs(m.normal @ f.normal) > 1 - 1e-6 and abs((m.origin - f.origin) @ f.normal) < 1e-3 * size for f in found):
            return
        if nearest.maps(m.apply(pts), tolerance * size, 4 * tolerance * size):
            found.append(m)

    for m in candidates:
        test(m)
    through_axis = a is not None and any(abs(f.normal @ a) < 1e-3 and abs((f.origin - o) @ f.normal) < 1e-3 * size for f in found)
    if symmetry.kind == "nfold" and not through_axis:
        # The scan costs a few hundred surface-distance queries: only for an n-fold part whose
        # frame and principal axes gave no plane through its axis (a part in a random frame).
        e1, e2 = _basis(a)
        for m in _axial_planes(pts, nearest, a, o, e1, e2, symmetry.n, tolerance * size):
            test(m)
    return found


def _axial_planes(
    pts: np.ndarray, nearest: SurfaceDistance, a: np.ndarray, o: np.ndarray, e1: np.ndarray, e2: np.ndarray, n: int, tol: float
) -> list[Mirror]:
    """Planes through the axis (a, o) at the angles over one period, 360 / n deg (a plane turned by
    the symmetry is a mirror plane too; a plane is the same turned by 180 deg), where the mean
    distance of the reflected samples dips below 3 tol on a scan, each polished to the angle of
    its least mean distance."""
    few = pts[:: max(1, len(pts) // 200)]

    def plane(theta: float) -> Mirror:
        return Mirror(np.cos(theta) * e1 + np.sin(theta) * e2, o)

    def cost(theta: float) -> float:
        return float(nearest(plane(theta).apply(few)).mean())

    step = np.radians(SCAN_STEP_DEG)
    thetas = np.arange(0.0, 2.0 * np.pi / max(n, 2), step)
    f = np.array([cost(t) for t in thetas])
    out = []
    for i in range(len(f)):
        if f[i] < 3 * tol and f[i] <= f[i - 1] and f[i] <= f[(i + 1) % len(f)]:
            best = minimize_scalar(cost, bounds=(thetas[i] - step, thetas[i] + step), method="bounded", options={"xatol": 1e-4})
            out.append(plane(float(best.x)))
    return out
