"""Declared symmetries of a part: none, n-fold about an axis, or continuous about an axis."""

from __future__ import annotations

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

    def maps(axis: np.ndarray, angle: float) -> bool:
        R = Rotation.from_rotvec(axis * angle).as_matrix()
        _, d, _ = mesh.nearest.on_surface((pts - centre) @ R.T + centre)
        return bool(d.mean() < tolerance * size and np.percentile(d, 99) < 3 * tolerance * size)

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
