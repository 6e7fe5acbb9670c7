"""Solid modelling helpers on manifold3d (booleans, revolves, extrusions) returning trimesh.

Lengths are in the caller's units (the bundled parts use mm). Circles use 64 segments so that
curved faces meet at 5.6 deg, well under the drawing's feature angle.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh
from manifold3d import CrossSection, Manifold

SEGMENTS = 64


def to_trimesh(solid: Manifold) -> trimesh.Trimesh:
    mesh = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3].astype(float), np.asarray(mesh.tri_verts), process=True)


def box(size: Sequence[float], centre: Sequence[float] = (0, 0, 0)) -> Manifold:
    return Manifold.cube(list(map(float, size)), center=True).translate(list(map(float, centre)))


def chamfered_box(size: Sequence[float], chamfer: float, centre: Sequence[float] = (0, 0, 0)) -> Manifold:
    """A box whose edges are all chamfered by `chamfer`."""
    sx, sy, sz = size
    c = chamfer
    parts = [box((sx - 2 * c, sy - 2 * c, sz)), box((sx, sy - 2 * c, sz - 2 * c)), box((sx - 2 * c, sy, sz - 2 * c))]
    return Manifold.batch_hull(parts).translate(list(map(float, centre)))


def lead_in(size: Sequence[float], chamfer: float, top: float) -> Manifold:
    """A cut that chamfers the mouth of a rectangular pocket `size` (x, y) whose rim lies at
    height `top`: its walls widen at 45 deg by `chamfer` on every side from `chamfer` below the
    rim up to it (and on above it, so the cut clears the face)."""
    sx, sy = map(float, size)
    c, e = float(chamfer), 0.5
    bottom = box((sx, sy, 1e-3), (0, 0, top - c))
    mouth = box((sx + 2 * (c + e), sy + 2 * (c + e), 1e-3), (0, 0, top + e))
    return Manifold.batch_hull([bottom, mouth])


def _orient(solid: Manifold, axis: str) -> Manifold:
    """Turn a solid built along +z to lie along `axis` ("x", "y" or "z")."""
    if axis == "z":
        return solid
    if axis == "x":
        return solid.rotate([0.0, 90.0, 0.0])
    if axis == "y":
        return solid.rotate([-90.0, 0.0, 0.0])
    raise ValueError(f"unknown axis {axis!r}; valid choices: 'x', 'y', 'z'")


def cylinder(
    r: float,
    h: float,
    base: Sequence[float] = (0, 0, 0),
    axis: str = "z",
    r_top: float | None = None,
    segments: int = SEGMENTS,
) -> Manifold:
    """A cylinder (or cone frustum) of radius r from `base` along +axis for length h."""
    solid = Manifold.cylinder(float(h), float(r), float(r if r_top is None else r_top), segments)
    return _orient(solid, axis).translate(list(map(float, base)))


def revolve(
    profile: Sequence[tuple[float, float]], base: Sequence[float] = (0, 0, 0), axis: str = "z", segments: int = SEGMENTS
) -> Manifold:
    """Revolve a closed (radius, height) profile about +axis through `base`, in `segments` steps."""
    solid = CrossSection([list(map(list, profile))]).revolve(int(segments))
    return _orient(solid, axis).translate(list(map(float, base)))


def prism(polygon: Sequence[tuple[float, float]], h: float, base: Sequence[float] = (0, 0, 0), axis: str = "z") -> Manifold:
    """Extrude a closed (x, y) polygon along +axis for length h."""
    solid = CrossSection([list(map(list, polygon))]).extrude(float(h))
    return _orient(solid, axis).translate(list(map(float, base)))


def regular_polygon(n: int, circumradius: float, phase_deg: float = 0.0) -> list[tuple[float, float]]:
    a = np.radians(phase_deg) + np.arange(n) * 2 * np.pi / n
    return [(float(circumradius * np.cos(t)), float(circumradius * np.sin(t))) for t in a]


def hex_prism(across_flats: float, h: float, base: Sequence[float] = (0, 0, 0), axis: str = "z") -> Manifold:
    return prism(regular_polygon(6, across_flats / np.sqrt(3.0), 30.0), h, base, axis)


def gear_profile(teeth: int, module: float, samples_per_tooth: int = 12) -> list[tuple[float, float]]:
    """A spur-gear outline: trapezoidal teeth between the root and tip circles."""
    rp = teeth * module / 2
    ra, rf = rp + module, rp - 1.25 * module
    pts = []
    pitch = 2 * np.pi / teeth
    for k in range(teeth):
        a0 = k * pitch
        # root land, flank up, tip land, flank down: fractions of the tooth pitch
        for frac, r in ((0.0, rf), (0.2, rf), (0.33, ra), (0.67, ra), (0.8, rf)):
            t = a0 + frac * pitch
            pts.append((float(r * np.cos(t)), float(r * np.sin(t))))
    return pts


def star_profile(lobes: int, r_out: float, r_in: float) -> list[tuple[float, float]]:
    """A rounded-lobe knob outline."""
    t = np.linspace(0, 2 * np.pi, lobes * 16, endpoint=False)
    r = r_in + (r_out - r_in) * (0.5 + 0.5 * np.cos(lobes * t))
    return [(float(a), float(b)) for a, b in zip(r * np.cos(t), r * np.sin(t))]


def union(*solids: Manifold) -> Manifold:
    return Manifold.batch_boolean(list(solids), _op("Add"))


def difference(solid: Manifold, *cuts: Manifold) -> Manifold:
    return solid - Manifold.batch_boolean(list(cuts), _op("Add")) if cuts else solid


def _op(name: str):
    from manifold3d import OpType

    return getattr(OpType, name)
