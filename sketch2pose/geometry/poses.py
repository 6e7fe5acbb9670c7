"""SE(3) helpers, the Euler convention of PROBLEM.md, and pose errors (BOP metrics).

Euler convention (PROBLEM.md): euler_xyz_deg = (rx, ry, rz) with R = Rz(rz) @ Ry(ry) @ Rx(rx),
i.e. scipy ``Rotation.from_euler("xyz", [rx, ry, rz], degrees=True)``. A pose T_world_part maps
mesh-file coordinates to world coordinates: world = R @ p_mesh + t.
All functions are pure.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from sketch2pose.errors import ProblemError
from sketch2pose.geometry.symmetry import SurfaceDistance, Symmetry
from sketch2pose.schema import MAX_COORDINATE

if TYPE_CHECKING:
    import trimesh

_EYE3 = np.eye(3)
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def as_pose(matrix: object, what: str = "pose") -> np.ndarray:
    """Validate and return a 4x4 rigid transform as float64 (ProblemError when it is not one).

    A matrix from a file must be 4 rows of 4 numbers (JSON numbers: not strings, not booleans),
    its translation within +-schema.MAX_COORDINATE [units]."""
    if not isinstance(matrix, np.ndarray):
        rows = matrix if isinstance(matrix, (list, tuple)) else None
        if rows is None or len(rows) != 4 or not all(isinstance(r, (list, tuple)) and len(r) == 4 for r in rows):
            raise ProblemError(f"{what} must be a 4x4 matrix (4 rows of 4 numbers), got {str(matrix)[:80]}")
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for r in rows for x in r):
            raise ProblemError(f"{what} must hold numbers only, got {str(matrix)[:80]}")
    try:
        T = np.asarray(matrix, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ProblemError(f"{what} must be a 4x4 matrix of numbers: {exc}") from None
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise ProblemError(f"{what} must be a finite 4x4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    # Plain comparisons, not np.allclose: a drawing validates each pose it is given.
    if np.abs(R.T @ R - _EYE3).max() > 1e-4 or np.dot(np.cross(R[0], R[1]), R[2]) < 0:
        raise ProblemError(f"{what}: the upper 3x3 block is not a rotation (orthonormal, det +1)")
    if np.abs(T[3] - _LAST_ROW).max() > 1e-9:
        raise ProblemError(f"{what}: the last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    if np.abs(T[:3, 3]).max() > MAX_COORDINATE:
        raise ProblemError(f"{what}: translation {T[:3, 3].tolist()} is beyond +-{MAX_COORDINATE:g} units, no assembly")
    return T


def make_pose(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """4x4 from a 3x3 rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def pose_from_euler(position: np.ndarray, euler_xyz_deg: np.ndarray) -> np.ndarray:
    """4x4 from a position and (rx, ry, rz) [deg], R = Rz @ Ry @ Rx."""
    R = Rotation.from_euler("xyz", np.asarray(euler_xyz_deg, float), degrees=True).as_matrix()
    return make_pose(R, np.asarray(position, float))


def euler_from_pose(T: np.ndarray) -> np.ndarray:
    """(rx, ry, rz) [deg] of the pose's rotation, R = Rz @ Ry @ Rx."""
    return Rotation.from_matrix(T[:3, :3]).as_euler("xyz", degrees=True)


def quat_wxyz_from_pose(T: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0."""
    q = Rotation.from_matrix(T[:3, :3]).as_quat(scalar_first=True)
    return q if q[0] >= 0 else -q


def pose_from_quat(position: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    """4x4 from a position and a quaternion (w, x, y, z)."""
    R = Rotation.from_quat(np.asarray(quat_wxyz, float), scalar_first=True).as_matrix()
    return make_pose(R, np.asarray(position, float))


def pose_to_dict(T: np.ndarray) -> dict:
    """The answer format of PROBLEM.md: pose, position, euler_xyz_deg, quaternion_wxyz."""
    return {
        "pose": np.round(T, 9).tolist(),
        "position": np.round(T[:3, 3], 9).tolist(),
        "euler_xyz_deg": np.round(euler_from_pose(T), 6).tolist(),
        "quaternion_wxyz": np.round(quat_wxyz_from_pose(T), 9).tolist(),
    }


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 (or a stack (K,4,4)) to points (N,3)."""
    return points @ np.swapaxes(T[..., :3, :3], -1, -2) + T[..., None, :3, 3]


def rotation_error_deg(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Geodesic angle between two rotations [deg]: arccos((trace(R_a^T R_b) - 1) / 2)."""
    c = (np.trace(R_a.T @ R_b) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def pose_about_centre(centre: np.ndarray, R_world: np.ndarray, c_world: np.ndarray) -> np.ndarray:
    """The pose [4x4] with rotation R_world that puts the part's local point `centre` at c_world
    (world units): t = c_world - R_world @ centre."""
    out = np.eye(4)
    out[:3, :3] = R_world
    out[:3, 3] = c_world - R_world @ centre
    return out


def shifted(T: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """A copy of the pose T translated by dt (world units)."""
    out = T.copy()
    out[:3, 3] += dt
    return out


def split_translation(delta: np.ndarray, view_dir: np.ndarray) -> tuple[float, float]:
    """(in-plane, along view_dir) lengths of a displacement: |d - (d.v) v| and |d.v|."""
    v = np.asarray(view_dir, float) / np.linalg.norm(view_dir)
    along = float(np.dot(delta, v))
    return float(np.linalg.norm(delta - along * v)), abs(along)


ADDS_SUCCESS = 0.1  # a pose is right when its ADD-S is under this share of the part's diameter (BOP)
ADDS_STRICT = 0.02  # the strict test the benchmarks report beside it


@dataclass(frozen=True)
class PoseErrors:
    """Errors of an estimated pose against the truth, symmetry-aware.

    Attributes:
        rotation_deg: geodesic rotation error [deg], minimised over the part's symmetries.
        translation: error of the part's centre [part units].
        translation_in_plane: its component in the drawing plane [part units].
        translation_along_view: its component along view_dir [part units].
        mssd: maximum symmetry-aware surface distance (BOP) [part units].
        mspd_px: maximum symmetry-aware projection distance (BOP) [px].
        add: average distance of model points, min over symmetries [part units].
        adds: average closest-point distance (ADD-S) to the truth's surface where the mesh is
            given, else to its nearest model point [part units].
        adds_vertices: average distance to the truth's nearest model point [part units]: the
            point-set ADD-S, which on a CAD mesh also counts the spacing of its vertices.
        diameter: the part's diameter (max vertex distance) [part units].
    """

    rotation_deg: float
    translation: float
    translation_in_plane: float
    translation_along_view: float
    mssd: float
    mspd_px: float
    add: float
    adds: float
    adds_vertices: float
    diameter: float

    def as_dict(self) -> dict:
        return {k: float(v) for k, v in self.__dict__.items()}

    def within(self, fraction: float = ADDS_SUCCESS) -> bool:
        """BOP's success test: ADD-S under `fraction` of the part's diameter (ADDS_SUCCESS, 0.1 d;
        ADDS_STRICT, 0.02 d)."""
        return bool(self.adds < fraction * self.diameter)


def part_diameter(points: np.ndarray, directions: int = 1000) -> float:
    """Largest distance between two model points [model units].

    Exact (all pairs) up to 3000 points. Beyond, the pairs among the extreme points along
    ``directions`` near-uniform directions: the diameter's ends are the extremes along the
    diameter's own direction, and some sampled direction lies within half the sampling spacing
    theta ~ sqrt(4 pi / directions) / 2 of it, so the result is at least d cos(theta)
    (within 0.2 % at 1000 directions). A convex hull would be exact, but Qhull takes minutes on
    the co-circular vertices of a finely turned part.
    """
    from scipy.spatial.distance import pdist

    pts = np.asarray(points, float)
    if len(pts) > 3000:
        # Only a point at least L - R from the centre can end a pair longer than L (R the largest
        # distance from the centre): a coarse L from 100 directions prunes the rest first.
        r = np.linalg.norm(pts - (pts.min(0) + pts.max(0)) / 2, axis=1)
        coarse = pts[_extremes(pts, 100)]
        pts = pts[r >= pdist(coarse).max() - r.max() - 1e-12]
        if len(pts) > 3000:
            pts = pts[_extremes(pts, directions)]
    return float(pdist(pts).max()) if len(pts) > 1 else 0.0


def _extremes(pts: np.ndarray, directions: int) -> np.ndarray:
    """Indices of the points extreme along and against near-uniform (Fibonacci) directions."""
    k = np.arange(directions) + 0.5
    z = 1.0 - 2.0 * k / directions
    phi = np.pi * (1.0 + 5**0.5) * k
    u = np.stack([np.sqrt(1.0 - z * z) * np.cos(phi), np.sqrt(1.0 - z * z) * np.sin(phi), z], axis=1)
    ends: set[int] = set()
    for chunk in np.array_split(u, max(1, directions // 100)):
        h = chunk @ pts.T
        ends.update(h.argmax(1).tolist())
        ends.update(h.argmin(1).tolist())
    return np.array(sorted(ends))


def pose_errors(
    T_est: np.ndarray,
    T_gt: np.ndarray,
    points: np.ndarray,
    *,
    symmetry: Symmetry | None = None,
    view_dir: np.ndarray | None = None,
    screen_right: np.ndarray | None = None,
    screen_up: np.ndarray | None = None,
    units_per_px: float = 1.0,
    max_points: int = 2000,
    surface: trimesh.Trimesh | None = None,
) -> PoseErrors:
    """All pose errors of T_est against T_gt for a part with model points `points` (N,3).

    With symmetry transforms S_k: MSSD = min_k max_x |T_est x - T_gt S_k x|;
    MSPD = min_k max_x |pi(T_est x) - pi(T_gt S_k x)| / units_per_px (orthographic pi onto
    screen_right, screen_up); ADD = min_k mean_x |T_est x - T_gt S_k x|;
    ADD-S = mean_x min_{y in M} |T_est x - T_gt y| with M the part's surface (`surface`, its
    trimesh mesh) or, without it, the model points; rotation = min_k angle(R_est, R_gt R_Sk).

    Why the surface: a CAD mesh has vertices only where its faces bend, and rarely the same on
    faces that a symmetry swaps (a NIST hole block's two flat faces: 148 vertices on one, 316 on
    the other). Against the nearest vertex, the block turned end over end in its own space scored
    0.045 d, a collar turned on its bore 0.06 d; against the surface, 0.001-0.010 d, the pose
    error. The surface distance is never above the vertex one (every vertex lies on the surface).
    """
    if view_dir is None:
        view_dir = np.ones(3) / np.sqrt(3.0)
    pts = np.asarray(points, float)
    if len(pts) > max_points:
        pts = pts[np.linspace(0, len(pts) - 1, max_points).astype(int)]
    S = (symmetry or Symmetry()).transforms()
    T_gt_sym = T_gt[None] @ S
    p_est = transform_points(T_est, pts)
    p_gt = transform_points(T_gt_sym, pts)  # (K, N, 3)
    dist = np.linalg.norm(p_gt - p_est[None], axis=-1)
    mssd = float(dist.max(axis=1).min())
    add = float(dist.mean(axis=1).min())
    if screen_right is None or screen_up is None:
        from sketch2pose.geometry.camera import ISO_SCREEN_RIGHT, ISO_SCREEN_UP

        screen_right, screen_up = ISO_SCREEN_RIGHT, ISO_SCREEN_UP
    P = np.stack([screen_right, screen_up])
    proj = np.linalg.norm((p_gt - p_est[None]) @ P.T, axis=-1) / units_per_px
    mspd = float(proj.max(axis=1).min())
    adds_vertices = float(cKDTree(p_gt[0]).query(p_est)[0].mean())
    adds = adds_vertices
    if surface is not None:
        # The estimate's points in the truth's frame, against the mesh in its own frame.
        adds = float(_surface(surface)(transform_points(np.linalg.inv(T_gt) @ T_est, pts)).mean())
    rot = min(rotation_error_deg(T_est[:3, :3], Tg[:3, :3]) for Tg in T_gt_sym)
    centre = (pts.min(0) + pts.max(0)) / 2.0
    # The centre's error also minimises over symmetry: a symmetric part's centre may sit off-axis.
    deltas = transform_points(T_est, centre[None])[0] - transform_points(T_gt_sym, centre[None])[:, 0]
    delta = deltas[np.argmin(np.linalg.norm(deltas, axis=1))]
    in_plane, along = split_translation(delta, view_dir)
    return PoseErrors(
        rotation_deg=rot,
        translation=float(np.linalg.norm(delta)),
        translation_in_plane=in_plane,
        translation_along_view=along,
        mssd=mssd,
        mspd_px=mspd,
        add=add,
        adds=adds,
        adds_vertices=adds_vertices,
        diameter=part_diameter(np.asarray(points, float)),
    )


def _surface(mesh: trimesh.Trimesh) -> SurfaceDistance:
    """The surface-distance index of a mesh, built once per mesh object."""
    if mesh not in _SURFACES:
        _SURFACES[mesh] = SurfaceDistance(mesh)
    return _SURFACES[mesh]


# Surface-distance indexes per mesh object (weak keys: they go with the mesh).
_SURFACES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
