"""Depth along view_dir settled by what an assembly means: the part does not penetrate the parts
already placed, and it touches one of them.

Sliding the moved part by t along a direction v, a surface sample p of the moved part lies inside
a placed solid for the t where p + t v is inside it, and a sample q of a placed part lies inside the
moved part for the t where q - t v is inside the moved part at t = 0. Both come exactly from the
crossings of one ray per sample with the other meshes (inside = between an odd and the next even
crossing). The union of those t intervals is where the parts penetrate; the rest of [-reach, reach]
is feasible, and the ends of the feasible intervals are the contact positions (mated depths).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import trimesh

from sketch2pose.parts import Part


@dataclass(frozen=True)
class DepthCandidates:
    """The depths a moved part may take along v.

    Attributes:
        contacts: offsets t where it touches a placed part without penetrating [units], sorted.
        feasible: (K, 2) intervals of t free of penetration [units].
        reach: the searched range is [-reach, reach] [units].
    """

    contacts: np.ndarray
    feasible: np.ndarray
    reach: float


def _samples(mesh: trimesh.Trimesh, n: int, seed: int, inset: float) -> np.ndarray:
    """Surface samples (vertices + even samples) moved `inset` inwards along their normals."""
    pts, faces = trimesh.sample.sample_surface_even(mesh, n, seed=seed)
    p = np.concatenate([np.asarray(mesh.vertices), pts])
    normals = np.concatenate([np.asarray(mesh.vertex_normals), np.asarray(mesh.face_normals)[faces]])
    return p - inset * normals


def _inside_intervals(
    origins: np.ndarray, direction: np.ndarray, mesh: trimesh.Trimesh, reach: float
) -> list[tuple[float, float]]:
    """Parameter intervals s in [0, 2 reach] along origin + s direction that lie inside `mesh`."""
    dirs = np.tile(direction, (len(origins), 1))
    locs, ray_idx, _ = mesh.ray.intersects_location(origins, dirs, multiple_hits=True)
    if len(locs) == 0:
        return []
    s = np.einsum("ij,j->i", locs - origins[ray_idx], direction)
    order = np.lexsort((s, ray_idx))
    s, ray_idx = s[order], ray_idx[order]
    out = []
    for r in np.unique(ray_idx):
        hits = np.unique(np.round(s[ray_idx == r], 9))  # a ray through an edge hits two faces
        for a, b in zip(hits[0::2], hits[1::2]):
            if b > a + 1e-9:
                out.append((float(a), float(b)))
    return out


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
        clearance: interpenetration up to this across the surfaces is allowed [units]: both parts'
            samples move this far inwards, so a pose a little off in the drawing plane still seats
            (the solver passes its in-plane uncertainty).
    """
    v = np.asarray(direction, float)
    v = v / np.linalg.norm(v)
    tol = 0.002 * moved.size if tolerance is None else tolerance
    m_mesh = moved.physics_mesh(5000).copy()
    m_mesh.apply_transform(T_world_moved)
    intervals: list[tuple[float, float]] = []
    p = _samples(m_mesh, samples, seed, clearance / 2)
    for part, T in placed:
        mesh = part.physics_mesh(5000).copy()
        mesh.apply_transform(T)
        # Moved samples inside the placed part: rays from p - reach v along +v; s = t + reach.
        intervals += [(a - reach, b - reach) for a, b in _inside_intervals(p - reach * v, v, mesh, reach)]
        # Placed samples inside the moved part: q - t v inside it, rays from q + reach v along -v.
        q = _samples(mesh, samples, seed + 1, clearance / 2)
        intervals += [(a - reach, b - reach) for a, b in _inside_intervals(q + reach * v, -v, m_mesh, reach)]
    bad = _union(intervals, -reach, reach, tol)
    feasible, start = [], -reach
    for a, b in bad:
        if a > start:
            feasible.append((start, a))
        start = max(start, b)
    if start < reach:
        feasible.append((start, reach))
    contacts = sorted({round(x, 9) for iv in feasible for x in iv if -reach < x < reach})
    return DepthCandidates(np.asarray(contacts, float), np.asarray(feasible, float).reshape(-1, 2), float(reach))
