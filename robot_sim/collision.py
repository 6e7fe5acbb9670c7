"""Collision geometry that keeps a part's bores, sockets and slots open.

MuJoCo collides a mesh geom as its convex hull, which fills every hole. A part is therefore
given as a set of convex pieces plus, per bore, a ring of boxes whose inner faces lie exactly
on the bore's radius:

1. Bores are the full-turn hole cylinders `sketch2pose.geometry.cylinders` finds (frame-free).
2. Around each bore, the part inside a square prism (half size R + WALL + PRISM_MARGIN, the
   part's whole length along the axis) is cut out. From that piece the bore enlarged to
   R + WALL is removed and the rest split by planes square to the axis at the bore's ends and
   by planes through the axis (SECTORS pieces round); a sector's hull fills only the chord of
   its arc, R (1 - cos(pi / SECTORS)) deep, less than WALL (a sector still concave elsewhere,
   such as where a bushing's flange meets its body, is cut further as in step 4).
3. The ring: RING_BOXES boxes, WALL thick radially, each tangent to the circle of radius R:
   no point of a box lies nearer the axis than R, so a peg of radius r < R passes and one of
   r > R does not (tests/robot_sim/test_collision.py: 0.2 mm either way).
4. The rest of the part is split by the prisms' side planes; a piece whose hull reaches more
   than CONCAVITY outside it (measured at seeded points of the hull, its vertices and its
   facets' centres) is cut, recursively, by the plane of its largest flat face that
   passes through it (a pocket's wall or floor, a slot's side: exact for flat-faced concavities);
   a piece with none such (a curved concavity) is halved across its longest extent, down to
   MAX_CUT_DEPTH cuts, and hulled.
5. A mesh that is not a closed solid (vendor meshes often are not) first has its T-junction
   cracks closed (sketch2pose.geometry.repair: the NIST task board's hole blocks come out
   watertight and are cut as above). One still open cannot be cut: it is split by
   CoACD (Wei et al., SIGGRAPH 2022; the `coacd` package, MIT) without its remeshing (which moves
   the surface, CoACD issue #67), and each piece, a solid hull, is cut about the bores as in 2.

Decompositions are cached on disk by the mesh's digest (cache_dir()); the CoACD step is the
slow one (seconds for a stepped shaft). Units: whatever the mesh is in (the cell uses metres);
WALL and PRISM_MARGIN are fractions of the bore radius with floors in metres.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import trimesh
from manifold3d import Manifold, Mesh, OpType

from sketch2pose.geometry.cylinders import find_cylinders
from sketch2pose.geometry.repair import close_cracks

VERSION = 19  # bump when the decomposition changes: old cache files are then ignored
BORE_COVERAGE = 0.9  # a hole cylinder covering this much of a turn is a bore [-]
SECTORS = 8  # pieces round a bore (a hull fills (R + wall)(1 - cos(pi/8)) = 0.076 (R + wall) of it, < wall)
RING_BOXES = 16  # boxes in a bore's ring
WALL_FRACTION, WALL_MIN = 0.15, 0.001  # radial thickness of the ring: max(0.15 R, 1 mm) [-, m]
PRISM_MARGIN = 0.0005  # the cut-out prism reaches this far past the ring [m]
CONCAVITY = 1e-4  # a piece whose hull lies this far outside it somewhere is split by CoACD [m]
CONCAVITY_SAMPLES = 600  # points of the hull's surface at which that is measured
COACD_THRESHOLD = 0.02  # CoACD's concavity threshold [-] (relative to the piece's size)
MAX_CUT_DEPTH = 10  # recursion of the face-plane cuts
MAX_HALVING_DEPTH = 24  # recursion of the cuts in half, while a piece is larger than 4 CONCAVITY
MAX_CUT_PLANES = 40  # face planes tried per piece, largest first
MIN_FACE_AREA = 0.002  # a face plane covering less of the piece's area is not tried [-]
CUT_EPS = 1e-5  # vertices nearer a plane than this lie on it [m]
CUT_OFFSET = 1e-6  # a face-plane cut runs this far off the face, on its open side [m]
FILM = 10 * CUT_OFFSET  # a piece thinner than this (2 volume / area) is what a cut left on a face, dropped [m]
MIN_PIECE = 1e-12  # pieces smaller than this [units^3] are slivers of the cuts, dropped


@dataclass(frozen=True)
class Ring:
    """A bore rebuilt as boxes: centres (K,3), orientations (K,3,3) and one half size (3,)."""

    centres: np.ndarray
    rotations: np.ndarray
    half: np.ndarray


@dataclass(frozen=True)
class Collision:
    """A part's collision geometry in its file frame.

    Attributes:
        hulls: vertices (N_i,3) of each convex piece.
        rings: one Ring per bore.
        bores: (radius, length) of each bore found [units].
    """

    hulls: tuple[np.ndarray, ...]
    rings: tuple[Ring, ...]
    bores: tuple[tuple[float, float], ...]

    @property
    def n_geoms(self) -> int:
        return len(self.hulls) + sum(len(r.centres) for r in self.rings)


def cache_dir() -> Path:
    """Where decompositions are kept: $SKETCH2POSE_CACHE/collision, else ~/.cache/sketch2pose/collision."""
    root = os.environ.get("SKETCH2POSE_CACHE")
    return (Path(root) if root else Path.home() / ".cache" / "sketch2pose") / "collision"


def digest(mesh: trimesh.Trimesh) -> str:
    h = hashlib.sha1(f"v{VERSION}".encode())
    h.update(np.ascontiguousarray(mesh.vertices, np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, np.int64).tobytes())
    return h.hexdigest()


def collision_geometry(mesh: trimesh.Trimesh, *, cache: bool = True) -> Collision:
    """The part's Collision, from the disk cache when it is there."""
    path = cache_dir() / f"{digest(mesh)}.npz"
    if cache and path.is_file():
        try:
            return _load(path)
        except (OSError, ValueError, KeyError):
            pass  # a damaged cache file is made again
    out = decompose(mesh)
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        _save(tmp, out)
        tmp.replace(path)
    return out


def decompose(mesh: trimesh.Trimesh) -> Collision:
    """Convex pieces and bore rings of a mesh (see the module docstring)."""
    if not mesh.is_watertight:
        closed = close_cracks(mesh)
        mesh = closed if closed.is_watertight else mesh
    if mesh.is_watertight:
        solid = _manifold(mesh)
    else:  # no solid to cut: the union of CoACD's hulls is one (its bores are filled: made again below)
        solid = Manifold.batch_boolean([Manifold.hull_points(h.tolist()) for h in _coacd(mesh)], OpType.Add)
    bores = _bores(mesh)
    rest, near, rings, planes = solid, [], [], []
    for c in bores:
        a = c.axis / np.linalg.norm(c.axis)
        u = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(a, u)
        R = c.radius
        wall = max(WALL_FRACTION * R, WALL_MIN)
        half = R + wall + PRISM_MARGIN
        s = (mesh.vertices - c.point) @ a
        length = float(s.max() - s.min()) + 2 * wall
        mid = c.point + a * 0.5 * (s.max() + s.min())
        prism = _box(mid, np.column_stack([u, v, a]), [half, half, 0.5 * length])
        piece = rest ^ prism
        rest = rest - prism
        # A hair longer than the bore: a cut flush with the part's faces can leave films of no thickness.
        bore = _cylinder(c.point, a, R + wall, c.length + 2 * CUT_OFFSET)
        piece = piece - bore
        # Across the axis at the bore's ends first: what lies beyond them (a blind bore's floor)
        # stays whole; only the wall beside the bore is cut into sectors.
        ends = [(a, float(a @ c.point) + 0.5 * c.length), (-a, -float(a @ c.point) + 0.5 * c.length)]
        beside, beyond = [piece], []
        for n, d in ends:
            nxt = []
            for q in beside:
                out_side, in_side = q.split_by_plane(list(map(float, n)), d)
                nxt += [in_side] if not in_side.is_empty() else []
                beyond += [p for p in out_side.decompose() if p.volume() > MIN_PIECE] if not out_side.is_empty() else []
            beside = nxt
        sectors = []
        for k in range(SECTORS // 2):
            t = np.pi * k / (SECTORS // 2)
            n = np.cos(t) * u + np.sin(t) * v
            sectors.append((n, float(n @ c.point)))
        # A sector's hull may fill the enlarged bore's arc (the ring keeps the bore), nothing else.
        region = (c.point, a, R + wall)
        near += [(q, region) for q in _split(beside, sectors)] + [(q, None) for q in beyond]
        rings.append(_ring(c.point, a, u, v, R, wall, c.length))
        planes += [(n, float(n @ (c.point + sgn * half * n))) for n in (u, v) for sgn in (1.0, -1.0)]
    pieces = _split([rest], planes) if planes else [rest]
    hulls = []
    for p, bore_region in near:
        hulls += _convex(p, ignore=bore_region)
    for p in pieces:
        hulls += _convex(p)
    hulls = [h for h in hulls if h is not None and len(h) >= 4]
    return Collision(tuple(hulls), tuple(rings), tuple((float(c.radius), float(c.length)) for c in bores))


def _bores(mesh: trimesh.Trimesh) -> list:
    """The part's bores, each with its point and length measured again from the facets on it
    (the finder's extent comes from its votes and can fall short of the bore's ends)."""
    out = []
    for c in find_cylinders(mesh):
        if not c.hole or c.coverage < BORE_COVERAGE:
            continue
        c = _measured(mesh, c)
        if any(c.coaxial(o, 0.1 * o.radius) and abs(c.radius - o.radius) < 0.02 * o.radius and c.overlap(o) > 0 for o in out):
            continue
        out.append(c)
    return out


def _measured(mesh: trimesh.Trimesh, c):
    a = c.axis / np.linalg.norm(c.axis)
    tri = mesh.triangles
    w = tri.reshape(-1, 3) - c.point
    radial = np.linalg.norm(w - np.outer(w @ a, a), axis=1).reshape(-1, 3)
    on = (np.abs(mesh.face_normals @ a) < 0.1) & (np.abs(radial - c.radius) < 0.01 * c.radius).all(axis=1)
    if not on.any():
        return c
    s = (tri[on].reshape(-1, 3) - c.point) @ a
    return replace(c, point=c.point + a * 0.5 * (s.min() + s.max()), length=float(s.max() - s.min()))


def _manifold(mesh: trimesh.Trimesh) -> Manifold:
    m = Manifold(Mesh(vert_properties=np.asarray(mesh.vertices, np.float32), tri_verts=np.asarray(mesh.faces, np.uint32)))
    if m.is_empty():
        raise ValueError("the mesh is not a closed manifold solid")
    return m


def _frame_matrix(R: np.ndarray, t: np.ndarray) -> list[list[float]]:
    return np.column_stack([R, t]).tolist()  # manifold3d takes a 3x4 affine matrix


def _box(centre: np.ndarray, R: np.ndarray, half) -> Manifold:
    b = Manifold.cube([2 * float(h) for h in half], center=True)
    return b.transform(_frame_matrix(R, centre))


def _cylinder(point: np.ndarray, a: np.ndarray, r: float, length: float) -> Manifold:
    u = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    R = np.column_stack([u, np.cross(a, u), a])
    cyl = Manifold.cylinder(float(length), float(r), float(r), 96, True)
    return cyl.transform(_frame_matrix(R, point))


def _split(solids: list[Manifold], planes: list[tuple[np.ndarray, float]]) -> list[Manifold]:
    for n, d in planes:
        nxt = []
        for s in solids:
            for half in s.split_by_plane(list(map(float, n)), float(d)):
                if not half.is_empty() and half.volume() > MIN_PIECE:
                    nxt.append(half)
        solids = nxt
    out = []
    for s in solids:
        out += [p for p in s.decompose() if p.volume() > MIN_PIECE]
    return out


def _ring(point, a, u, v, R: float, wall: float, length: float) -> Ring:
    k = np.arange(RING_BOXES)
    t = 2 * np.pi * k / RING_BOXES
    radial = np.cos(t)[:, None] * u + np.sin(t)[:, None] * v
    tangent = np.cross(a, radial)
    centres = point + (R + 0.5 * wall) * radial
    rotations = np.stack([np.column_stack([radial[i], tangent[i], a]) for i in k])
    half = np.array([0.5 * wall, (R + wall) * np.tan(np.pi / RING_BOXES), 0.5 * length])
    return Ring(centres, rotations, half)


def _hull_vertices(solid: Manifold) -> np.ndarray | None:
    v = np.asarray(solid.to_mesh().vert_properties, float)[:, :3]
    if len(v) < 4:
        return None
    try:
        return np.asarray(trimesh.convex.convex_hull(v).vertices, float)
    except Exception:  # degenerate (flat) sliver left by a cut
        return None


def _convex(solid: Manifold, depth: int = 0, ignore: tuple | None = None) -> list[np.ndarray | None]:
    """The piece's hull where it is convex enough; else the piece cut by the plane of its
    largest flat face that passes through it, recursively; else cut in half, recursively."""
    m = solid.to_mesh()
    tm = trimesh.Trimesh(np.asarray(m.vert_properties, float)[:, :3], np.asarray(m.tri_verts), process=True)
    if 2.0 * abs(tm.volume) < FILM * tm.area:
        return []  # a film the cuts left on a face (thinner than FILM): its hull would span the faces it lies on
    if concavity(tm, ignore) <= CONCAVITY:
        return [_hull_vertices(solid)]
    if depth < MAX_CUT_DEPTH:  # the face planes first
        for n, d in _face_planes(tm):
            side = tm.vertices @ n - d
            if side.min() < -CUT_EPS and side.max() > CUT_EPS:
                # Just off the face, on its open side: cut on the face's own plane, the face can
                # stay on the far piece as a flap of no thickness, which its hull would fill out.
                halves = _split([solid], [(n, d + CUT_OFFSET)])
                if _cut(solid, halves):
                    return [h for piece in halves for h in _convex(piece, depth + 1, ignore)]
    lo, hi = tm.bounds
    if depth < MAX_HALVING_DEPTH and float(np.max(hi - lo)) > 4 * CONCAVITY:
        # A curved concavity, or no face plane left: halve across the piece's longest extent and
        # try again (the hull of a piece that small lies within its size of it).
        k = int(np.argmax(hi - lo))
        n = np.eye(3)[k]
        halves = _split([solid], [(n, float(0.5 * (lo[k] + hi[k])))])
        if _cut(solid, halves):
            return [h for piece in halves for h in _convex(piece, depth + 1, ignore)]
    return [_hull_vertices(solid)]


def _cut(solid: Manifold, pieces: list[Manifold]) -> bool:
    """Whether a split changed the piece: into several, or into one with a sliver (a spike of
    less than MIN_PIECE, whose hull would reach out to its tip) dropped."""
    if len(pieces) != 1:
        return len(pieces) > 1
    before, after = np.asarray(solid.bounding_box()), np.asarray(pieces[0].bounding_box())
    return bool(np.max(np.abs(after - before)) > CUT_EPS)


def _face_planes(mesh: trimesh.Trimesh) -> list[tuple[np.ndarray, float]]:
    """(normal, offset) of the mesh's flat faces (coplanar facets merged), largest first."""
    n = np.round(mesh.face_normals, 4)
    d = np.round(np.einsum("ij,ij->i", mesh.face_normals, mesh.triangles_center) / CUT_EPS) * CUT_EPS
    keys = np.column_stack([n, d])
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    area = np.bincount(inverse.ravel(), weights=mesh.area_faces, minlength=len(uniq))
    order = np.argsort(-area)
    keep = [k for k in order[:MAX_CUT_PLANES] if area[k] > MIN_FACE_AREA * mesh.area]
    return [(uniq[k, :3] / np.linalg.norm(uniq[k, :3]), float(uniq[k, 3])) for k in keep]


def concavity(mesh: trimesh.Trimesh, ignore: tuple | None = None) -> float:
    """How far the mesh's convex hull reaches outside the mesh [units]: the largest distance from
    CONCAVITY_SAMPLES points of the hull's surface (seeded), its vertices and its facets'
    centres to the mesh; points within the cylinder `ignore` = (point, unit axis, radius) do
    not count."""
    hull = mesh.convex_hull
    if hull.volume <= mesh.volume * (1.0 + 1e-6):
        return 0.0  # convex (to rounding): no hull point lies off the mesh
    pts, _ = trimesh.sample.sample_surface_even(hull, CONCAVITY_SAMPLES, seed=0)
    # A small hull facet across a narrow concavity (a chamfered pocket's corner) may get no
    # sample: its centre is measured too.
    pts = np.vstack([pts, hull.vertices, hull.triangles_center])
    if ignore is not None:
        c, a, r = ignore
        w = pts - c
        pts = pts[np.linalg.norm(w - np.outer(w @ a, a), axis=1) > r + CUT_EPS]
        if len(pts) == 0:
            return 0.0
    _, dist, _ = trimesh.proximity.closest_point(mesh, pts)
    return float(np.max(dist))


def _coacd(mesh: trimesh.Trimesh) -> list[np.ndarray]:
    import coacd

    coacd.set_log_level("error")
    parts = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, int)),
        threshold=COACD_THRESHOLD,
        preprocess_mode="off",
        seed=0,
    )
    return [np.asarray(v, float) for v, _ in parts]


def _save(path: Path, c: Collision) -> None:
    counts = np.array([len(h) for h in c.hulls], np.int64)
    verts = np.concatenate(c.hulls) if c.hulls else np.zeros((0, 3))
    ring_n = np.array([len(r.centres) for r in c.rings], np.int64)
    np.savez(
        path,
        counts=counts,
        verts=verts,
        ring_n=ring_n,
        ring_centres=np.concatenate([r.centres for r in c.rings]) if c.rings else np.zeros((0, 3)),
        ring_rot=np.concatenate([r.rotations for r in c.rings]) if c.rings else np.zeros((0, 3, 3)),
        ring_half=np.array([r.half for r in c.rings]) if c.rings else np.zeros((0, 3)),
        bores=np.array(c.bores, float).reshape(-1, 2),
    )


def _load(path: Path) -> Collision:
    with np.load(path, allow_pickle=False) as z:
        hulls = tuple(np.split(z["verts"], np.cumsum(z["counts"])[:-1])) if len(z["counts"]) else ()
        rings, at = [], 0
        for i, n in enumerate(z["ring_n"]):
            rings.append(Ring(z["ring_centres"][at : at + n], z["ring_rot"][at : at + n], z["ring_half"][i]))
            at += n
        return Collision(hulls, tuple(rings), tuple(map(tuple, z["bores"].tolist())))
