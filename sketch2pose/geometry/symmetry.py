"""Declared symmetries of a part: none, n-fold about an axis, or continuous about an axis."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose import schema
from sketch2pose.errors import ProblemError, choices_message

KINDS = ("none", "nfold", "continuous")
MAX_ORDER = 360  # an n-fold symmetry finer than 1 deg is declared "continuous"


@dataclass(frozen=True)
class Symmetry:
    """A rotational symmetry of a part, in the part's own (mesh-file) frame.

    Attributes:
        kind: "none", "nfold" or "continuous".
        axis: unit axis direction in the part frame (ignored for "none").
        origin: a point on the axis in the part frame [part units].
        n: the order of an n-fold symmetry (rotations by 360/n deg map the part onto itself).
    """

    kind: str = "none"
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    n: int = 1
    _axis_unit: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ProblemError(choices_message("symmetry kind", self.kind, KINDS))
        axis = np.asarray(self.axis, dtype=float)
        if axis.shape != (3,) or not np.isfinite(axis).all() or np.linalg.norm(axis) < 1e-9:
            raise ProblemError(f"symmetry axis must be a non-zero 3-vector, got {self.axis!r}")
        if np.asarray(self.origin, dtype=float).shape != (3,):
            raise ProblemError(f"symmetry origin must be a 3-vector, got {self.origin!r}")
        if self.kind == "nfold" and (int(self.n) != self.n or self.n < 2):
            raise ProblemError(f"an n-fold symmetry needs an integer n >= 2, got n={self.n!r}")
        object.__setattr__(self, "_axis_unit", axis / np.linalg.norm(axis))

    @classmethod
    def from_dict(cls, spec: dict | str | None) -> Symmetry:
        """Read `{"kind": "nfold", "axis": [0,0,1], "n": 4, "origin": [0,0,0]}` or "none"."""
        if spec is None or spec == "none":
            return cls()
        if not isinstance(spec, dict):
            raise ProblemError(f"a symmetry must be 'none' or a mapping with 'kind', got {spec!r}"[:200])
        spec = schema.mapping(spec, "symmetry", ProblemError, required=("kind",), optional=("axis", "origin", "n"))
        return cls(
            kind=schema.choice(spec["kind"], "symmetry.kind", ProblemError, KINDS),
            axis=schema.vector(spec.get("axis", [0.0, 0.0, 1.0]), "symmetry.axis", ProblemError),
            origin=schema.vector(spec.get("origin", [0.0, 0.0, 0.0]), "symmetry.origin", ProblemError),
            n=schema.integer(spec.get("n", 1), "symmetry.n", ProblemError, lo=1, hi=MAX_ORDER),
        )

    def to_dict(self) -> dict:
        if self.kind == "none":
            return {"kind": "none"}
        out: dict = {"kind": self.kind, "axis": list(self.axis), "origin": list(self.origin)}
        if self.kind == "nfold":
            out["n"] = int(self.n)
        return out

    def transforms(self, continuous_steps: int = 360) -> np.ndarray:
        """All symmetry transforms S (K, 4, 4) with part(S p) == part(p); S[0] is the identity.

        A continuous symmetry is sampled every 360/continuous_steps degrees.
        """
        if self.kind == "none":
            return np.eye(4)[None]
        k = self.n if self.kind == "nfold" else continuous_steps
        angles = np.arange(k) * (2.0 * np.pi / k)
        rots = Rotation.from_rotvec(angles[:, None] * self._axis_unit[None]).as_matrix()
        o = np.asarray(self.origin, dtype=float)
        out = np.tile(np.eye(4), (k, 1, 1))
        out[:, :3, :3] = rots
        out[:, :3, 3] = o - rots @ o
        return out


def detect_symmetry(mesh, tolerance: float = 0.002, samples: int = 800) -> Symmetry:
    """`find_symmetry`, remembered per mesh (its vertex and face bytes) for this process: a batch
    of problems names the same part files again and again, and each search takes seconds."""
    import hashlib

    key = (
        hashlib.sha1(np.ascontiguousarray(mesh.vertices, dtype=float).tobytes()).hexdigest(),
        hashlib.sha1(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes()).hexdigest(),
        tolerance,
        samples,
    )
    if key not in _DETECTED:
        _DETECTED[key] = find_symmetry(mesh, tolerance, samples)
    return _DETECTED[key]


_DETECTED: dict[tuple, Symmetry] = {}


def find_symmetry(mesh, tolerance: float = 0.002, samples: int = 800) -> Symmetry:
    """The rotational symmetry of a mesh about an axis of its frame through its surface centroid,
    for parts that declare none: continuous if rotations by several odd angles map the
    surface onto itself, else the largest n of (24, 20, 16, 12, 10, 8, 6, 5, 4, 3, 2) that does,
    else none.

    A rotation maps the surface onto itself when its surface samples, rotated, lie within
    `tolerance` x the size of the surface (mean; 3 x that for the 99th percentile)."""
    lo, hi = np.asarray(mesh.bounds, float)
    # A symmetry axis passes through the surface centroid (not always the bounding-box centre: a
    # pentagon's box is off its axis).
    centre, size = np.asarray(mesh.centroid, float), float(np.linalg.norm(hi - lo))
    pts = np.asarray(mesh.sample(samples, seed=0))

    nearest = SurfaceDistance(mesh)

    def maps(axis: np.ndarray, angle: float) -> bool:
        R = Rotation.from_rotvec(axis * angle).as_matrix()
        return nearest.maps((pts - centre) @ R.T + centre, tolerance * size, 3 * tolerance * size)

    best: Symmetry = Symmetry()
    for axis in np.eye(3)[::-1]:  # z first: CAD parts are mostly modelled upright
        origin = tuple(float(c) for c in centre)
        if all(maps(axis, a) for a in (0.37, 1.9, 4.1)):
            return Symmetry("continuous", tuple(axis), origin)
        for n in (24, 20, 16, 12, 10, 8, 6, 5, 4, 3, 2):
            if (best.kind == "none" or n > best.n) and maps(axis, 2 * np.pi / n):
                best = Symmetry("nfold", tuple(axis), origin, n)
                break
    return best


class SurfaceDistance:
    """Distances from points to a mesh's surface, exact (what trimesh's `nearest.on_surface`
    gives) where bounds do not already decide what is asked of them.

    Each triangle is covered by balls (centre c, radius r <= size / resolution; see `_cover`).
    For a point q with its nearest ball centre c0, the distance d to the surface is at least
    |q - c0| - (the largest r) and at most u, the exact distance to c0's triangle; the nearest
    point of the surface lies in a ball with |q - c| - r <= d <= u, so those balls' triangles (a
    k-d tree ball query) hold the nearest one, and the exact point-triangle distance over them is
    d. Trimesh instead tests every triangle whose box meets the cube out to the nearest vertex:
    on a CAD mesh's long thin triangles, most of them."""

    def __init__(self, mesh, resolution: float = 40.0) -> None:
        from scipy.spatial import cKDTree

        self.triangles = np.asarray(mesh.triangles, dtype=float)
        scale = float(np.ptp(np.asarray(mesh.bounds, float), axis=0).max()) if len(self.triangles) else 1.0
        self.centres, self.radius, self.parent = _cover(self.triangles, scale / resolution)
        self.radius = self.radius * (1 + 1e-9) + 1e-12 * scale
        self.r_max = float(self.radius.max(initial=0.0))
        self.tree = cKDTree(self.centres, balanced_tree=False)  # built in half the time, queried as fast
        self.pad = 1e-12 * scale

    def _lower(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """lo <= d from the nearest ball centres, and those balls."""
        dc, ball = self.tree.query(q)
        return np.maximum(dc * (1 - 1e-9) - self.r_max - self.pad, 0.0), ball

    def _upper(self, q: np.ndarray, ball: np.ndarray) -> np.ndarray:
        """u >= d: the exact distance to each ball's triangle (rounded up)."""
        from trimesh.triangles import closest_point

        return np.linalg.norm(q - closest_point(self.triangles[self.parent[ball]], q), axis=1) * (1 + 1e-9) + self.pad

    def maps(self, points: np.ndarray, mean_below: float, percentile_below: float, percentile: float = 99.0) -> bool:
        """Whether the distances d of the points to the surface have mean(d) < mean_below and
        percentile(d) < percentile_below: decided by the bounds where they tell (the mean and
        percentile of lo <= d, then of u >= d), else by the exact distances."""
        q = np.asarray(points, dtype=float).reshape(-1, 3)
        lo, ball = self._lower(q)
        if lo.mean() >= mean_below or np.percentile(lo, percentile) >= percentile_below:
            return False
        u = self._upper(q, ball)
        if u.mean() < mean_below and np.percentile(u, percentile) < percentile_below:
            return True
        d = self(q)
        return bool(d.mean() < mean_below and np.percentile(d, percentile) < percentile_below)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """(N,) exact distances from points (N, 3) to the surface [mesh units]."""
        from trimesh.triangles import closest_point

        q = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(q) == 0 or len(self.triangles) == 0:
            return np.full(len(q), np.inf)
        u = self._upper(q, self._lower(q)[1])
        balls = self.tree.query_ball_point(q, u + self.r_max)
        counts = np.fromiter(map(len, balls), np.int64, len(q))
        pi = np.repeat(np.arange(len(q)), counts)
        ball = np.fromiter(itertools.chain.from_iterable(balls), np.int64, int(counts.sum()))
        ok = np.linalg.norm(q[pi] - self.centres[ball], axis=1) - self.radius[ball] <= u[pi]
        pair = np.unique(pi[ok] * len(self.triangles) + self.parent[ball[ok]])  # sorted by point
        pi, ti = np.divmod(pair, len(self.triangles))
        close = closest_point(self.triangles[ti], q[pi])
        d2 = np.einsum("ij,ij->i", q[pi] - close, q[pi] - close)
        return np.sqrt(np.minimum.reduceat(d2, np.searchsorted(pi, np.arange(len(q)))))


def _cover(triangles: np.ndarray, h: float, budget: int = 2_000_000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Balls (centres (K, 3), radii (K,), triangle of each (K,)) that cover every triangle, radii
    at most h (raised where more than `budget` balls would be needed).

    A triangle no longer than h takes one ball about its centroid. A longer one is cut at the foot
    of its altitude onto its longest edge into two right triangles; a right triangle R + a U + b V
    (a, b >= 0, a + b <= 1; U, V its legs) is covered by the cells [i, i + 1] / n1 x [j, j + 1] / n2
    of (a, b) whose lower corner lies in it (a point's cell has its lower corner no farther along
    U and V), each by the ball about its centre through its corners. n1 and n2 follow each leg's
    length, so a long thin triangle takes about length / h balls, not (length / h)^2."""
    edges = np.linalg.norm(triangles[:, [1, 2, 0]] - triangles, axis=2)  # edge k runs from vertex k to k + 1
    small = edges.max(axis=1, initial=0.0) <= h
    c = triangles[small].mean(axis=1)
    out = [(c, np.linalg.norm(triangles[small] - c[:, None], axis=2).max(axis=1, initial=0.0), np.flatnonzero(small))]
    big = np.flatnonzero(~small)
    k = edges[big].argmax(axis=1)
    t = np.take_along_axis(triangles[big], ((k[:, None] + np.arange(3)) % 3)[:, :, None], axis=1)  # longest edge 0-1
    A, B, C = t[:, 0], t[:, 1], t[:, 2]
    AB = B - A
    L2 = np.einsum("ij,ij->i", AB, AB)
    s = np.clip(np.einsum("ij,ij->i", C - A, AB) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    R = A + s[:, None] * AB  # the foot: within AB, whose angles at A and B are below 90 deg
    R2 = np.concatenate([R, R])
    U, V = np.concatenate([A, B]) - R2, np.concatenate([C, C]) - R2
    parent = np.concatenate([big, big])
    lu, lv = np.linalg.norm(U, axis=1), np.linalg.norm(V, axis=1)
    while True:
        n1 = np.maximum(np.ceil(lu / (np.sqrt(2) * h)), 1).astype(np.int64)
        n2 = np.maximum(np.ceil(lv / (np.sqrt(2) * h)), 1).astype(np.int64)
        if int((n1 * n2).sum()) <= max(budget - len(c), 2 * len(n1)):  # one ball per right triangle at the least
            break
        h *= 1.5
    cells = n1 * n2
    tri = np.repeat(np.arange(len(n1)), cells)
    idx = np.arange(int(cells.sum())) - np.repeat(np.cumsum(cells) - cells, cells)
    i, j = idx // n2[tri], idx % n2[tri]
    inside = i * n2[tri] + j * n1[tri] <= cells[tri]  # i / n1 + j / n2 <= 1
    tri, i, j = tri[inside], i[inside], j[inside]
    du, dv = U / n1[:, None], V / n2[:, None]
    centres = R2[tri] + (i + 0.5)[:, None] * du[tri] + (j + 0.5)[:, None] * dv[tri]
    half_diag = np.maximum(np.linalg.norm(du + dv, axis=1), np.linalg.norm(du - dv, axis=1)) / 2
    out.append((centres, half_diag[tri], parent[tri]))
    return tuple(np.concatenate(x) for x in zip(*out))


def nearest_equivalent_pose(T_world_part: np.ndarray, symmetry: Symmetry, R_ref: np.ndarray | None = None) -> np.ndarray:
    """The pose among those the part's symmetry makes identical whose rotation is nearest R_ref.

    T' = T [R_a(theta), o - R_a(theta) o] with R_a the rotation about the symmetry axis a through
    o (part frame) by theta: every multiple of 360/n deg for "nfold", a 0.5 deg grid for
    "continuous"; the theta maximising trace(R_ref^T R T_rot) (the smallest angle to R_ref)
    wins. A robot then turns a symmetric part no further than it must.

    Args:
        T_world_part: (4, 4) the pose [units].
        symmetry: the part's symmetry ("none" returns the pose unchanged).
        R_ref: (3, 3) the rotation to come near (default: the identity, the mesh file's frame).
    """
    T = np.asarray(T_world_part, float)
    if symmetry.kind == "none":
        return T.copy()
    R_ref = np.eye(3) if R_ref is None else np.asarray(R_ref, float)
    a = np.asarray(symmetry.axis, float)
    a = a / np.linalg.norm(a)
    o = np.asarray(symmetry.origin, float)
    n = 720 if symmetry.kind == "continuous" else max(int(symmetry.n), 1)
    thetas = 2 * np.pi * np.arange(n) / n
    rots = Rotation.from_rotvec(thetas[:, None] * a).as_matrix()
    scores = np.einsum("ij,kjl,li->k", R_ref.T, T[:3, :3] @ rots, np.eye(3))
    best = rots[int(np.argmax(scores))]
    out = T.copy()
    out[:3, :3] = T[:3, :3] @ best
    out[:3, 3] = T[:3, :3] @ (o - best @ o) + T[:3, 3]
    return out
