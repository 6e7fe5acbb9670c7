"""Depth along view_dir settled by what an assembly means: the part does not penetrate the parts
already placed, and it touches one of them.

Sliding the moved part by t along a direction v, a surface sample p of the moved part lies inside
a placed solid for the t where p + t v is inside it, and a sample q of a placed part lies inside the
moved part for the t where q - t v is inside the moved part at t = 0. Both come exactly from the
crossings of one ray per sample with the other meshes (inside = between an odd and the next even
crossing). The union of those t intervals is where the parts penetrate; the rest of [-reach, reach]
is feasible, and the ends of the feasible intervals are the contact positions (mated depths).

A tight fit (a tenon in its socket) seats only at the exact pose: a pose a fraction of a degree off
penetrates the walls at every depth. The overlap profile S(t) (over the samples inside the other part
at offset t, the sum of the distances they would slide along v to get out) still shows the seat, as
a V between the walls, so seats are searched on S(t) and not only among the penetration-free
intervals.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from sketch2pose.cad.parts import Part


@dataclass(frozen=True)
class DepthCandidates:
    """The depths a moved part may take along v.

    Attributes:
        contacts: offsets t where it touches a placed part without penetrating [units], sorted.
        feasible: (K, 2) intervals of t free of penetration [units].
        reach: the searched range is [-reach, reach] [units].
        t: (M,) grid over [-reach, reach] of the overlap profile [units].
        overlap: (M,) S(t), summed over the samples inside the other part at offset t, the
            distance each would slide along v to get out [units].
        samples: samples tested (both parts, all placed parts).
        support: (K, 2) at each end of each feasible interval, the samples that start to
            penetrate within `support_width` past it: how much of the surfaces touch there (a face
            on a face: many; an edge on a face: few).
    """

    contacts: np.ndarray
    feasible: np.ndarray
    reach: float
    t: np.ndarray
    overlap: np.ndarray
    samples: int
    support: np.ndarray


@dataclass(frozen=True)
class Seat:
    """A depth at which the part fits into a placed part.

    Attributes:
        t: the offset along v [units].
        overlap: S(t) at the seat divided by the samples tested: the mean penetration left
            (0 for a clean fit) [units].
        wall: the lower of the two walls' highest S within the search width, per sample [units].
    """

    t: float
    overlap: float
    wall: float

    @property
    def clean(self) -> bool:
        """Whether the part fits without penetrating (to the float precision of the profile)."""
        return self.overlap <= 1e-9


# Surface samples per mesh object, in its own frame (weak keys: they go with the mesh).
_SAMPLES: weakref.WeakKeyDictionary[trimesh.Trimesh, dict[tuple[int, int], tuple[np.ndarray, np.ndarray]]] = (
    weakref.WeakKeyDictionary()
)


def _samples(mesh: trimesh.Trimesh, n: int, seed: int, inset: float, T: np.ndarray) -> np.ndarray:
    """Surface samples (vertices + even samples) moved `inset` inwards along their normals, at
    pose T. Sampled once per mesh, seed and count in the mesh frame: a step settles depth a few
    times, and even sampling (rejection of close points) is the costly part."""
    made = _SAMPLES.setdefault(mesh, {})
    if (n, seed) not in made:
        pts, faces = trimesh.sample.sample_surface_even(mesh, n, seed=seed)
        p = np.concatenate([np.asarray(mesh.vertices), pts])
        normals = np.concatenate([np.asarray(mesh.vertex_normals), np.asarray(mesh.face_normals)[faces]])
        made[(n, seed)] = (p, normals)
    p, normals = made[(n, seed)]
    return (p - inset * normals) @ T[:3, :3].T + T[:3, 3]


MAX_CROSSINGS = 10_000  # per ray, far beyond any real part: Embree's loop only runs as long as rays still hit


def _inside_intervals(
    origins: np.ndarray, direction: np.ndarray, mesh: trimesh.Trimesh, reach: float
) -> list[tuple[float, float]]:
    """Parameter intervals s in [0, 2 reach] along origin + s direction that lie inside `mesh`,
    ray by ray and along each ray in order.

    Every crossing of each ray with the surface (`mesh.ray`: Embree through embreex, else
    trimesh's numpy ray-triangle test; either way the hit points are put on the hit triangle's
    plane in float64). A ray through an edge hits two faces at the same s: hits are rounded to
    1e-9 and counted once. Inside = between the hits 2k and 2k + 1 of a ray."""
    dirs = np.tile(direction, (len(origins), 1))
    # Embree finds the crossings one after another, up to max_hits (trimesh's default caps it, at
    # 100 in trimesh 5); the numpy fallback finds them all at once and ignores it.
    _, ray_idx, locs = mesh.ray.intersects_id(origins, dirs, multiple_hits=True, max_hits=MAX_CROSSINGS, return_locations=True)
    if len(locs) == 0:
        return []
    s = np.round(np.einsum("ij,j->i", locs - origins[ray_idx], direction), 9)
    order = np.lexsort((s, ray_idx))
    s, ray_idx = s[order], ray_idx[order]
    new = np.ones(len(s), bool)
    new[1:] = (s[1:] != s[:-1]) | (ray_idx[1:] != ray_idx[:-1])
    s, ray_idx = s[new], ray_idx[new]
    first = np.ones(len(s), bool)
    first[1:] = ray_idx[1:] != ray_idx[:-1]
    starts = np.flatnonzero(first)
    rank = np.arange(len(s)) - np.repeat(starts, np.diff(np.append(starts, len(s))))
    a = np.flatnonzero(rank % 2 == 0)
    a = a[a + 1 < len(s)]
    a = a[ray_idx[a + 1] == ray_idx[a]]  # the entry has an exit on its ray
    lo, hi = s[a], s[a + 1]
    keep = hi > lo + 1e-9
    return list(zip(lo[keep].tolist(), hi[keep].tolist()))


def _union(intervals: list[tuple[float, float]], lo: float, hi: float, tol: float) -> list[tuple[float, float]]:
    merged: list[list[float]] = []
    for a, b in sorted(intervals):
        a, b = max(a, lo), min(b, hi)
        if b - a <= tol:  # grazing contact, not penetration
            continue
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return [(a, b) for a, b in merged]


def depth_candidates(
    moved: Part,
    T_world_moved: np.ndarray,
    placed: Sequence[tuple[Part, np.ndarray]],
    direction: np.ndarray,
    reach: float,
    samples: int = 1500,
    tolerance: float | None = None,
    clearance: float = 0.0,
    seed: int = 0,
    support_width: float | None = None,
) -> DepthCandidates:
    """Contact offsets t (moved part at T + t v) against the placed parts within [-reach, reach].

    Args:
        moved: the part to slide; T_world_moved its pose [units].
        placed: (part, T_world_part) of the parts already placed.
        direction: v, the unit slide direction (the camera's view_dir).
        reach: half the searched range [units].
        samples: surface samples per part (plus its vertices).
        tolerance: overlaps thinner than this along v count as touching [units] (default 0.2 %
            of the size).
        support_width: how far past an end of a feasible interval a sample may start to
            penetrate and still count as touching there [units] (default 1 % of the size).
        clearance: interpenetration up to this across the surfaces is allowed [units]: both parts'
            samples move this far inwards, so a pose a little off in the drawing plane still seats
            (the solver passes its in-plane uncertainty).
    """
    v = np.asarray(direction, float)
    v = v / np.linalg.norm(v)
    tol = 0.002 * moved.size if tolerance is None else tolerance
    # Rays are cast in each mesh's own frame (the ray parameter is the same in any rigid frame),
    # so every mesh keeps its one Embree scene instead of a moved copy's new one per call.
    m_mesh = moved.physics_mesh(5000)
    R_m, t_m = T_world_moved[:3, :3], T_world_moved[:3, 3]
    intervals: list[tuple[float, float]] = []
    n_tested = 0
    p = _samples(m_mesh, samples, seed, clearance / 2, T_world_moved)
    # Sliding along v, the part meets only the placed parts its outline overlaps in the drawing
    # plane: the others' rays are not cast (their samples still count in the seat test's scale).
    plane = np.linalg.svd(v[None])[2][1:]  # two unit axes square to v
    p_lo, p_hi = (p @ plane.T).min(0), (p @ plane.T).max(0)
    for part, T in placed:
        mesh = part.physics_mesh(5000)
        R, t = T[:3, :3], T[:3, 3]
        corners = np.stack(np.meshgrid(*np.asarray(mesh.bounds, float).T, indexing="ij"), -1).reshape(-1, 3) @ R.T + t
        c2 = corners @ plane.T
        if (c2.min(0) > p_hi + tol).any() or (c2.max(0) < p_lo - tol).any():
            n_tested += len(p) + len(_samples(mesh, samples, seed + 1, clearance / 2, T))
            continue
        # Moved samples inside the placed part: rays from p - reach v along +v; s = t + reach.
        inside = _inside_intervals((p - reach * v - t) @ R, R.T @ v, mesh, reach)
        intervals += [(a - reach, b - reach) for a, b in inside]
        # Placed samples inside the moved part: q - t v inside it, rays from q + reach v along -v.
        q = _samples(mesh, samples, seed + 1, clearance / 2, T)
        inside = _inside_intervals((q + reach * v - t_m) @ R_m, -(R_m.T @ v), m_mesh, reach)
        intervals += [(a - reach, b - reach) for a, b in inside]
        n_tested += len(p) + len(q)
    t_grid, overlap = _profile(intervals, reach, tol / 2)
    bad = _union(intervals, -reach, reach, tol)
    feasible, start = [], -reach
    for a, b in bad:
        if a > start:
            feasible.append((start, a))
        start = max(start, b)
    if start < reach:
        feasible.append((start, reach))
    contacts = sorted({round(x, 9) for iv in feasible for x in iv if -reach < x < reach})
    free = np.asarray(feasible, float).reshape(-1, 2)
    w = 0.01 * moved.size if support_width is None else support_width
    ab = np.asarray(intervals, float).reshape(-1, 2)
    ab = ab[ab[:, 1] - ab[:, 0] > tol]
    support = np.zeros((len(free), 2), int)
    for i, (lo, hi) in enumerate(free):
        support[i, 0] = int(((ab[:, 1] >= lo - w) & (ab[:, 1] <= lo + tol)).sum())
        support[i, 1] = int(((ab[:, 0] >= hi - tol) & (ab[:, 0] <= hi + w)).sum())
    return DepthCandidates(np.asarray(contacts, float), free, float(reach), t_grid, overlap, n_tested, support)


FACE_RATIO = 2.0  # one end of a play holds this many times the other's touching samples: it is the mate


def touching(loose: DepthCandidates, exact: DepthCandidates, t: float, width: float) -> tuple[float, str]:
    """A depth t found with a clearance (`loose`: both parts' samples moved inwards, so at t the
    parts may overlap by up to the clearance) placed where the parts fit without it, in
    `exact`'s penetration-free interval (found without clearance) nearest t within loose's
    interval holding t and within `width` of t: where the part can slide between two faces that
    touch alike (`DepthCandidates.support` within FACE_RATIO of each other: a pin in a bore) and
    the play is a fit's (at most 2 width), the middle of that play, as a designer centres it;
    else the end where the most surface touches (a shoulder on a face, a part resting on
    another). Returns (depth, how); (t, "") when there is no such interval (the pose is a little
    off and penetrates at every depth there) [units]."""
    for a, b in loose.feasible:
        if not a - 1e-9 <= t <= b + 1e-9:
            continue
        inside = [(lo, hi, sup) for (lo, hi), sup in zip(exact.feasible, exact.support) if lo >= a - 1e-9 and hi <= b + 1e-9]
        inside = [iv for iv in inside if max(iv[0] - t, t - iv[1], 0.0) <= width]
        if not inside:
            return t, ""
        lo, hi, (s_lo, s_hi) = min(inside, key=lambda iv: max(iv[0] - t, t - iv[1], 0.0))
        ends = [(float(e), int(n)) for e, n in ((lo, s_lo), (hi, s_hi)) if -exact.reach < e < exact.reach and n > 0]
        if len(ends) == 2 and max(s_lo, s_hi) <= FACE_RATIO * min(s_lo, s_hi) and hi - lo <= 2 * width:
            return float(lo + hi) / 2, f"the middle of a {hi - lo:.2f} play between faces touching alike ({s_lo}, {s_hi} samples)"
        ends = [en for en in ends if abs(en[0] - t) <= width]
        if ends:
            e, n = max(ends, key=lambda en: en[1])
            return e, f"where the most surface touches ({n} samples)"
    return t, ""


def _profile(intervals: list[tuple[float, float]], reach: float, step: float) -> tuple[np.ndarray, np.ndarray]:
    """S(t) on a grid of `step`: each inside interval (a, b) adds its tent min(t - a, b - t).

    The tents are added interval after interval (np.add.at keeps that order), in chunks of
    grid points, so S is the same to the bit as adding them one by one."""
    t = np.arange(-reach, reach + step / 2, step)
    S = np.zeros(len(t))
    if not intervals:
        return t, S
    ab = np.asarray(intervals, float).reshape(-1, 2)
    i, j = np.searchsorted(t, ab[:, 0]), np.searchsorted(t, ab[:, 1])
    n = np.maximum(j - i, 0)
    ends = np.cumsum(n)
    lo = 0
    while lo < len(ab):  # about 2**22 grid points at a time
        hi = max(int(np.searchsorted(ends, ends[lo] - n[lo] + (1 << 22), side="right")), lo + 1)
        k = np.repeat(np.arange(lo, hi), n[lo:hi])
        g = np.arange(len(k)) - np.repeat(ends[lo:hi] - n[lo:hi] - (ends[lo] - n[lo]), n[lo:hi]) + i[k]
        np.add.at(S, g, np.minimum(t[g] - ab[k, 0], ab[k, 1] - t[g]))
        lo = hi
    return t, S


def seats(cands: DepthCandidates, width: float, wall_ratio: float = 1.5, floor: float = 1e-3) -> list[Seat]:
    """Depths where the part fits into a placed part: the V-shaped dips of the overlap profile S(t).

    t* is a seat when S(t*) = min S over [t* - width, t* + width] and on both sides the highest S
    within `width` is at least wall_ratio * S(t*) + floor * size * samples: the part can neither go
    deeper nor come out along v without pushing through more material. Neighbouring grid points
    that qualify (a flat clean fit) make one seat at their middle. A plain contact (resting on a
    face) has a wall on one side only and is no seat.

    Args:
        cands: the result of `depth_candidates`.
        width: the widest seat and the wall search distance [units] (a few % of the part size).
        wall_ratio: how much higher than the seat both walls must be.
        floor: the least wall height per sample, as a fraction of `width` [-].
    """
    t, S = cands.t, cands.overlap
    n = max(cands.samples, 1)
    if len(t) < 3:
        return []
    step = float(t[1] - t[0])
    k = max(round(width / step), 1)
    lo_max = _window(S, k, np.max, side=-1)
    hi_max = _window(S, k, np.max, side=1)
    win_min = np.minimum(_window(S, k, np.min, side=-1), _window(S, k, np.min, side=1))
    need = wall_ratio * S + floor * width * n
    ok = (win_min >= S) & (lo_max >= need) & (hi_max >= need)
    ok[:k] = ok[-k:] = False  # a dip at the end of the searched range is not closed
    out: list[Seat] = []
    for run in np.split(np.flatnonzero(ok), np.flatnonzero(np.diff(np.flatnonzero(ok)) > 1) + 1):
        if len(run) == 0:
            continue
        i = int(run[len(run) // 2])
        out.append(Seat(float(t[run].mean()), float(S[i] / n), float(min(lo_max[i], hi_max[i]) / n)))
    return out


def _window(x: np.ndarray, k: int, reduce, side: int) -> np.ndarray:
    """reduce (np.max or np.min) over the k samples before (side -1) or after (side +1) each index;
    beyond the ends counts as -inf for max and +inf for min."""
    pad = np.full(k, -np.inf if reduce is np.max else np.inf)
    view = np.lib.stride_tricks.sliding_window_view(np.concatenate([pad, x, pad]), k)
    # view[j] covers the padded x[j - k : j]; the k after index i start at padded i + k + 1.
    idx = np.arange(len(x)) + (0 if side < 0 else k + 1)
    return reduce(view[idx], axis=1)
