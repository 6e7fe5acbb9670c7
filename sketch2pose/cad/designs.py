"""The bundled assemblies, modelled in code (mm, z up) in their assembled positions.

`scripts/make_assets.py` turns each design into meshes and an assembly file under
assets/parts/<assembly>/. Each part's file frame is its bounding-box centre with the design
axes, so the assembled pose of a part is a pure translation (as in tests/data/freecad_sample).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from manifold3d import Manifold

from sketch2pose.cad.shapes import (
    SEGMENTS,
    box,
    chamfered_box,
    cylinder,
    difference,
    gear_profile,
    hex_prism,
    prism,
    revolve,
    star_profile,
    union,
)


@dataclass(frozen=True)
class PartDesign:
    """One part of a design.

    Attributes:
        name: part name in the assembly.
        solid: the solid in assembled design coordinates [mm].
        symmetry: symmetry in design coordinates ({"kind", "axis", "origin", "n"}).
        mesh: mesh file stem (parts sharing a stem share one mesh file, e.g. table legs).
    """

    name: str
    solid: Manifold
    symmetry: dict = field(default_factory=lambda: {"kind": "none"})
    mesh: str | None = None


@dataclass(frozen=True)
class AssemblyDesign:
    name: str
    split: str  # "seen" (training), "unseen" (never trained on) or "multi" (Algorithm 1 demos)
    description: str
    parts: tuple[PartDesign, ...]  # in step order; the first is the base
    fastened: tuple[str, ...] = ()  # held to the base by fasteners the model leaves out


def _cont(axis=(0, 0, 1), origin=(0, 0, 0)) -> dict:
    return {"kind": "continuous", "axis": list(axis), "origin": list(origin)}


def _nfold(n: int, axis=(0, 0, 1), origin=(0, 0, 0)) -> dict:
    return {"kind": "nfold", "n": n, "axis": list(axis), "origin": list(origin)}


# -- parts used in several designs ------------------------------------------------------------
def _peg(z0: float, length: float, r: float, head_r: float, head_h: float, segments: int = SEGMENTS) -> Manifold:
    return revolve(
        [
            (0, z0),
            (r - 0.8, z0),
            (r, z0 + 0.8),
            (r, z0 + length),
            (head_r, z0 + length),
            (head_r, z0 + length + head_h - 1),
            (head_r - 1, z0 + length + head_h),
            (0, z0 + length + head_h),
        ],
        segments=segments,
    )


def fine_peg(segments: int) -> Manifold:
    """plate_peg's peg tessellated in `segments` steps about its axis (about 16 triangles per
    step): the same part as a vendor's fine mesh would give it (benchmarks/solve.py's heavy part)."""
    return _peg(-6.0, 16.0, 5.8, 9.0, 4.0, segments)


def _housing(y_len: float = 30.0, bore: float = 20.0, centre_z: float = 26.0, z0: float = 0.0) -> Manifold:
    base = box((64, y_len, 8), (0, 0, z0 + 4))
    web = box((36, y_len, centre_z - 8), (0, 0, z0 + 8 + (centre_z - 8) / 2))
    boss = cylinder(18, y_len, (0, -y_len / 2, z0 + centre_z), "y")
    holes = [cylinder(4, 20, (x, 0, z0 - 5)) for x in (-24, 24)]
    return difference(union(base, web, boss), cylinder(bore / 2, y_len + 2, (0, -y_len / 2 - 1, z0 + centre_z), "y"), *holes)


def _gear(teeth: int, module: float, thick: float, bore: float, z0: float, keyway: bool = True) -> Manifold:
    g = prism(gear_profile(teeth, module), thick, (0, 0, z0))
    cuts = [cylinder(bore / 2, thick + 2, (0, 0, z0 - 1))]
    if keyway:
        cuts.append(box((5, 5, thick + 2), (0, bore / 2, z0 + thick / 2)))
    return difference(g, *cuts)


def _leg(length: float = 50.0, r: float = 6.0, tenon_r: float = 4.8, tenon_h: float = 4.0) -> Manifold:
    return revolve(
        [(0, 0), (r - 1, 0), (r, 1), (r, length), (tenon_r, length), (tenon_r, length + tenon_h), (0, length + tenon_h)]
    )


# -- the designs --------------------------------------------------------------------------------
def plate_peg() -> AssemblyDesign:
    plate = difference(chamfered_box((60, 40, 10), 1.0, (0, 0, 5)), cylinder(6.0, 12, (0, 0, -1)))
    peg = fine_peg(SEGMENTS)
    return AssemblyDesign(
        "plate_peg",
        "seen",
        "plate with a through hole and a headed peg",
        (PartDesign("plate", plate, _nfold(2)), PartDesign("peg", peg, _cont())),
    )


def lbracket_bolt() -> AssemblyDesign:
    bracket = union(box((50, 30, 6), (0, 0, 3)), box((6, 30, 40), (-22, 0, 20)))
    bracket = difference(bracket, cylinder(4.5, 10, (-26, 0, 26), "x"), cylinder(4.5, 10, (8, 0, -2)))
    bolt = union(hex_prism(13, 6, (-31, 0, 26), "x"), cylinder(4.0, 30, (-25.5, 0, 26), "x"))
    return AssemblyDesign(
        "lbracket_bolt",
        "seen",
        "L-bracket and a hex bolt through its upright",
        (PartDesign("bracket", bracket), PartDesign("bolt", bolt, _nfold(6, (1, 0, 0), (0, 0, 26)))),
    )


def flange_shaft() -> AssemblyDesign:
    flange = union(cylinder(32, 8), cylinder(16, 12, (0, 0, 8)))
    holes = [cylinder(3.5, 12, (24 * np.cos(a), 24 * np.sin(a), -2)) for a in np.radians([45, 135, 225, 315])]
    flange = difference(flange, cylinder(8, 24, (0, 0, -2)), *holes)
    shaft = revolve([(0, -10), (7.4, -10), (7.9, -9.5), (7.9, 20), (12, 20), (12, 26), (6, 26), (6, 43.4), (5.4, 44), (0, 44)])
    return AssemblyDesign(
        "flange_shaft",
        "seen",
        "bolted flange with a hub and a stepped shaft",
        (PartDesign("flange", flange, _nfold(4)), PartDesign("shaft", shaft, _cont())),
    )


def channel_block() -> AssemblyDesign:
    channel = difference(box((70, 44, 26), (0, 0, 13)), box((72, 32, 30), (0, 0, 21)), box((72, 8, 3.01), (0, 0, 4.5)))
    block = union(chamfered_box((30, 31.6, 20), 1.5, (0, 0, 16)), box((30, 7.6, 3), (0, 0, 4.5)))
    block = difference(block, cylinder(4, 30, (0, 0, 0)))
    return AssemblyDesign(
        "channel_block",
        "seen",
        "U-channel with a key groove and a keyed block",
        (PartDesign("channel", channel, _nfold(2)), PartDesign("block", block, _nfold(2))),
    )


def pulley_axle() -> AssemblyDesign:
    pulley = revolve([(5, 0), (25, 0), (25, 2), (19, 8), (25, 14), (25, 16), (5, 16)])
    axle = revolve([(0, -8), (8, -8), (8, -4), (4.9, -4), (4.9, 33.5), (4.4, 34), (0, 34)])
    return AssemblyDesign(
        "pulley_axle",
        "seen",
        "V-groove pulley and a collared axle",
        (PartDesign("pulley", pulley, _cont()), PartDesign("axle", axle, _cont())),
    )


def gear_shaft() -> AssemblyDesign:
    gear = _gear(18, 3.0, 12.0, 14.0, 0.0)
    shaft = union(cylinder(6.9, 52, (0, 0, -20)), box((4.8, 4.6, 12), (0, 7.0 + 0.3, 6)))
    return AssemblyDesign(
        "gear_shaft", "seen", "spur gear with a keyway and a keyed shaft", (PartDesign("gear", gear), PartDesign("shaft", shaft))
    )


def hinge() -> AssemblyDesign:
    leaf_a = union(box((44, 28, 4), (0, 16, 2)), cylinder(5, 14, (-22, 0, 5), "x"), cylinder(5, 14, (8, 0, 5), "x"))
    leaf_a = difference(leaf_a, cylinder(2, 50, (-25, 0, 5), "x"), *[cylinder(2.5, 10, (x, 20, -2)) for x in (-12, 12)])
    leaf_b = union(box((44, 28, 4), (0, -16, 2)), cylinder(5, 15.6, (-7.8, 0, 5), "x"))
    leaf_b = difference(leaf_b, cylinder(2, 50, (-25, 0, 5), "x"), *[cylinder(2.5, 10, (x, -20, -2)) for x in (-12, 12)])
    return AssemblyDesign(
        "hinge",
        "seen",
        "two hinge leaves with interleaved knuckles",
        (PartDesign("leaf_a", leaf_a), PartDesign("leaf_b", leaf_b)),
    )


def tabletop_leg() -> AssemblyDesign:
    top = difference(box((60, 60, 6), (0, 0, 53)), cylinder(5, 4.5, (18, 18, 49.5)))
    leg = _leg(50.0).translate([18, 18, 0])
    return AssemblyDesign(
        "tabletop_leg",
        "seen",
        "a square table top and one leg in its socket",
        (PartDesign("top", top), PartDesign("leg", leg, _cont((0, 0, 1), (18, 18, 0)))),
    )


def housing_bushing() -> AssemblyDesign:
    # 0.2 mm diametral clearance in the 20 mm bore (a sliding fit, as flange_shaft's) and a 0.5 mm
    # lead-in chamfer: a bushing pressed in line to line cannot be simulated with rigid bodies
    housing = _housing()
    body = union(cylinder(9.4, 0.5, (0, -15, 26), "y", r_top=9.9), cylinder(9.9, 29.5, (0, -14.5, 26), "y"))
    bushing = difference(union(body, cylinder(14, 3, (0, 15, 26), "y")), cylinder(6, 40, (0, -20, 26), "y"))
    return AssemblyDesign(
        "housing_bushing",
        "seen",
        "pillow-block housing and a flanged bushing",
        (PartDesign("housing", housing, _nfold(2)), PartDesign("bushing", bushing, _cont((0, 1, 0), (0, 0, 26)))),
    )


def nut_bolt() -> AssemblyDesign:
    nut = difference(hex_prism(19, 10, (0, 0, 10)), cylinder(6.2, 14, (0, 0, 8)), cylinder(8.5, 2, (0, 0, 19.4), r_top=10.5))
    bolt = union(hex_prism(18, 8, (0, 0, 30)), revolve([(0, -6), (5.4, -6), (6, -5.4), (6, 30.5), (0, 30.5)]))
    return AssemblyDesign(
        "nut_bolt",
        "seen",
        "hex nut and a hex bolt screwed through it",
        (PartDesign("nut", nut, _nfold(6)), PartDesign("bolt", bolt, _nfold(6))),
    )


def knob_stud() -> AssemblyDesign:
    knob = difference(union(prism(star_profile(5, 23, 16), 14), cylinder(9, 6, (0, 0, 14))), cylinder(4.1, 30, (0, 0, -5)))
    stud = union(hex_prism(13, 5, (0, 0, -20)), revolve([(0, -15.5), (4, -15.5), (4, 19.5), (3.5, 20), (0, 20)]))
    return AssemblyDesign(
        "knob_stud",
        "unseen",
        "five-lobed knob on a collared stud",
        (PartDesign("knob", knob, _nfold(5)), PartDesign("stud", stud, _nfold(6))),
    )


def rail_tnut() -> AssemblyDesign:
    rail = difference(chamfered_box((70, 30, 30), 1.0, (0, 0, 15)), box((72, 8, 6.01), (0, 0, 27)), box((72, 16, 6), (0, 0, 21)))
    tnut = union(box((20, 15.4, 5.6), (0, 0, 21)), box((20, 7.6, 5.6), (0, 0, 26.6)))
    tnut = difference(tnut, cylinder(2.5, 20, (0, 0, 10)))
    return AssemblyDesign(
        "rail_tnut",
        "unseen",
        "T-slot rail with a T-nut slid into its slot",
        (PartDesign("rail", rail, _nfold(2)), PartDesign("tnut", tnut, _nfold(2))),
    )


def table() -> AssemblyDesign:
    corners = [(-35, -20), (35, -20), (35, 20), (-35, 20)]
    top = difference(box((90, 60, 6), (0, 0, 53)), *[cylinder(4.8 + 0.2, 4.5, (x, y, 49.5)) for x, y in corners])
    legs = tuple(
        PartDesign(f"leg{i + 1}", _leg(50.0).translate([x, y, 0]), _cont((0, 0, 1), (x, y, 0)), mesh="leg")
        for i, (x, y) in enumerate(corners)
    )
    return AssemblyDesign(
        "table", "multi", "table top and four legs (Algorithm 1, five steps)", (PartDesign("top", top, _nfold(2)), *legs)
    )


def gearbox() -> AssemblyDesign:
    base = difference(box((110, 60, 8), (0, 0, 4)), *[cylinder(4, 12, (x, y, -2)) for x in (-45, 45) for y in (-20, 20)])
    housing = _housing(y_len=24.0, bore=16.0, centre_z=24.0, z0=8.0)
    # The shaft slides in along +y (its leading end chamfered 1 mm) until its collar meets the housing;
    # its drive end sticks out behind the collar, where a coupling (or the gripper) takes it.
    shaft = revolve([(0, -20), (7.4, -20), (7.9, -19.5), (7.9, 29), (6.9, 30), (0, 30)], (0, 0, 32), "y")
    shaft = union(shaft, cylinder(10, 4, (0, -24, 32), "y"), cylinder(6, 20, (0, -44, 32), "y"))
    # Module 2: the tips (radius 22) clear the base's top by 2 mm. The bore has 0.4 mm of play
    # (the table's legs'): at the shaft's 0.2 mm, the 10 mm gear, turned a degree in the hand,
    # wedged on the shaft's end in 5 of 20 trials at 0.3 mm / 0.5 deg (0 of those 5 at 0.4 mm).
    gear = _gear(20, 2.0, 10.0, 16.2, 0.0, keyway=False).rotate([-90, 0, 0]).translate([0, 18, 32])
    return AssemblyDesign(
        "gearbox",
        "multi",
        "base plate, bearing housing, shaft and gear (four different parts)",
        (
            PartDesign("base", base, _nfold(2)),
            PartDesign("housing", housing, _nfold(2)),
            PartDesign("shaft", shaft, _cont((0, 1, 0), (0, 0, 32))),
            PartDesign("gear", gear, _nfold(20, (0, 1, 0), (0, 0, 32))),
        ),
        # The housing is bolted down through its two holes, the shaft held in its bore by a
        # retaining ring; neither fastener is modelled (unheld, the shaft's push slid the housing
        # along the base, and the gear's dragged the shaft back out of its bore).
        fastened=("housing", "shaft"),
    )


DESIGNS: dict[str, Callable[[], AssemblyDesign]] = {
    f.__name__: f
    for f in (
        plate_peg,
        lbracket_bolt,
        flange_shaft,
        channel_block,
        pulley_axle,
        gear_shaft,
        hinge,
        tabletop_leg,
        housing_bushing,
        nut_bolt,
        knob_stud,
        rail_tnut,
        table,
        gearbox,
    )
}
