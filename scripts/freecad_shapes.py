"""The part pairs of tests/data/freecad_pairs, modelled with FreeCAD's Part workbench (mm, z up),
each in its assembled position (the design frame), for scripts/make_freecad_pairs.py.

None of them is one of the repo's own parts (sketch2pose/cad/designs.py, partgen.py): other
shapes, proportions and features (square flanges, slots, grooves, keyways, set-screw holes,
integral pins, milled pockets with corner radii). Fits have 0.1-0.3 mm of clearance, so the
seated poses touch nothing and FreeCAD's common volume is 0.

A pair is a base and one or two moved parts. Each moved part says how it goes in: `axis`, the
direction it leaves its seat by (design frame); `pivot`, a point on the axis it may spin about;
`spins`, the spins its seat allows (("uniform", lo, hi) in deg, or ("choice", angles)); `slide`,
an optional free slide (direction, lo, hi [mm]) of its seat; `symmetry`, its rotational symmetry
(design frame) for scoring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

App = Part = None  # FreeCAD modules, set by use()


def use(app, part) -> None:
    """Hand this module FreeCAD's App and Part modules (imported by the caller)."""
    global App, Part
    App, Part = app, part


@dataclass
class Moved:
    name: str
    shape: object
    axis: tuple[float, float, float]
    pivot: tuple[float, float, float]
    spins: tuple
    symmetry: dict
    slide: tuple | None = None


@dataclass
class PairSpec:
    name: str
    klass: str  # "round" or "prismatic"
    description: str
    base: str
    base_shape: object
    base_symmetry: dict
    moved: list[Moved]


# -- modelling helpers ---------------------------------------------------------------------------
def V(x, y, z):
    return App.Vector(float(x), float(y), float(z))


def box(x0, x1, y0, y1, z0, z1):
    return Part.makeBox(x1 - x0, y1 - y0, z1 - z0, V(x0, y0, z0))


def cyl(r, p0, p1):
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    return Part.makeCylinder(float(r), float(np.linalg.norm(d)), V(*p0), V(*d))


def revolve(profile, origin=(0, 0, 0), axis="z"):
    """A solid of revolution: profile [(radius, height), ...] or "r,h r,h ..." (closed implicitly) about
    `axis` ("x", "y" or "z") through `origin`."""
    if isinstance(profile, str):
        profile = [tuple(map(float, p.split(","))) for p in profile.split()]
    pts = [V(r, 0, h) for r, h in profile]
    solid = Part.Face(Part.makePolygon([*pts, pts[0]])).revolve(V(0, 0, 0), V(0, 0, 1), 360)
    solid = Part.Solid(solid) if solid.ShapeType != "Solid" else solid
    if axis == "x":
        solid.rotate(V(0, 0, 0), V(0, 1, 0), 90)
    elif axis == "y":
        solid.rotate(V(0, 0, 0), V(1, 0, 0), -90)
    solid.translate(V(*origin))
    return solid


def drill(r, p0, p1, c0=0.0, c1=0.0):
    """A hole cutter of radius r from p0 to p1 (1 mm past each), with 45 deg chamfers (countersinks) c0 at
    p0 and c1 at p1 [mm]: cut it from a part whose faces lie at p0 and p1."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    L = float(np.linalg.norm(p1 - p0))
    prof = [
        (0, -1),
        (r + c0 + 1, -1) if c0 else (r, -1),
        (r, c0),
        (r, L - c1),
        (r + c1 + 1, L + 1) if c1 else (r, L + 1),
        (0, L + 1),
    ]
    solid = Part.Face(Part.makePolygon([V(a, 0, h) for a, h in [*prof, prof[0]]])).revolve(V(0, 0, 0), V(0, 0, 1), 360)
    solid = Part.Solid(solid) if solid.ShapeType != "Solid" else solid
    solid.Placement = App.Placement(V(*p0), App.Rotation(V(0, 0, 1), V(*(p1 - p0))))
    return solid


def edges(shape, pred):
    return [e for e in shape.Edges if pred(e.BoundBox)]


def chamfer(shape, d, pred):
    es = edges(shape, pred)
    return shape.makeChamfer(float(d), es) if es else shape


def fillet(shape, r, pred):
    es = edges(shape, pred)
    return shape.makeFillet(float(r), es) if es else shape


def vertical(b, z0=None, z1=None):
    """An edge along z (optionally spanning z0..z1)."""
    ok = b.XLength < 1e-6 and b.YLength < 1e-6 and b.ZLength > 1e-6
    return ok and (z0 is None or abs(b.ZMin - z0) < 1e-6) and (z1 is None or abs(b.ZMax - z1) < 1e-6)


def at_z(z):
    return lambda b: abs(b.ZMin - z) < 1e-6 and abs(b.ZMax - z) < 1e-6


def slot(x0, x1, y, w, z0, z1, along="x"):
    """A stadium (obround) prism from x0 to x1 (centres of its round ends) at y, width w, z0..z1."""
    r = w / 2
    if along == "x":
        body = box(x0, x1, y - r, y + r, z0, z1)
        ends = [cyl(r, (x, y, z0), (x, y, z1)) for x in (x0, x1)]
    else:  # along y: x0, x1 are the ends' y, y is the x
        body = box(y - r, y + r, x0, x1, z0, z1)
        ends = [cyl(r, (y, x, z0), (y, x, z1)) for x in (x0, x1)]
    return body.fuse(ends).removeSplitter()


def rounded_box(x0, x1, y0, y1, z0, z1, r):
    return fillet(box(x0, x1, y0, y1, z0, z1), r, vertical)


def clean(shape):
    s = shape.removeSplitter()
    return Part.Solid(s.Solids[0]) if s.ShapeType != "Solid" and len(s.Solids) == 1 else s


def sym(kind="none", axis=(0, 0, 1), origin=(0, 0, 0), n=1):
    return {"kind": kind, "axis": list(map(float, axis)), "origin": list(map(float, origin)), "n": int(n)}


def bolt_circle(r, n, start_deg=45.0):
    a = np.radians(start_deg + 360.0 / n * np.arange(n))
    return list(zip(r * np.cos(a), r * np.sin(a)))


# -- the pairs -----------------------------------------------------------------------------------
def flange_housing_shaft() -> PairSpec:
    flange = rounded_box(-32, 32, -32, 32, 0, 10, 6)
    flange = chamfer(flange, 1.0, at_z(10))
    hub = cyl(19, (0, 0, 10), (0, 0, 30))
    housing = flange.fuse(hub).removeSplitter()
    housing = chamfer(housing, 1.5, lambda b: at_z(30)(b) and b.XLength > 37)
    holes = [cyl(3.5, (x, y, -1), (x, y, 11)) for x, y in [(-23, -23), (23, -23), (23, 23), (-23, 23)]]
    housing = housing.cut([drill(10.2, (0, 0, 0), (0, 0, 30), 0.0, 0.8), *holes])
    shaft = revolve("0,2 9,2 10,3 10,30.2 14,30.2 14,35.3 13.3,36 8,36 8,60 7.3,60 7.3,61.2 8,61.2 8,69 7,70 0,70")
    return PairSpec(
        "flange_housing_shaft",
        "round",
        "square-flanged bearing housing (four bolt holes, a hub with a bore) and a "
        "shouldered shaft with a circlip groove, dropped into the bore",
        "housing",
        clean(housing),
        sym("nfold", n=4),
        [Moved("shaft", shaft, (0, 0, 1), (0, 0, 0), ("uniform", 0, 360), sym("continuous"))],
    )


def block_bushing() -> PairSpec:
    block = box(-20, 20, -28, 28, 0, 44)
    block = chamfer(block, 2.0, lambda b: at_z(44)(b))
    block = block.cut([box(-21, 21, -10, 10, -1, 4), *[cyl(4, (0, y, -1), (0, y, 45)) for y in (-20, 20)]])
    block = block.cut(drill(15.2, (-20, 0, 26), (20, 0, 26), 1.0, 1.0))
    bushing = revolve(
        "10.8,-20 14.2,-20 15,-19.2 15,-15 14,-15 14,-13 15,-13 15,13 14,13 14,15 15,15 15,19.2 14.2,20 10.8,20 10,19.2 10,-19.2",
        origin=(0, 0, 26),
        axis="x",
    )
    return PairSpec(
        "block_bushing",
        "round",
        "housing block with a cross bore, two mounting holes and a relief channel, and a "
        "grooved sleeve bushing pushed into the bore along x",
        "block",
        clean(block),
        sym("nfold", n=2),
        [Moved("bushing", bushing, (1, 0, 0), (0, 0, 26), ("uniform", 0, 360), sym("continuous", (1, 0, 0), (0, 0, 26)))],
    )


def motor_pulley() -> PairSpec:
    body = rounded_box(-22, 22, -22, 22, 0, 36, 4)
    body = chamfer(body, 1.0, at_z(36))
    stub = body.fuse([cyl(11, (0, 0, 36), (0, 0, 39)), revolve([(0, 39), (7, 39), (7, 78.2), (6.2, 79), (0, 79)])])
    stub = stub.fuse(box(-2.5, 2.5, 5, 9.5, 50, 74)).removeSplitter()
    stub = stub.cut([cyl(2.2, (x, y, 30), (x, y, 37)) for x, y in bolt_circle(19, 4)])
    pulley = revolve("7.2,47 27.2,47 28,47.8 28,58.2 27.2,59 20,59 20,70.2 19.2,71 13,71 13,79 7.2,79")
    pulley = pulley.cut([box(-2.7, 2.7, 0, 9.8, 46, 80), cyl(2.5, (0, 8, 75), (0, 14, 75))])
    return PairSpec(
        "motor_pulley",
        "round",
        "motor body with a keyed output shaft and a two-step pulley with a keyway and a set-screw hole, slid down the shaft",
        "motor",
        clean(stub),
        sym(),
        [Moved("pulley", clean(pulley), (0, 0, 1), (0, 0, 0), ("choice", (0.0,)), sym())],
    )


def flanged_shaft_plate() -> PairSpec:
    plate = box(-50, 50, -35, 35, 0, 12)
    plate = chamfer(plate, 1.5, at_z(12))
    cuts = [drill(12.7, (0, 0, 0), (0, 0, 12), 0.0, 1.0), *[cyl(2.5, (x, y, -1), (x, y, 13)) for x, y in bolt_circle(26, 4)]]
    cuts += [slot(-12, 12, x, 8, -1, 13, along="y") for x in (-40, 40)]
    plate = plate.cut(cuts)
    shaft = revolve("0,3.1 11.7,3.1 12.5,3.9 12.5,12.1 31,12.1 32,13.1 32,20.1 9,20.1 9,69.1 8.2,69.9 0,69.9")
    shaft = shaft.cut([cyl(3, (x, y, 11), (x, y, 21)) for x, y in bolt_circle(26, 4)])
    return PairSpec(
        "flanged_shaft_plate",
        "round",
        "mounting plate with a centre bore, a bolt circle and two slots, and a stub "
        "shaft with an integral four-hole flange and a spigot into the bore",
        "plate",
        clean(plate),
        sym("nfold", n=2),
        [Moved("flanged_shaft", clean(shaft), (0, 0, 1), (0, 0, 0), ("choice", (0.0, 90.0, 180.0, 270.0)), sym("nfold", n=4))],
    )


def pillow_block_ring() -> PairSpec:
    foot = box(-45, 45, -17, 17, 0, 10)
    body = box(-25, 25, -17, 17, 0, 36).fuse(cyl(32, (0, -17, 36), (0, 17, 36)))
    boss = cyl(5, (0, 0, 60), (0, 0, 74))
    block = foot.fuse([body, boss]).removeSplitter()
    block = block.cut([drill(21.2, (0, -17, 36), (0, 17, 36), 1.0, 1.0), cyl(1.6, (0, 0, 55), (0, 0, 75))])
    block = block.cut([slot(-38, -30, 0, 9, -1, 11), slot(30, 38, 0, 9, -1, 11)])
    ring = revolve(
        "15.8,-10 20.2,-10 21,-9.2 21,9.2 20.2,10 15.8,10 15,9.2 15,3 16,2 16,-2 15,-3 15,-9.2",
        origin=(0, 0, 36),
        axis="y",
    )
    return PairSpec(
        "pillow_block_ring",
        "round",
        "pillow block (slotted foot, round housing, grease boss) and a chamfered bearing "
        "ring with a raceway groove pushed into its bore along y",
        "pillow_block",
        clean(block),
        sym(),
        [Moved("ring", ring, (0, 1, 0), (0, 0, 36), ("uniform", 0, 360), sym("continuous", (0, 1, 0), (0, 0, 36)))],
    )


def bracket_pins() -> PairSpec:
    block = box(-35, 35, -23, 23, 0, 22)
    block = chamfer(block, 1.5, at_z(22))
    pins = [revolve([(0, 21), (4, 21), (4, 31), (3.2, 32), (0, 32)], origin=(x, 0, 0)) for x in (-22, 22)]
    block = block.fuse(pins).removeSplitter().cut(cyl(3, (0, -14, 10), (0, -14, 23)))
    leg = box(-30, 30, -17, 23, 22.1, 28.1).fuse(box(-30, 30, 17, 23, 22.1, 62)).removeSplitter()
    leg = fillet(leg, 4.0, lambda b: b.XLength > 50 and abs(b.YMin - 17) < 1e-6 and abs(b.ZMin - 28.1) < 1e-6)
    leg = fillet(leg, 8.0, lambda b: b.XLength > 50 and abs(b.YMin - 23) < 1e-6 and abs(b.ZMin - 22.1) < 1e-6)
    leg = leg.cut([cyl(4.3, (x, 0, 21), (x, 0, 29)) for x in (-22, 22)])
    cut = box(-10, 10, 16, 24, 44, 52).fuse([cyl(4, (x, 16, 48), (x, 24, 48)) for x in (-10, 10)]).removeSplitter()
    leg = chamfer(leg.cut(cut), 1.0, lambda b: abs(b.ZMax - 62) < 1e-6 and b.ZLength < 1e-6 and b.XLength > 50)
    return PairSpec(
        "bracket_pins",
        "prismatic",
        "block with two dowel pins and a tapped hole, and an L-bracket (filleted bend, "
        "slotted upright) whose two holes go onto the pins",
        "block",
        clean(block),
        sym("nfold", n=2),
        [Moved("bracket", clean(leg), (0, 0, 1), (0, 0, 0), ("choice", (0.0, 180.0)), sym())],
    )


def rail_saddle() -> PairSpec:
    rail = box(-70, 70, -12, 12, 0, 18)
    rail = chamfer(rail, 1.0, lambda b: at_z(18)(b) and b.XLength > 100)
    rail = rail.cut([box(-71, 71, -13, -10.5, 10, 13), box(-71, 71, 10.5, 13, 10, 13)])
    holes = [cyl(3.25, (x, 0, -1), (x, 0, 19)) for x in (-55, -20, 20, 55)]
    cbores = [cyl(5.5, (x, 0, 13), (x, 0, 19)) for x in (-55, -20, 20, 55)]
    rail = rail.cut(holes + cbores)
    saddle = box(-22, 22, -22, 22, 4.1, 30.1).cut(box(-23, 23, -12.3, 12.3, 3, 18.1))
    saddle = chamfer(saddle, 1.0, at_z(30.1))
    saddle = saddle.cut([cyl(2.5, (x, y, 22.1), (x, y, 31)) for x in (-14, 14) for y in (-15.5, 15.5)])
    return PairSpec(
        "rail_saddle",
        "prismatic",
        "guide rail (side grooves, counterbored holes) and a saddle carriage with a "
        "channel underneath and four tapped holes, set down onto the rail",
        "rail",
        clean(rail),
        sym("nfold", n=2),
        [
            Moved(
                "saddle",
                clean(saddle),
                (0, 0, 1),
                (0, 0, 0),
                ("choice", (0.0, 180.0)),
                sym("nfold", n=2),
                slide=((1, 0, 0), -30.0, 30.0),
            )
        ],
    )


def _leaf(z0, z1, bore):
    leaf = box(4, 44, -2.5, 2.5, z0, z1).fuse(cyl(6, (0, 0, z0), (0, 0, z1))).removeSplitter()
    leaf = fillet(leaf, 5.0, lambda b: b.XLength < 1e-6 and b.ZLength < 1e-6 and abs(b.XMin - 44) < 1e-6)
    zs = (z0 + 0.27 * (z1 - z0), z0 + 0.73 * (z1 - z0))
    leaf = leaf.cut([drill(2.6, (32, -2.5, z), (32, 2.5, z), 0.0, 1.2) for z in zs])
    return leaf.cut(cyl(bore, (0, 0, z0 - 1), (0, 0, z1 + 1))) if bore else leaf


def hinge_leaf_pin() -> PairSpec:
    base = _leaf(0, 30, 0).fuse(revolve([(0, 29), (3, 29), (3, 57.2), (2.2, 58), (0, 58)])).removeSplitter()
    leaf = _leaf(30.2, 58.2, 3.25)
    return PairSpec(
        "hinge_leaf_pin",
        "prismatic",
        "lift-off hinge: a fixed leaf with a knuckle and an integral pin, and a "
        "countersunk leaf whose knuckle drops onto the pin (hinge angle free)",
        "fixed_leaf",
        clean(base),
        sym(),
        [Moved("leaf", clean(leaf), (0, 0, 1), (0, 0, 0), ("uniform", -160, 160), sym())],
    )


def pocket_block() -> PairSpec:
    plate = box(-45, 45, -32, 32, 0, 18)
    plate = chamfer(plate, 1.0, at_z(18))
    pocket = rounded_box(-20.2, 20.2, -13.2, 13.2, 8, 19, 4.0)
    plate = plate.cut([pocket, *[cyl(3.3, (x, y, -1), (x, y, 19)) for x in (-37, 37) for y in (-24, 24)]])
    block = rounded_box(-20, 20, -13, 13, 8.1, 30.1, 3.8)
    block = chamfer(block, 1.5, at_z(30.1))
    block = block.cut([cyl(4, (0, 0, 20), (0, 0, 31)), cyl(3, (0, -14, 25), (0, 14, 25))])
    return PairSpec(
        "pocket_block",
        "prismatic",
        "plate with a milled rectangular pocket (corner radii) and four holes, and a "
        "locating block (chamfered top, tapped hole, cross hole) set into the pocket",
        "plate",
        clean(plate),
        sym("nfold", n=2),
        [Moved("block", clean(block), (0, 0, 1), (0, 0, 0), ("choice", (0.0, 180.0)), sym("nfold", n=2))],
    )


def base_shaft_collar() -> PairSpec:
    base = rounded_box(-32, 32, -32, 32, 0, 12, 5)
    base = base.fuse(cyl(16, (0, 0, 12), (0, 0, 28))).removeSplitter()
    base = chamfer(base, 1.5, lambda b: at_z(28)(b) and b.XLength > 31)
    base = base.cut([cyl(8.2, (0, 0, 8), (0, 0, 20)), drill(8.2, (0, 0, 20), (0, 0, 28), 0.0, 0.8)])
    base = base.cut([cyl(3.3, (x, y, -1), (x, y, 13)) for x, y in bolt_circle(34, 4)])
    shaft = revolve([(0, 8.1), (7, 8.1), (8, 9.1), (8, 80), (7.2, 80), (7.2, 81.2), (8, 81.2), (8, 87), (7, 88), (0, 88)])
    collar = revolve([(8.2, 28.2), (16.2, 28.2), (17, 29), (17, 39.4), (16.2, 40.2), (8.2, 40.2)])
    collar = clean(collar.cut(cyl(2.5, (8, 0, 34.2), (18, 0, 34.2))))
    return PairSpec(
        "base_shaft_collar",
        "round",
        "three parts: a square base with a boss and a blind bore, a shaft into the bore, "
        "and a set-screw shaft collar slid down the shaft onto the boss",
        "base",
        clean(base),
        sym("nfold", n=4),
        [
            Moved("shaft", shaft, (0, 0, 1), (0, 0, 0), ("uniform", 0, 360), sym("continuous")),
            Moved("collar", collar, (0, 0, 1), (0, 0, 0), ("uniform", 0, 360), sym()),
        ],
    )


PAIRS = {
    f.__name__: f
    for f in (
        flange_housing_shaft,
        block_bushing,
        motor_pulley,
        flanged_shaft_plate,
        pillow_block_ring,
        bracket_pins,
        rail_saddle,
        hinge_leaf_pin,
        pocket_block,
        base_shaft_collar,
    )
}
