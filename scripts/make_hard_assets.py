"""Write the hard assemblies (sketch2pose.cad.hard) under assets/hard/<name>/: meshes (binary
STL, mm), assembly.yaml and insertion.yaml. Run: python scripts/make_hard_assets.py [--only NAME ...]

Every mesh is written in a seeded random frame: its file coordinates are its canonical ones
(a NIST mesh's vendor frame scaled from m to mm, or a procedural solid's own axes) turned by a
random rotation about their bounding-box centre, which goes to the file origin. The assembled
pose of a part then carries the inverse turn, so no part sits at a quarter turn of its file's
axes, of the world's, or of another part's. The NIST originals (OBJ, metres) are read from
assets/hard/nist/ (unchanged copies; see the README there).

Checks printed per assembly: watertightness of each mesh, the least angle of each part to a
quarter turn of any frame, and the deepest interpenetration of two parts (seated, and each
hovering part at its largest hover distance) where one of them is watertight.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh
import yaml
from scipy.spatial.transform import Rotation

from sketch2pose.cad.hard import HARD_DESIGNS, HARD_DIR, HardDesign, penetration_mm, quarter_turn_distance_deg
from sketch2pose.geometry.symmetry import Symmetry

SEED = 23
DRAWS = 100  # random frame sets tried per design


def turn_distances(poses: dict[str, np.ndarray], symmetries: dict[str, dict]) -> dict[str, float]:
    """Per part but the first: its least angle [deg] to a quarter turn of any other part's frame (the
    world's is the benchmark's to turn). A part round about an axis (or n-fold) counts every turn
    about it as the same orientation, so it rarely lies more than a few degrees from every one."""
    out = {}
    for name in list(poses)[1:]:
        S = Symmetry.from_dict(symmetries[name]).transforms(90)[:, :3, :3]
        others = [T[:3, :3] for n, T in poses.items() if n != name]
        out[name] = quarter_turn_distance_deg(poses[name][:3, :3], others, S)
    return out


def min_quarter_turn_deg(design: HardDesign, frames: dict[str, np.ndarray]) -> float:
    """The least of `turn_distances` when each canonical mesh is written in its frame in `frames`."""
    poses = {p.name: p.place @ frames[p.mesh] for p in design.parts}
    syms = {p.name: file_symmetry(p.symmetry, frames[p.mesh]) for p in design.parts}
    return min(turn_distances(poses, syms).values())


def frame(rng: np.random.Generator, mesh: trimesh.Trimesh) -> np.ndarray:
    """T_canonical_file (4x4): a random rotation and the canonical mesh's bounding-box centre [mm]."""
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
    T[:3, 3] = mesh.bounds.mean(axis=0)
    return T


def file_symmetry(spec: dict, T: np.ndarray) -> dict:
    """A canonical-frame symmetry written in the file frame (T = T_canonical_file)."""
    if spec["kind"] == "none":
        return {"kind": "none"}
    R, c = T[:3, :3], T[:3, 3]
    out = dict(spec)
    out["axis"] = np.round(R.T @ np.asarray(spec["axis"], float), 12).tolist()
    out["origin"] = np.round(R.T @ (np.asarray(spec["origin"], float) - c), 9).tolist()
    return out


def build(design: HardDesign, rng: np.random.Generator) -> tuple[dict[str, trimesh.Trimesh], list[dict], dict]:
    """File meshes, the assembly's part entries and the insertion mapping of `design`."""
    # Of DRAWS draws of the frames, the one whose parts lie farthest from a quarter turn of another part's frame.
    draws = [{key: frame(rng, mesh) for key, mesh in design.meshes.items()} for _ in range(DRAWS)]
    frames = max(draws, key=lambda f: min_quarter_turn_deg(design, f))
    files = {}
    for key, mesh in design.meshes.items():
        T = frames[key]
        local = mesh.copy()
        local.apply_transform(np.linalg.inv(T))
        files[key] = local
    parts, insertion = [], {}
    for p in design.parts:
        T = p.place @ frames[p.mesh]
        T[np.abs(T) < 1e-12] = 0.0
        entry = {"name": p.name, "mesh": f"{p.mesh}.stl", "symmetry": file_symmetry(p.symmetry, frames[p.mesh])}
        entry["pose"] = [[round(float(x), 12) for x in row] for row in T]
        parts.append(entry)
        insertion[p.name] = {"out": [float(x) for x in p.out], "hover_mm": [float(x) for x in p.hover]}
    return files, parts, insertion


def check(design: HardDesign, files: dict[str, trimesh.Trimesh], parts: list[dict], insertion: dict) -> None:
    """Print watertightness, quarter-turn distances and interpenetration (see the module docstring)."""
    for key, m in files.items():
        print(f"  mesh {key}: {len(m.faces)} triangles, watertight {m.is_watertight}")
    poses = {e["name"]: np.array(e["pose"]) for e in parts}
    mesh_of = {e["name"]: files[e["mesh"][:-4]] for e in parts}
    for name, d in turn_distances(poses, {e["name"]: e["symmetry"] for e in parts}).items():
        print(f"  {name}: {d:5.1f} deg from a quarter turn of any other part's frame")
    world = {n: mesh_of[n].copy().apply_transform(T) for n, T in poses.items()}
    names = list(world)

    def overlap(w: dict, a: str, b: str) -> float:
        return max(penetration_mm(w[a], w[b]), penetration_mm(w[b], w[a]))

    seated = {(a, b): overlap(world, a, b) for i, a in enumerate(names) for b in names[i + 1 :]}
    (a, b), worst = max(seated.items(), key=lambda kv: kv[1])
    print(f"  seated: deepest overlap {worst:.2f} mm ({a}, {b})")
    for n in names:
        lo_hi = insertion[n]["hover_mm"]
        if lo_hi[1] <= 0:
            continue
        w = dict(world)
        w[n] = w[n].copy().apply_translation(np.array(insertion[n]["out"]) * lo_hi[1])
        worst, other = max((overlap(w, n, m), m) for m in names if m != n)
        print(f"  {n} {lo_hi[1]:.0f} mm off its seat: deepest overlap {worst:.2f} mm ({other})")


def write(name: str, seed: int, out_root: Path, checks: bool = True) -> Path:
    """Write assets/hard/<name>/ (meshes, assembly.yaml, insertion.yaml); returns the folder."""
    rng = np.random.default_rng([seed, list(HARD_DESIGNS).index(name)])
    design = HARD_DESIGNS[name](rng)
    files, parts, insertion = build(design, rng)
    folder = out_root / name
    folder.mkdir(parents=True, exist_ok=True)
    for key, mesh in files.items():
        mesh.export(folder / f"{key}.stl")
    doc = {
        "name": name,
        "split": "multi",
        "description": design.description,
        "units": "mm",
        "generator": f"scripts/make_hard_assets.py --seed {seed} (sketch2pose.cad.hard)",
        "parts": parts,
    }
    (folder / "assembly.yaml").write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    note = "# Per part: `out`, the unit direction (assembled frame) that takes it off its seat; `hover_mm`, the\n"
    note += "# range of distances [mm] an exploded view may draw it off there ([0, 0]: always seated).\n"
    (folder / "insertion.yaml").write_text(note + yaml.safe_dump({"parts": insertion}, sort_keys=False, default_flow_style=None))
    if checks:
        check(design, files, parts, insertion)
    return folder


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", nargs="*", help="designs to write (default: all)")
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--out", type=Path, default=HARD_DIR)
    ap.add_argument("--no-checks", action="store_true")
    args = ap.parse_args()
    for name in args.only or list(HARD_DESIGNS):
        print("wrote", write(name, args.seed, args.out, not args.no_checks))


if __name__ == "__main__":
    main()
