"""Write the bundled assemblies (sketch2pose.cad.designs) as meshes + assembly files under
assets/parts/. Run: python scripts/make_assets.py [--only NAME ...]"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from sketch2pose.cad.designs import DESIGNS
from sketch2pose.cad.library import PARTS_DIR
from sketch2pose.cad.shapes import to_trimesh


def write_design(name: str, out_root: Path) -> Path:
    design = DESIGNS[name]()
    folder = out_root / name
    folder.mkdir(parents=True, exist_ok=True)
    parts, written = [], {}
    for pd in design.parts:
        mesh = to_trimesh(pd.solid)
        centre = mesh.bounds.mean(axis=0)
        stem = pd.mesh or pd.name
        local = mesh.copy()
        local.apply_translation(-centre)
        if stem not in written:
            local.export(folder / f"{stem}.stl")
            written[stem] = local
        elif not np.allclose(np.sort(written[stem].vertices, 0), np.sort(local.vertices, 0), atol=1e-6):
            raise ValueError(f"{name}: parts sharing mesh '{stem}' differ in shape")
        pose = np.eye(4)
        pose[:3, 3] = np.round(centre, 9)
        sym = dict(pd.symmetry)
        if sym["kind"] != "none":
            sym["origin"] = np.round(np.asarray(sym["origin"], float) - centre, 9).tolist()
            sym["axis"] = [float(a) for a in sym["axis"]]
        parts.append({"name": pd.name, "mesh": f"{stem}.stl", "symmetry": sym, "pose": pose.tolist()})
    doc = {
        "name": name,
        "split": design.split,
        "description": design.description,
        "units": "mm",
        "generator": "scripts/make_assets.py (sketch2pose.cad.designs)",
        "parts": parts,
    }
    if design.fastened:
        doc["fastened"] = list(design.fastened)
    (folder / "assembly.yaml").write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    return folder


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--only", nargs="*", help="designs to write (default: all)")
    ap.add_argument("--out", type=Path, default=PARTS_DIR)
    args = ap.parse_args()
    for name in args.only or list(DESIGNS):
        print("wrote", write_design(name, args.out))


if __name__ == "__main__":
    main()
