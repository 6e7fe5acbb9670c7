"""Seeded procedural mechanical parts (plates, brackets, shafts, flanges, blocks with holes,
slots, steps and chamfers) and part pairs with an assembled pose, for training diversity.

All randomness comes from the numpy Generator passed in; sizes are in mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from manifold3d import Manifold

from sketch2pose.errors import choices_message
from sketch2pose.parts import Part, make_part
from sketch2pose.shapes import box, chamfered_box, cylinder, difference, revolve, to_trimesh, union
from sketch2pose.symmetry import Symmetry

FAMILIES = ("plate", "bracket", "shaft", "flange", "block")


@dataclass(frozen=True)
class _Solid:
    solid: Manifold
    symmetry: dict
    holes: tuple[tuple[float, float, float, float], ...] = ()  # (x, y, z_top, radius) of vertical holes


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def _plate(rng: np.random.Generator) -> _Solid:
    lx, ly, t = _u(rng, 35, 70), _u(rng, 25, 50), _u(rng, 5, 12)
    body = chamfered_box((lx, ly, t), min(1.5, t / 4), (0, 0, t / 2)) if rng.random() < 0.5 else box((lx, ly, t), (0, 0, t / 2))
    cuts, holes = [], []
    pattern = rng.choice(["centre", "pair", "four", "random"])
    r = _u(rng, 2.5, min(lx, ly) / 6)
    if pattern == "centre":
        pts = [(0.0, 0.0)]
    elif pattern == "pair":
        pts = [(-lx / 4, 0.0), (lx / 4, 0.0)]
    elif pattern == "four":
        pts = [(sx * lx / 3.2, sy * ly / 3.2) for sx in (-1, 1) for sy in (-1, 1)]
    else:
        pts = [(_u(rng, -lx / 2 + r + 2, lx / 2 - r - 2), _u(rng, -ly / 2 + r + 2, ly / 2 - r - 2))]
    for x, y in pts:
        cuts.append(cylinder(r, t + 2, (x, y, -1)))
        holes.append((x, y, t, r))
    if rng.random() < 0.4:  # a slot along x
        w = _u(rng, 3, 6)
        cuts.append(
            union(
                box((lx / 3, w, t + 2), (0, -ly / 2 + w + 3, t / 2)),
                cylinder(w / 2, t + 2, (-lx / 6, -ly / 2 + w + 3, -1)),
                cylinder(w / 2, t + 2, (lx / 6, -ly / 2 + w + 3, -1)),
            )
        )
    sym = (
        {"kind": "nfold", "n": 2, "axis": [0, 0, 1], "origin": [0, 0, 0]}
        if pattern in ("centre", "pair", "four") and len(cuts) == len(pts)
        else {"kind": "none"}
    )
    return _Solid(difference(body, *cuts), sym, tuple(holes))


def _bracket(rng: np.random.Generator) -> _Solid:
    lx, ly, t, hz = _u(rng, 35, 60), _u(rng, 20, 40), _u(rng, 4, 8), _u(rng, 25, 45)
    body = union(box((lx, ly, t), (0, 0, t / 2)), box((t, ly, hz), (-lx / 2 + t / 2, 0, hz / 2)))
    r = _u(rng, 2.5, 5)
    cuts = [cylinder(r, t + 4, (-lx / 2 - 1, 0, hz * 0.65), "x"), cylinder(r, t + 2, (lx / 5, 0, -1))]
    if rng.random() < 0.5:  # a gusset
        gusset = Manifold.hull(
            union(
                box((0.1, t, t), (-lx / 2 + t, 0, t)),
                box((0.1, t, t), (-lx / 2 + t, 0, hz * 0.4)),
                box((0.1, t, t), (-lx / 2 + lx * 0.35, 0, t)),
            )
        )
        body = union(body, gusset.translate([0, ly / 2 - t / 2, 0]))
    return _Solid(difference(body, *cuts), {"kind": "none"}, ((lx / 5, 0.0, t, r),))


def _shaft(rng: np.random.Generator, radius: float | None = None) -> _Solid:
    n_steps = int(rng.integers(1, 4))
    r0 = radius or _u(rng, 4, 9)
    z, prof = 0.0, [(0.0, 0.0)]
    c = min(0.8, r0 / 5)
    prof += [(r0 - c, 0.0), (r0, c)]
    r = r0
    for k in range(n_steps):
        z += _u(rng, 10, 25)
        prof.append((r, z))
        r = r + _u(rng, 2, 6) if (k == 0 and radius is not None) or rng.random() < 0.6 else max(2.5, r - _u(rng, 1, 3))
        prof.append((r, z))
    z += _u(rng, 4, 20)
    prof += [(r, z - min(0.8, r / 5)), (max(r - min(0.8, r / 5), 0.5), z), (0.0, z)]
    return _Solid(revolve(prof), {"kind": "continuous", "axis": [0, 0, 1], "origin": [0, 0, 0]})


def _flange(rng: np.random.Generator) -> _Solid:
    R, t = _u(rng, 20, 35), _u(rng, 5, 10)
    hub_r, hub_h = _u(rng, 0.35, 0.6) * R, _u(rng, 5, 15)
    bore = _u(rng, 0.3, 0.8) * hub_r
    n = int(rng.choice([3, 4, 5, 6, 8]))
    hole_r, pitch = _u(rng, 2, 4), (R + hub_r) / 2
    body = union(cylinder(R, t), cylinder(hub_r, hub_h, (0, 0, t)))
    angles = np.arange(n) * 2 * np.pi / n
    cuts = [cylinder(bore, t + hub_h + 2, (0, 0, -1))] + [
        cylinder(hole_r, t + 2, (pitch * np.cos(a), pitch * np.sin(a), -1)) for a in angles
    ]
    return _Solid(
        difference(body, *cuts), {"kind": "nfold", "n": n, "axis": [0, 0, 1], "origin": [0, 0, 0]}, ((0.0, 0.0, t + hub_h, bore),)
    )


def _block(rng: np.random.Generator) -> _Solid:
    lx, ly, lz = _u(rng, 25, 50), _u(rng, 20, 40), _u(rng, 15, 35)
    body = (
        chamfered_box((lx, ly, lz), _u(rng, 0.5, 2.5), (0, 0, lz / 2))
        if rng.random() < 0.6
        else box((lx, ly, lz), (0, 0, lz / 2))
    )
    cuts, holes = [], []
    if rng.random() < 0.6:  # a step cut off one end
        sx, sz = _u(rng, 0.2, 0.45) * lx, _u(rng, 0.3, 0.6) * lz
        cuts.append(box((sx + 1, ly + 2, sz + 1), (lx / 2 - sx / 2 + 0.5, 0, lz - sz / 2 + 0.5)))
    if rng.random() < 0.5:  # a slot through the top along y
        w, d = _u(rng, 4, lx / 4), _u(rng, 3, lz / 3)
        cuts.append(box((w, ly + 2, d + 1), (-lx / 5, 0, lz - d / 2 + 0.5)))
    if rng.random() < 0.7:
        r = _u(rng, 2.5, min(lx, ly) / 5)
        cuts.append(cylinder(r, lz + 2, (0, 0, -1)))
        holes.append((0.0, 0.0, lz, r))
    return _Solid(difference(body, *cuts), {"kind": "none"}, tuple(holes))


_BUILDERS = {"plate": _plate, "bracket": _bracket, "shaft": _shaft, "flange": _flange, "block": _block}


def _to_part(name: str, s: _Solid, centre_frame: bool = True) -> tuple[Part, np.ndarray]:
    mesh = to_trimesh(s.solid)
    c = mesh.bounds.mean(axis=0) if centre_frame else np.zeros(3)
    mesh.apply_translation(-c)
    sym = dict(s.symmetry)
    if sym["kind"] != "none":
        sym["origin"] = (np.asarray(sym["origin"], float) - c).tolist()
    T = np.eye(4)
    T[:3, 3] = c
    return make_part(name, mesh, "mm", Symmetry.from_dict(sym)), T


def random_part(rng: np.random.Generator, family: str | None = None, name: str = "part") -> Part:
    """One random part of a family (default: a random family), in its bounding-box-centre frame."""
    family = family or str(rng.choice(FAMILIES))
    if family not in _BUILDERS:
        raise ValueError(choices_message("part family", family, FAMILIES))
    return _to_part(name, _BUILDERS[family](rng))[0]


def random_pair(rng: np.random.Generator) -> tuple[Part, Part, np.ndarray, np.ndarray]:
    """A base part, a moved part and their assembled poses (T_world_base, T_world_moved).

    The moved part either goes into one of the base's vertical holes (a shaft of matching
    diameter) or rests on the base's top face.
    """
    base_family = str(rng.choice(["plate", "bracket", "flange", "block"]))
    base_solid = _BUILDERS[base_family](rng)
    base, T_base = _to_part("base", base_solid)
    top = float(base_solid.solid.bounding_box()[5])
    if base_solid.holes and rng.random() < 0.6:
        x, y, z_top, r = base_solid.holes[int(rng.integers(len(base_solid.holes)))]
        moved_solid = _shaft(rng, radius=r - 0.2)
        depth = min(z_top, _u(rng, 0.5, 1.0) * z_top)
        placed = moved_solid.solid.translate([x, y, z_top - depth])
        moved, T_moved = _to_part("moved", _Solid(placed, {**moved_solid.symmetry, "origin": [x, y, 0]}))
    else:
        family = str(rng.choice(["block", "plate", "shaft"]))
        s = _BUILDERS[family](rng)
        bb = s.solid.bounding_box()
        bx, by = base_solid.solid.bounding_box()[0::3][:2], base_solid.solid.bounding_box()[1::3][:2]
        x, y = _u(rng, bx[0] * 0.3, bx[1] * 0.3), _u(rng, by[0] * 0.3, by[1] * 0.3)
        yaw = float(rng.choice([0.0, 90.0])) if family != "shaft" else 0.0
        placed = s.solid.rotate([0.0, 0.0, yaw]).translate([x, y, top - bb[2]])
        origin = [x, y, 0.0]
        moved, T_moved = _to_part(
            "moved",
            _Solid(
                placed,
                {**s.symmetry, "axis": s.symmetry.get("axis", [0, 0, 1]), "origin": origin}
                if s.symmetry["kind"] != "none"
                else s.symmetry,
            ),
        )
    return base, moved, T_base, T_moved
