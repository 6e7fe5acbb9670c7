"""Seeded procedural mechanical parts (plates, brackets, shafts, flanges, blocks with holes,
slots, steps and chamfers) and part pairs with an assembled pose, for training diversity.

All randomness comes from the numpy Generator passed in; sizes are in mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from manifold3d import Manifold

from sketch2pose.cad.parts import Part, make_part
from sketch2pose.cad.shapes import box, chamfered_box, cylinder, difference, revolve, to_trimesh, union
from sketch2pose.errors import choices_message
from sketch2pose.geometry.symmetry import Symmetry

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


MATES = ("hole", "top", "slot", "under")
DEFAULT_MATES = ("hole", "top")


def random_pair(rng: np.random.Generator, mates: tuple[str, ...] = DEFAULT_MATES) -> tuple[Part, Part, np.ndarray, np.ndarray]:
    """A base part, a moved part and their assembled poses (T_world_base, T_world_moved).

    How the moved part meets the base (`mates`, any of MATES):
      - "hole": a shaft of matching diameter stands in one of the base's vertical holes;
      - "top": a block, plate or shaft rests on the base's top face;
      - "slot": a slider (a T-nut in a T-slot, or a block with a boss in an open slot) sits in a
        slot running the length of a rail, mostly hidden inside it;
      - "under": a stepped pin comes up through one of the base's holes from below, its head
        under the base (hidden from an ISO view from above).
    The default pair draws "hole" (60 % of bases with holes) or "top", the pool of the agents
    trained before the other mates existed.
    """
    mates = tuple(mates)
    bad = [m for m in mates if m not in MATES]
    if not mates:
        raise ValueError(f"no procedural mates given; valid choices: {', '.join(map(repr, MATES))}")
    if bad:
        raise ValueError(choices_message("procedural mate", bad[0], MATES))
    if set(mates) == set(DEFAULT_MATES):
        base_solid = _BUILDERS[str(rng.choice(["plate", "bracket", "flange", "block"]))](rng)
        if base_solid.holes and rng.random() < 0.6:
            return _hole_pair(rng, base_solid)
        return _top_pair(rng, base_solid, on_footprint=False)
    mate = str(rng.choice(sorted(set(mates))))
    if mate == "slot":
        return _slot_pair(rng)
    if mate == "top":
        return _top_pair(rng, _BUILDERS[str(rng.choice(["plate", "bracket", "flange", "block"]))](rng))
    base_solid = _BUILDERS[str(rng.choice(["plate", "bracket", "flange"]))](rng)  # these always have a hole
    return _hole_pair(rng, base_solid) if mate == "hole" else _under_pair(rng, base_solid)


def _pick_hole(rng: np.random.Generator, base_solid: _Solid) -> tuple[float, float, float, float]:
    return base_solid.holes[int(rng.integers(len(base_solid.holes)))]


def _hole_pair(rng: np.random.Generator, base_solid: _Solid) -> tuple[Part, Part, np.ndarray, np.ndarray]:
    base, T_base = _to_part("base", base_solid)
    x, y, z_top, r = _pick_hole(rng, base_solid)
    moved_solid = _shaft(rng, radius=r - 0.2)
    depth = min(z_top, _u(rng, 0.5, 1.0) * z_top)
    placed = moved_solid.solid.translate([x, y, z_top - depth])
    moved, T_moved = _to_part("moved", _Solid(placed, {**moved_solid.symmetry, "origin": [x, y, 0]}))
    return base, moved, T_base, T_moved


def _top_pair(
    rng: np.random.Generator, base_solid: _Solid, on_footprint: bool = True
) -> tuple[Part, Part, np.ndarray, np.ndarray]:
    """A part resting on the base: on the highest point of the base under its footprint, or, with
    on_footprint False (the default pool's pairs), at the height of the base's bounding box,
    which leaves it floating over a bracket's plate at the height of the bracket's wall."""
    base, T_base = _to_part("base", base_solid)
    family = str(rng.choice(["block", "plate", "shaft"]))
    s = _BUILDERS[family](rng)
    bb = s.solid.bounding_box()
    bx, by = base_solid.solid.bounding_box()[0::3][:2], base_solid.solid.bounding_box()[1::3][:2]
    x, y = _u(rng, bx[0] * 0.3, bx[1] * 0.3), _u(rng, by[0] * 0.3, by[1] * 0.3)
    yaw = float(rng.choice([0.0, 90.0])) if family != "shaft" else 0.0
    turned = s.solid.rotate([0.0, 0.0, yaw])
    top = float(base_solid.solid.bounding_box()[5])
    if on_footprint:
        fb = turned.translate([x, y, 0.0]).bounding_box()
        column = box((fb[3] - fb[0], fb[4] - fb[1], 1e3), ((fb[0] + fb[3]) / 2, (fb[1] + fb[4]) / 2, 0.0))
        under = base_solid.solid ^ column
        top = float(under.bounding_box()[5]) if not under.is_empty() else top
    placed = turned.translate([x, y, top - bb[2]])
    origin = [x, y, 0.0]
    sym = s.symmetry
    if sym["kind"] != "none":
        sym = {**sym, "axis": sym.get("axis", [0, 0, 1]), "origin": origin}
    moved, T_moved = _to_part("moved", _Solid(placed, sym))
    return base, moved, T_base, T_moved


def _under_pair(rng: np.random.Generator, base_solid: _Solid) -> tuple[Part, Part, np.ndarray, np.ndarray]:
    """A stepped pin through a hole from below: `_shaft` turned upside down, its first (hole-sized)
    section up through the hole, the shoulder against the base's bottom face (z = 0)."""
    base, T_base = _to_part("base", base_solid)
    x, y, _, r = _pick_hole(rng, base_solid)
    pin = _shaft(rng, radius=r - 0.2)
    verts = np.asarray(pin.solid.to_mesh().vert_properties)[:, :3]
    wider = np.hypot(verts[:, 0], verts[:, 1]) > r + 0.5  # `_shaft` widens after the hole-sized section
    shoulder = float(verts[wider, 2].min())
    placed = pin.solid.rotate([180.0, 0.0, 0.0]).translate([x, y, shoulder])  # z -> shoulder - z
    moved, T_moved = _to_part("moved", _Solid(placed, {**pin.symmetry, "origin": [x, y, 0]}))
    return base, moved, T_base, T_moved


def _slot_pair(rng: np.random.Generator) -> tuple[Part, Part, np.ndarray, np.ndarray]:
    """A rail with a slot along x, open at the top, and a slider in it (clearance 0.2 mm a side)."""
    length, width, height = _u(rng, 50, 90), _u(rng, 24, 40), _u(rng, 18, 32)
    rail = (
        chamfered_box((length, width, height), 1.0, (0, 0, height / 2))
        if rng.random() < 0.5
        else box((length, width, height), (0, 0, height / 2))
    )
    slider_len = _u(rng, 0.2, 0.4) * length
    x = _u(rng, -0.5, 0.5) * (length - slider_len) * 0.8
    if rng.random() < 0.5:  # a T-slot: a narrow mouth over a wider cavity; a T-nut in it
        mouth_w, mouth_d = _u(rng, 0.2, 0.3) * width, _u(rng, 0.15, 0.25) * height
        cav_w, cav_d = _u(rng, 0.45, 0.65) * width, _u(rng, 0.15, 0.25) * height
        z_cav = height - mouth_d - cav_d  # the cavity's floor
        slot = union(
            box((length + 2, mouth_w, mouth_d + 1), (0, 0, height - mouth_d / 2 + 0.5)),
            box((length + 2, cav_w, cav_d), (0, 0, z_cav + cav_d / 2)),
        )
        slider = union(
            box((slider_len, cav_w - 0.4, cav_d - 0.2), (x, 0, z_cav + (cav_d - 0.2) / 2)),
            box((slider_len, mouth_w - 0.4, mouth_d + 0.01), (x, 0, z_cav + cav_d - 0.2 + mouth_d / 2 - 0.005)),
        )
    else:  # an open rectangular slot; a block in it with a round boss standing out of the rail
        slot_w, slot_d = _u(rng, 0.3, 0.6) * width, _u(rng, 0.25, 0.5) * height
        z_floor = height - slot_d
        slot = box((length + 2, slot_w, slot_d + 1), (0, 0, z_floor + (slot_d + 1) / 2))
        block_h = slot_d * _u(rng, 0.6, 1.0)
        boss_r = min(slot_w / 2 - 0.5, _u(rng, 3, 8))
        slider = union(
            box((slider_len, slot_w - 0.4, block_h), (x, 0, z_floor + block_h / 2)),
            cylinder(boss_r, slot_d - block_h + _u(rng, 4, 12), (x, 0, z_floor + block_h - 0.01)),
        )
    if rng.random() < 0.5:  # a screw hole through the slider
        slider = difference(slider, cylinder(_u(rng, 1.5, 2.5), height + 2, (x, 0, -1)))
    half_turn = {"kind": "nfold", "n": 2, "axis": [0, 0, 1]}
    base, T_base = _to_part("base", _Solid(difference(rail, slot), {**half_turn, "origin": [0, 0, 0]}))
    moved, T_moved = _to_part("moved", _Solid(slider, {**half_turn, "origin": [x, 0, 0]}))
    return base, moved, T_base, T_moved
