"""Refinement by model-based edge tracking (RAPID; Drummond and Cipolla 2002): Levenberg-Marquardt
on the distances between the part's projected edges and the sketch's lines.

The part's drawable edges (feature edges and the silhouettes at the current rotation) are sampled
about every `spacing_px` in the image; with the orthographic camera a sample X (world) projects to
    col = w/2 + right . (X - c) / s,   row = h/2 - up . (X - c) / s    (s = units_per_px).
The pose moves by x = (t_r, t_u, phi_r, phi_u, phi_v): a translation in the drawing plane [px]
and a rotation about the part centre c_p by omega = (phi / rho) in camera axes [rad]
(rho = the part's radius [px], so that every parameter moves the drawing by about a pixel),
    X' = exp([omega]_x) (X - c_p) + c_p + s (t_r right + t_u up).
Two residual terms, pooled like the solver's drawing distance (`moved_part_distance`), both
against the sketch's sub-pixel line centres q with normals n (`sketch2pose.drawing.centres`):
  forward: each projected sample p against its nearest centre q (a k-d tree): r = n . (p - q)
      within NEAR_PX of the line (sliding along it costs nothing), else |p - q|; samples the
      drawing marks hidden count half;
  reverse: each sketch centre that no placed part explains against its nearest projected sample,
      by the same rule.
The Jacobians are n . dp/dx (or the unit vector's), analytic from the projection.
Each residual is weighted by Huber's rule (delta = 1 px): a line the sketch lacks, or one of a
part not yet placed, pulls with a constant force instead of a quadratic one. Visibility comes from
one drawing per round of steps (its depth); trial steps reuse it. The same drawing gives the
solver's drawing distance, and a round that makes it worse is undone.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from sketch2pose.drawing.render import silhouettes, visible_samples
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_about_centre
from sketch2pose.solver.scoring import Scorer

HUBER_PX = 1.0
NEAR_PX = 2.0
HIDDEN_WEIGHT = 0.5
MAX_REVERSE = 2000  # unexplained sketch pixels used (evenly strided): the reverse term's cost


@dataclass(frozen=True)
class TrackResult:
    """The end of one edge-tracking run.

    Attributes:
        T: (4, 4) the refined T_world_part [units].
        distance: the solver's drawing distance at T (`Scorer.score`) [px].
        iterations: accepted Levenberg-Marquardt steps.
        renders: drawings made.
    """

    T: np.ndarray
    distance: float
    iterations: int
    renders: int


def _segment_samples(vertices: np.ndarray, ids: np.ndarray, spacing: float) -> np.ndarray:
    """Points every `spacing` [units] of arc length along the segments (vertex ids (E, 2)) laid end
    to end: the density does not grow with the tessellation (a rim in 25 000 tiny segments gets
    the samples of its length, not two per segment)."""
    if len(ids) == 0:
        return np.zeros((0, 3))
    a, b = vertices[ids[:, 0]], vertices[ids[:, 1]]
    length = np.linalg.norm(b - a, axis=1)
    ends = np.cumsum(length)
    s = np.arange(0.5 * spacing, ends[-1], spacing)
    seg = np.minimum(np.searchsorted(ends, s, side="right"), len(ids) - 1)
    t = (s - (ends[seg] - length[seg])) / np.maximum(length[seg], 1e-300)
    return a[seg] + np.clip(t, 0.0, 1.0)[:, None] * (b[seg] - a[seg])


def _feature_samples(part, spacing: float) -> np.ndarray:
    """Feature-edge samples of a part (they do not depend on the pose), made once per part and
    spacing; weak keys: they go with the part."""
    made = _FEATURES.setdefault(part, {})
    key = round(spacing, 12)
    if key not in made:
        made[key] = _segment_samples(part.edges.vertices, part.edges.feature, spacing)
    return made[key]


_FEATURES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _point_to_line(P, lines, tree, dP, sample_side: bool, dist=None):
    """Residuals between projected samples P (N, 2) and line centres, and their Jacobians.

    sample_side: each sample against its nearest centre q (found in `tree`); else each centre of
    `lines` against its sample P (given with `dist`). Near a line (|P - q| <= NEAR_PX) the
    residual is the signed distance along the line's normal at q, n . (P - q) (sliding along the
    line costs nothing); farther away, the plain distance |P - q|.
    """
    if sample_side:
        dist, k = tree.query(P)
        q, n = lines.points[k], lines.normals[k]
    else:
        q, n = lines.points, lines.normals
    e = P - q
    near = dist <= NEAR_PX
    unit = e / np.maximum(dist, 1e-9)[:, None]
    direction = np.where(near[:, None], n, unit)
    r = np.where(near, (n * e).sum(1), dist)
    J = None if dP is None else direction[:, 0:1] * dP[:, 0] + direction[:, 1:2] * dP[:, 1]
    return r, J


def _huber_weights(r: np.ndarray) -> np.ndarray:
    a = np.abs(r)
    return np.where(a <= HUBER_PX, 1.0, HUBER_PX / np.maximum(a, 1e-12))


def _huber(r: np.ndarray) -> np.ndarray:
    a = np.abs(r)
    return np.where(a <= HUBER_PX, 0.5 * a * a, HUBER_PX * (a - 0.5 * HUBER_PX))


class EdgeTracker:
    """Levenberg-Marquardt edge tracking of one part against a step's sketch (module docstring)."""

    def __init__(self, scorer: Scorer, part, cam: CameraSpec, spacing_px: float = 1.0) -> None:
        self.scorer, self.part, self.cam = scorer, part, cam
        self.axes = cam.axes
        self.spacing = spacing_px * cam.units_per_px
        self.rho = max(0.5 * part.size / cam.units_per_px, 1.0)
        self.lines = scorer.centres
        self.line_tree = cKDTree(self.lines.points)
        u = scorer.unexplained
        self.u = u.subset(np.arange(0, len(u.points), max(1, int(np.ceil(len(u.points) / MAX_REVERSE)))))
        self.tolerance = scorer.renderer.style.depth_tolerance_px * cam.units_per_px

    # -- the model ------------------------------------------------------------------------------
    def samples(self, T: np.ndarray) -> np.ndarray:
        """Edge samples of the part at T, in the part frame (N, 3) [units]."""
        sil = silhouettes(self.part.edges, T[:3, :3], self.cam.view_dir)
        silhouette = _segment_samples(self.part.edges.vertices, sil, self.spacing)
        return np.concatenate([_feature_samples(self.part, self.spacing), silhouette])

    def moved(self, T: np.ndarray, x: np.ndarray) -> np.ndarray:
        """T moved by the parameters x (module docstring)."""
        omega = (x[2:] / self.rho) @ self.axes
        R = Rotation.from_rotvec(omega).as_matrix() @ T[:3, :3]
        c = T[:3, :3] @ self.part.centre + T[:3, 3]
        c = c + self.cam.units_per_px * (x[0] * self.axes[0] + x[1] * self.axes[1])
        return pose_about_centre(self.part.centre, R, c)

    def residuals(self, T: np.ndarray, pts: np.ndarray, weight: np.ndarray, jacobian: bool):
        """(r, w, J) of the forward and reverse terms at T for part-frame samples `pts` with
        per-sample weights."""
        X = pts @ T[:3, :3].T + T[:3, 3]
        P = self.cam.project(X)[:, :2]
        dP = self.projection_jacobian(X, T) if jacobian else None  # (N, 2, 5)
        r_f, J_f = _point_to_line(P, self.lines, self.line_tree, dP, sample_side=True)
        r, w, J = [r_f], [weight], [J_f]
        if len(self.u.points):
            dist, k = cKDTree(P).query(self.u.points)
            if self.scorer.reverse_cap is not None:
                # Lines of parts still to come: only those near the part pull on it.
                keep = dist <= self.scorer.reverse_cap
                dist, k = dist[keep], k[keep]
            u = self.u if self.scorer.reverse_cap is None else self.u.subset(np.flatnonzero(keep))
            r_u, J_u = _point_to_line(P[k], u, None, None if dP is None else dP[k], sample_side=False, dist=dist)
            r.append(r_u)
            w.append(np.ones(len(r_u)))
            J.append(J_u)
        return np.concatenate(r), np.concatenate(w), (np.concatenate(J) if jacobian else None)

    def projection_jacobian(self, X: np.ndarray, T: np.ndarray) -> np.ndarray:
        """d(col, row)/dx at world points X (N, 3) -> (N, 2, 5)."""
        right, up = self.axes[0], self.axes[1]
        s = self.cam.units_per_px
        c = T[:3, :3] @ self.part.centre + T[:3, 3]
        d = X - c
        out = np.zeros((len(X), 2, 5))
        out[:, 0, 0] = 1.0
        out[:, 1, 1] = -1.0
        for k in range(3):
            v = np.cross(self.axes[k], d) / self.rho  # dX / dphi_k
            out[:, 0, 2 + k] = v @ right / s
            out[:, 1, 2 + k] = -(v @ up) / s
        return out

    def cost(self, r: np.ndarray, w: np.ndarray) -> float:
        return float((w * _huber(r)).sum() / max(w.sum(), 1e-12))

    # -- the solve ------------------------------------------------------------------------------
    def track(self, T0: np.ndarray, iterations: int = 10, inner: int = 4) -> TrackResult:
        """Refine T0 with at most `iterations` drawings; after each, up to `inner` Levenberg-Marquardt
        steps with that drawing's samples and visibility (trial poses cost no drawing: the
        silhouettes and hidden lines change little over a step). Each drawing also gives the
        solver's drawing distance, which has the last word: when a round of steps made it worse
        (the edge model's nearest lines can belong to another part where lines crowd), the pose
        before it is kept and tracking stops."""
        T = np.asarray(T0, float).copy()
        lam, renders, accepted = 1e-3, 0, 0
        T_best, d_best = T, float("inf")
        for _ in range(iterations):
            drawing = self.scorer.draw(T)
            renders += 1
            d = self.scorer.score(drawing, T)
            if d > d_best:
                break
            T_best, d_best = T, d
            pts = self.samples(T)
            P = self.cam.project(pts @ T[:3, :3].T + T[:3, 3])
            # Hidden edges count half where the sketch draws them, not at all where it does not.
            hidden_weight = HIDDEN_WEIGHT if self.scorer.hidden else 0.0
            weight = np.where(visible_samples(P, drawing.depth, self.tolerance), 1.0, hidden_weight)
            moved = np.zeros(5)
            for _ in range(inner):
                x, T_new, _, lam = self._step(T, pts, weight, lam)
                if x is None:
                    break
                T, moved, accepted = T_new, moved + x, accepted + 1
                if np.abs(x).max() < 0.01:
                    break
            if np.abs(moved).max() < 0.01:
                break
        return TrackResult(T_best, d_best, accepted, renders)

    def _step(self, T: np.ndarray, pts: np.ndarray, weight: np.ndarray, lam: float):
        """One damped Gauss-Newton step (IRLS weights); (x, T', cost', lam') or (None, T, cost, lam)."""
        r, w, J = self.residuals(T, pts, weight, jacobian=True)
        cost = self.cost(r, w)
        wr = w * _huber_weights(r)
        H = J.T @ (wr[:, None] * J)
        g = J.T @ (wr * r)
        for _ in range(6):
            A = H + lam * (np.diag(np.diag(H)) + 1e-9 * np.eye(5))
            try:
                x = np.linalg.solve(A, -g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            T_try = self.moved(T, x)
            c_try = self.cost(*self.residuals(T_try, pts, weight, jacobian=False)[:2])
            if c_try < cost:
                return x, T_try, c_try, max(lam * 0.3, 1e-7)
            lam *= 5.0
        return None, T, cost, lam


def track_edges(scorer: Scorer, T0: np.ndarray, part, cam: CameraSpec, iterations: int = 10) -> TrackResult:
    """`EdgeTracker(scorer, part, cam).track(T0, iterations)`."""
    return EdgeTracker(scorer, part, cam).track(T0, iterations)
