"""The hard assemblies (issue 23): 8-9 parts each, NIST task-board meshes plus procedural parts.

Each design is modelled in mm, z up, in its assembled position. A part is a canonical mesh
(a NIST mesh in its vendor frame, converted to mm; or a procedural solid about its own axes)
and the rigid transform `place` that puts it in the assembly; parts sharing a mesh (three bolts)
share one canonical mesh. `scripts/make_hard_assets.py` writes each mesh in a seeded random
frame (so no part sits at a quarter turn of its file's axes) and the assembly file under
assets/hard/<name>/, with `insertion.yaml`: per part, the direction that takes it off its seat
and the range of distances [mm] an exploded view may draw it off there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from sketch2pose.cad.shapes import box, chamfered_box, cylinder, difference, lead_in, revolve, to_trimesh, union

HARD_DIR = Path(__file__).resolve().parents[2] / "assets" / "hard"
NIST_DIR = HARD_DIR / "nist"
POCKET_LEAD_IN = 0.8  # [mm] the peg board's pocket chamfer


def pose(t: tuple[float, float, float] = (0, 0, 0), rotvec_deg: tuple[float, float, float] = (0, 0, 0)) -> np.ndarray:
    """A 4x4 pose: rotation by `rotvec_deg` (axis * angle [deg]), then translation `t` [mm]."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.radians(rotvec_deg)).as_matrix()
    T[:3, 3] = t
    return T


def about(point: tuple[float, float, float], T: np.ndarray) -> np.ndarray:
    """`T` applied about `point` instead of the origin [mm]."""
    return pose(point) @ T @ pose(tuple(-np.asarray(point, float)))


def sym(kind: str = "none", n: int = 1, axis=(0, 0, 1), origin=(0, 0, 0)) -> dict:
    """A symmetry mapping (in the canonical mesh frame [mm])."""
    if kind == "none":
        return {"kind": "none"}
    out = {"kind": kind, "axis": [float(a) for a in axis], "origin": [float(o) for o in origin]}
    if kind == "nfold":
        out["n"] = int(n)
    return out


@dataclass(frozen=True)
class HardPart:
    """One part of a hard design.

    Attributes:
        name: part name.
        mesh: key of its canonical mesh in HardDesign.meshes.
        place: 4x4 design pose of the canonical mesh [mm].
        symmetry: its symmetry in the canonical mesh frame.
        out: unit direction (design frame) that takes the part off its seat.
        hover: (min, max) distance [mm] an exploded view may draw it off its seat; (0, 0): never.
    """

    name: str
    mesh: str
    place: np.ndarray
    symmetry: dict = field(default_factory=lambda: {"kind": "none"})
    out: tuple[float, float, float] = (0.0, 0.0, 1.0)
    hover: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class HardDesign:
    """A hard assembly: canonical meshes [mm] and parts in step order (the first is the base)."""

    name: str
    description: str
    meshes: dict[str, trimesh.Trimesh]
    parts: tuple[HardPart, ...]
    nist: tuple[str, ...] = ()  # NIST files it uses (relative to NIST_DIR)


def nist_mesh(rel: str, root: Path = NIST_DIR) -> trimesh.Trimesh:
    """A NIST Factory mesh (OBJ, metres) in its vendor frame, in mm, duplicate vertices merged."""
    m = trimesh.load(str(root / rel), force="mesh", process=False)
    m = trimesh.Trimesh(np.asarray(m.vertices, float) * 1000.0, np.asarray(m.faces), process=True)
    m.merge_vertices(digits_vertex=4)  # 0.1 um: the OBJ's per-face copies become one vertex
    return m


def spins(rng: np.random.Generator, k: int, period: float = 90.0, margin: float = 12.0) -> list[float]:
    """`k` seeded angles [deg], each at least `margin` from a multiple of `period` (not a quarter turn)."""
    return [float(rng.uniform(margin, period - margin) + period * rng.integers(0, 4)) for _ in range(k)]


# -- peg board: NIST pegs in NIST hole blocks in pockets of a thick board ------------------------
def peg_board(rng: np.random.Generator) -> HardDesign:
    """A 36 mm board with four pockets at seeded angles, their mouths chamfered 0.8 mm at 45 deg
    (the lead-in a machined fixture has: a 25.0 mm square foot in a 25.3 mm pocket must
    otherwise come in turned less than 0.7 deg); a NIST hole block in each; a NIST peg through
    each block into a blind bore of the board (37 of its 50 mm hidden)."""
    kinds = [
        ("round_hole_8mm", "round_peg_8mm_loose", sym("nfold", 4), sym("continuous"), (4.5, 0)),
        ("round_hole_12mm", "round_peg_12mm_loose", sym("nfold", 4), sym("continuous"), (6.5, 0)),
        ("round_hole_16mm", "round_peg_16mm_loose", sym("nfold", 4), sym("continuous"), (8.5, 0)),
        ("rectangular_hole_12mm", "rectangular_peg_12mm_loose", sym("nfold", 2), sym("nfold", 2), (6.5, 4.5)),
    ]
    centres = [(-27.0, -27.0), (27.0, -27.0), (-27.0, 27.0), (27.0, 27.0)]
    angles = spins(rng, 4)
    board = chamfered_box((110, 110, 36), 1.0, (0, 0, 18))
    cuts = [cylinder(3.2, 40, (-48, 48, -2)), cylinder(3.2, 40, (48, -48, -2)), box((20, 12, 10), (0, -55, 31))]
    meshes, holes, pegs = {}, [], []
    for (hole, peg, hole_sym, peg_sym, bore), (x, y), a in zip(kinds, centres, angles):
        place = pose((x, y, 30.0), (0, 0, a))
        pocket = union(box((25.3, 25.3, 6.5), (0, 0, 3.25 + 30.0)), lead_in((25.3, 25.3), POCKET_LEAD_IN, 36.0))
        slot = cylinder(bore[0], 40, (0, 0, 2.0)) if bore[1] == 0 else box((2 * bore[0], 2 * bore[1], 40), (0, 0, 22.0))
        cuts += [pocket.rotate([0, 0, a]).translate([x, y, 0]), slot.rotate([0, 0, a]).translate([x, y, 0])]
        meshes[hole] = nist_mesh(f"insertion/{hole}.obj")
        meshes[peg] = nist_mesh(f"insertion/{peg}.obj")
        size = hole.split("_")[-1]
        holes.append(HardPart(f"{hole.split('_')[0]}_hole_{size}", hole, place, hole_sym, hover=(4.0, 12.0)))
        pegs.append(HardPart(f"{peg.split('_')[0]}_peg_{size}", peg, pose((x, y, 2.0), (0, 0, a)), peg_sym, hover=(6.0, 20.0)))
    meshes["board"] = to_trimesh(difference(board, *cuts))
    parts = (HardPart("board", "board", np.eye(4)), *holes, *pegs)
    nist = tuple(f"insertion/{k}.obj" for kind in kinds for k in kind[:2])
    return HardDesign("peg_board", "thick board, four NIST hole blocks in angled pockets, four NIST pegs", meshes, parts, nist)


# -- bolted channel: NIST M12 bolts through a plate and a channel, nuts inside it ---------------
def bolted_channel(rng: np.random.Generator) -> HardDesign:
    """An inverted U-channel, a clamp plate on it, three NIST M12 bolts through both (heads up)
    and three NIST M12 nuts under the channel's top, inside it (hidden by the top and walls)."""
    at = [(-35.0, -10.0), (0.0, 10.0), (35.0, -10.0)]
    channel = union(box((110, 60, 6), (0, 0, 37)), box((110, 5, 34), (0, 27.5, 17)), box((110, 5, 34), (0, -27.5, 17)))
    channel = difference(channel, *[cylinder(6.6, 10, (x, y, 30)) for x, y in at], cylinder(6, 12, (-30, 24, 14), "y"))
    plate = union(chamfered_box((90, 50, 4.5), 0.8, (0, 0, 42.25)), box((20, 10, 4.5), (-20, 28, 42.25)))
    plate = difference(plate, *[cylinder(6.6, 10, (x, y, 38)) for x, y in at], cylinder(3, 10, (-20, 29, 38)))
    meshes = {"channel": to_trimesh(channel), "plate": to_trimesh(plate)}
    meshes["bolt_m12"] = nist_mesh("nut_bolt/bolt_m12_loose.obj")
    meshes["nut_m12"] = nist_mesh("nut_bolt/nut_m12_loose.obj")
    hexagon = sym("nfold", 6)
    bolts, nuts = [], []
    # Spins 20 deg apart (+-3): no two bolts (one mesh, 6-fold) at a quarter turn of each other.
    turns = float(rng.uniform(0.0, 60.0)) + 20.0 * np.arange(3) + rng.uniform(-3.0, 3.0, 3)
    for i, ((x, y), s) in enumerate(zip(at, turns)):
        # Vendor bolt: head z 0..12 mm, shank 12..32, the nut on it at 12..22. Flipped, head on the
        # plate (z 44.5); the nut 10.5 mm (6 thread pitches) further along, under the channel's top.
        T = pose((x, y, 56.5), (0, 0, s)) @ pose((0, 0, 0), (180, 0, 0))
        bolts.append(HardPart(f"bolt{i + 1}", "bolt_m12", T, hexagon, hover=(5.0, 15.0)))
        nuts.append(HardPart(f"nut{i + 1}", "nut_m12", pose((0, 0, -10.5)) @ T, hexagon, (0, 0, -1), (3.0, 10.0)))
    parts = (HardPart("channel", "channel", np.eye(4)), HardPart("plate", "plate", np.eye(4)), *bolts, *nuts)
    nist = ("nut_bolt/bolt_m12_loose.obj", "nut_bolt/nut_m12_loose.obj")
    return HardDesign("bolted_channel", "U-channel, clamp plate, three NIST M12 bolts and nuts inside", meshes, parts, nist)


# -- gear housing: the NIST gear base and gear inside a box, a shaft across it -------------------
def gear_housing(rng: np.random.Generator) -> HardDesign:
    """An open box holding the NIST gear base and small gear, a cover with a lip, two flanged
    bearings in the side walls, a shaft through them above the gear, a pulley and a collar."""
    sx, sz = -5.0, 40.0  # the shaft's axis (along y) [mm]
    housing = difference(box((136, 76, 55), (0, 0, 27.5)), box((126, 66, 60), (0, 0, 35)))
    housing = union(housing, box((10, 90, 5), (-73, 0, 2.5)))
    housing = difference(housing, *[cylinder(11.1, 8, (sx, y, sz), "y") for y in (-40, 32)], cylinder(3, 20, (-73, 36, -5)))
    cover = union(box((136, 76, 6), (0, 0, 58)), box((125.4, 65.4, 3), (0, 0, 53.5)))
    cover = difference(cover, cylinder(15, 10, (35, 0, 50)), *[cylinder(2.5, 10, (x, 32, 52)) for x in (-60, 60)])
    bearing = revolve([(5.1, 0), (11, 0), (11, 4.6), (14, 4.6), (14, 7), (5.6, 7), (5.1, 6.5)])  # flanged, axis z
    shaft = revolve([(0, 0), (4.5, 0), (5, 0.5), (5, 117.5), (4.5, 118), (0, 118)])
    pulley = revolve([(5.1, 0), (12, 0), (12, 2), (20, 2), (20, 4), (15, 8), (20, 12), (20, 14), (12, 14), (12, 16), (5.1, 16)])
    pulley = difference(pulley, *[cylinder(2.5, 20, (8.5 * np.cos(a), 8.5 * np.sin(a), -2)) for a in np.radians([0, 120, 240])])
    collar = difference(revolve([(5.1, 0), (10, 0), (10, 8), (5.1, 8)]), cylinder(1.6, 12, (0, 0, 4), "x"))
    meshes = {k: to_trimesh(v) for k, v in {"housing": housing, "cover": cover, "bearing": bearing, "shaft": shaft}.items()}
    meshes.update({"pulley": to_trimesh(pulley), "collar": to_trimesh(collar)})
    meshes["gear_base"] = nist_mesh("gears/gear_base_loose.obj")
    meshes["gear_small"] = nist_mesh("gears/gear_small.obj")
    base = pose((0, 0, 5))
    gear = base @ about((50.5, 0, 0), pose((0, 0, 0), (0, 0, spins(rng, 1, 360.0 / 20, 2.0)[0])))
    along_y = pose((0, 0, 0), (-90, 0, 0))  # canonical +z -> design +y
    s = spins(rng, 3, 120.0, 15.0)
    parts = (
        HardPart("housing", "housing", np.eye(4)),
        HardPart("gear_base", "gear_base", base),
        HardPart("gear", "gear_small", gear, hover=(4.0, 15.0)),
        HardPart("cover", "cover", np.eye(4), hover=(8.0, 20.0)),
        HardPart("bearing_a", "bearing", pose((sx, -33.4, sz), (90, 0, 0)), sym("continuous"), (0, -1, 0), (2.0, 5.0)),
        HardPart("bearing_b", "bearing", pose((sx, 33.4, sz)) @ along_y, sym("continuous"), (0, 1, 0), (2.0, 5.0)),
        HardPart("shaft", "shaft", pose((sx, -64, sz)) @ along_y, sym("continuous"), (0, 1, 0), (8.0, 20.0)),
        HardPart(
            "pulley",
            "pulley",
            pose((sx, -62, sz)) @ along_y @ pose((0, 0, 0), (0, 0, s[0])),
            sym("nfold", 3),
            (0, -1, 0),
            (5.0, 15.0),
        ),
        HardPart(
            "collar", "collar", pose((sx, 46, sz)) @ along_y @ pose((0, 0, 0), (0, 0, s[1])), out=(0, 1, 0), hover=(4.0, 12.0)
        ),
    )
    nist = ("gears/gear_base_loose.obj", "gears/gear_small.obj")
    return HardDesign("gear_housing", "open box with the NIST gear base and gear, cover, bearings, shaft, pulley, collar",
                      meshes, parts, nist)  # fmt: skip


HARD_DESIGNS: dict[str, Callable[[np.random.Generator], HardDesign]] = {
    f.__name__: f for f in (peg_board, bolted_channel, gear_housing)
}


def quarter_turns() -> np.ndarray:
    """The 24 rotations (24, 3, 3) that map the coordinate axes onto themselves."""
    import itertools

    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            M = np.zeros((3, 3))
            M[range(3), perm] = signs
            if np.linalg.det(M) > 0:
                out.append(M)
    return np.array(out)


def quarter_turn_distance_deg(R: np.ndarray, frames: list[np.ndarray], symmetry_rotations: np.ndarray) -> float:
    """Least angle [deg] between the orientation R (3x3, up to the part's symmetry rotations
    (K, 3, 3), in its own frame) and any quarter turn of any frame in `frames` (3x3 each)."""
    A = R[None] @ symmetry_rotations  # (K, 3, 3): the equivalent orientations
    B = (np.asarray(frames)[:, None] @ quarter_turns()[None]).reshape(-1, 3, 3)
    cos = (np.einsum("kij,mij->km", A, B) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(cos.max(), -1.0, 1.0))))


def penetration_mm(a: trimesh.Trimesh, b: trimesh.Trimesh, samples: int = 1500, seed: int = 0) -> float:
    """How deep [mm] points of a's surface lie inside b (b watertight; else 0: not measurable)."""
    if not b.is_watertight or not (a.bounds[0] < b.bounds[1]).all() or not (b.bounds[0] < a.bounds[1]).all():
        return 0.0
    pts = a.sample(samples, seed=seed) if hasattr(a, "sample") else a.vertices
    inside = np.asarray(trimesh.proximity.signed_distance(b, pts))
    return float(max(inside.max(), 0.0))
