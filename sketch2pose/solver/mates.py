"""Mates: starts with the part's cylinder on a placed part's free bore or shaft.

Most steps of an assembly manual put a part into or onto one placed before: a peg into a hole,
a bearing into a bore, a nut onto a bolt, a pulley onto a shaft, drawn seated or hovering off
the seat along its axis. When the part is mostly hidden, or drawn where the placed parts'
lines are dense (a gear's teeth explain almost any small part's lines), the coarse search's
best place in the drawing can be a decoy, and its quarter turns and principal alignments can
miss the mate's axis by degrees. A mate pins both: the part's cylinder (a shaft, a bore:
`geometry.cylinders`) goes onto a placed part's cylinder of the other kind and a like radius,
the part turned so the axes coincide (both ways round; about the axis, at every SPIN_DEG of its
symmetry's period) and slid along the axis to where its drawing fits the sketch best (the
orthographic drawing moves with it: one drawing per turn, the slide by `ShiftSearch.at`).

A bore that another placed part already fills (a coaxial cylinder of the other kind, of a like
radius, along FILLED of its length) is taken: two bearings of one kind go one to a bore. A bolt
through a plate is not filled by the plate's hole: the nut's place on it is left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from sketch2pose.geometry.cylinders import MAX_FACES, Cylinder, mesh_cylinders
from sketch2pose.geometry.poses import shifted

RADIUS_TOL = 0.15  # mating radii may differ by this share of the larger (a thread's minor and major)
SPIN_DEG = 30.0  # turns about the axis tried per period of the part's symmetry [deg]
MAX_SLIDE = 200  # positions along the axis scored per turn
FILLED = 0.8  # a cylinder another part's runs along for this share of its length is taken


@dataclass(frozen=True)
class Mate:
    """A pose of the part with one of its cylinders on a placed part's.

    Attributes:
        partner: the placed part's name.
        T: the part's pose (4x4), its cylinder centred on the partner's [units].
        axis: the partner cylinder's unit axis in the world.
        reach: how far along the axis the part may slide from T and still mate or hover [units].
        key: (partner, which of its cylinders, which of the part's, which way round): the mates
            that differ by a turn about the axis alone share it.
    """

    partner: str
    T: np.ndarray
    axis: np.ndarray
    reach: float
    key: tuple


def part_cylinders(part) -> list[Cylinder]:
    """The part's cylinders in its own frame (searched once per mesh, on its real facets up to
    MAX_FACES: a decimated copy moves the vertices off the cylinders)."""
    return mesh_cylinders(part.physics_mesh(MAX_FACES))


def free_cylinders(placed: list) -> list[tuple[str, Cylinder]]:
    """(name, cylinder in the world) of every placed part's cylinder that no other placed part fills
    (see the module's docstring)."""
    world = [(q.name, c.moved(T)) for q, T in placed for c in part_cylinders(q)]
    out = []
    for name, c in world:
        filled = any(
            other != name and f.hole != c.hole and radii_match(f.radius, c.radius)
            and c.coaxial(f, 0.1 * c.radius) and c.overlap(f) >= FILLED * c.length
            for other, f in world
        )  # fmt: skip
        if not filled:
            out.append((name, c))
    return out


def radii_match(a: float, b: float) -> bool:
    """Whether two radii can mate: |a - b| <= RADIUS_TOL max(a, b)."""
    return abs(a - b) <= RADIUS_TOL * max(a, b)


def spins(part, axis_part: np.ndarray) -> np.ndarray:
    """The turns about a cylinder's axis (in the part frame) to try [rad]: one for a part round
    about that axis, else every SPIN_DEG over the period of its symmetry about it (360 deg
    without one)."""
    sym = part.symmetry
    about = sym.kind != "none" and abs(float(np.asarray(sym.axis, float) @ axis_part)) > np.cos(np.radians(5.0))
    if about and sym.kind == "continuous":
        return np.zeros(1)
    period = 360.0 / sym.n if about and sym.kind == "nfold" else 360.0
    return np.radians(np.arange(0.0, period - 1e-9, min(SPIN_DEG, period)))


def mate_poses(part, placed: list, max_hover: float) -> list[Mate]:
    """Every pose of the part with a cylinder of it centred on a free cylinder of a placed part of
    the other kind and a like radius: the axes made one (both ways round), each turn of `spins`
    about it. `max_hover` [units]: how far off the seat an exploded view may draw it."""
    out = []
    free = free_cylinders(placed)
    for i, c_m in enumerate(part_cylinders(part)):
        for j, (name, c_q) in enumerate(free):
            if c_q.hole == c_m.hole or not radii_match(c_q.radius, c_m.radius):
                continue
            reach = 0.5 * (c_q.length + c_m.length) + max_hover
            for sign in (1.0, -1.0):
                R0 = _turn_onto(c_m.axis, sign * c_q.axis)
                for phi in spins(part, c_m.axis):
                    # the spin about the part's own axis first, then onto the partner's
                    R = R0 @ Rotation.from_rotvec(phi * c_m.axis).as_matrix()
                    T = np.eye(4)
                    T[:3, :3], T[:3, 3] = R, c_q.point - R @ c_m.point
                    out.append(Mate(name, T, c_q.axis, reach, (name, j, i, sign)))
    return out


def _turn_onto(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least rotation taking unit vector a onto unit vector b."""
    axis = np.cross(a, b)
    s, c = float(np.linalg.norm(axis)), float(np.clip(a @ b, -1.0, 1.0))
    if s < 1e-9:
        if c > 0:
            return np.eye(3)
        # half a turn about any axis square to a
        q = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        return Rotation.from_rotvec(np.pi * q / np.linalg.norm(q)).as_matrix()
    return Rotation.from_rotvec(np.arctan2(s, c) * axis / s).as_matrix()


def mate_starts(scorer, search, part, cam, placed: list, max_hover: float, n: int) -> list[tuple[float, np.ndarray]]:
    """The n best mates (`mate_poses`) as (drawing distance [px], pose): each drawn alone once and
    slid along its axis over its reach, a pixel at a time in the drawing (`search`: the step's
    `ShiftSearch`), to where it fits best; the best turn of each `Mate.key`."""
    right, up = np.asarray(cam.screen_right, float), np.asarray(cam.screen_up, float)
    best: dict[tuple, tuple[float, np.ndarray]] = {}
    for m in mate_poses(part, placed, max_hover):
        alone = scorer.draw_alone(m.T)
        if not alone.any():
            continue
        # a slide of s along the axis moves the drawing by s (-a.up, a.right) / units_per_px [px]
        px = np.array([-(m.axis @ up), m.axis @ right]) / cam.units_per_px
        per_px = float(np.linalg.norm(px))
        count = min(MAX_SLIDE, int(2.0 * m.reach * per_px) + 1) if per_px > 0.05 else 1
        slide = np.linspace(-m.reach, m.reach, count) if count > 1 else np.zeros(1)
        shifts = np.rint(slide[:, None] * px[None]).astype(int)
        d = np.asarray(search.at(alone, [tuple(s) for s in shifts]))
        i = int(np.argmin(d))
        if m.key not in best or d[i] < best[m.key][0]:
            best[m.key] = (float(d[i]), shifted(m.T, slide[i] * m.axis))
    return sorted(best.values(), key=lambda x: x[0])[:n]
