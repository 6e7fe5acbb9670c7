"""The bundled assemblies (assets/parts/<name>/assembly.yaml) and reading assembly files."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import yaml

from sketch2pose import schema
from sketch2pose.cad.parts import Part, cad_options, check_units, load_part
from sketch2pose.errors import ProblemError, choices_message
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import as_pose
from sketch2pose.geometry.symmetry import Symmetry

ASSETS_DIR = Path(__file__).resolve().parents[2] / "assets"
PARTS_DIR = ASSETS_DIR / "parts"
SPLITS = ("seen", "unseen", "multi")


@dataclass(frozen=True, eq=False)
class Assembly:
    """Parts, their assembled poses and the order in which a manual adds them.

    Attributes:
        name: assembly name.
        split: "seen" (training), "unseen" (held out) or "multi" (multi-part, Algorithm 1).
        units: unit of every mesh and pose ("mm" or "m").
        parts: the parts, in step order (parts[0] is the base).
        assembled: name -> T_world_part at the assembled position [units].
        root: folder of the assembly file.
        fastened: parts fixed to the base once seated by fasteners the model leaves out (the
            gearbox's housing is bolted down); the arm (robot_sim) welds them there.
    """

    name: str
    split: str
    description: str
    units: str
    parts: tuple[Part, ...]
    assembled: dict[str, np.ndarray]
    root: Path | None = None
    fastened: tuple[str, ...] = ()

    @property
    def steps(self) -> list[str]:
        """Part names in the order a manual adds them."""
        return [p.name for p in self.parts]

    def part(self, name: str) -> Part:
        for p in self.parts:
            if p.name == name:
                return p
        raise ProblemError(choices_message("part", name, self.steps))

    @cached_property
    def size(self) -> float:
        """Largest part bounding-box diagonal [units]."""
        return max(p.size for p in self.parts)

    def assembled_points(self) -> np.ndarray:
        """Every vertex at the assembled poses [units]."""
        return np.concatenate(
            [p.mesh.vertices @ self.assembled[p.name][:3, :3].T + self.assembled[p.name][:3, 3] for p in self.parts]
        )

    def camera(self, image_size: int | tuple[int, int] = 224, motion_range: float = 0.3) -> CameraSpec:
        """The fixed view box of this assembly: the assembled parts plus `motion_range` times the
        largest part size on every side, so parts moved within the task's range stay in view."""
        if isinstance(image_size, int):
            image_size = (image_size, image_size)
        return CameraSpec.fit(self.assembled_points(), image_size, margin=0.05, pad=motion_range * self.size)


ASSEMBLY_KEYS = ("units", "parts", "name", "split", "description", "generator", "fastened")
ASSEMBLY_PART_KEYS = ("name", "mesh", "pose", "symmetry", "solid", "tolerance")


def load_assembly_file(path: str | Path) -> Assembly:
    """Read an assembly file (YAML: units, parts[name, mesh, symmetry, pose]; name, split, description,
    generator, fastened: names of parts after the base that fasteners not in the model hold to it)."""
    path = Path(path)
    data = schema.read_mapping(path, "assembly file", ProblemError)
    data = schema.mapping(data, str(path), ProblemError, required=ASSEMBLY_KEYS[:2], optional=ASSEMBLY_KEYS[2:])
    units = check_units(data["units"])
    split = data.get("split", "seen")
    if split not in SPLITS:
        raise ProblemError(choices_message("split", split, SPLITS) + f" in {path}")
    parts, assembled = [], {}
    specs = schema.sequence(
        data["parts"], f"{path}: parts", ProblemError, what="parts {name, mesh[, pose, symmetry]}", max_len=1000
    )
    for i, spec in enumerate(specs):
        where = f"{path}: parts[{i}]"
        spec = schema.mapping(spec, where, ProblemError, required=ASSEMBLY_PART_KEYS[:2], optional=ASSEMBLY_PART_KEYS[2:])
        name = schema.string(spec["name"], f"{where}.name", ProblemError, max_len=200)
        if name in assembled:
            raise ProblemError(f"part name '{name}' appears twice in {path}")
        mesh = schema.relative_file(spec["mesh"], f"{where}.mesh", ProblemError, path.parent)
        part = load_part(mesh, units, name, Symmetry.from_dict(spec.get("symmetry")), **cad_options(spec, where, units))
        parts.append(part)
        pose = spec.get("pose")
        assembled[name] = np.eye(4) if pose is None else as_pose(pose, f"pose of part '{name}' in {path}")
    name = schema.string(data.get("name", path.parent.name), f"{path}: name", ProblemError, max_len=200)
    description = str(data.get("description") or "")
    listed = schema.sequence(data.get("fastened", []), f"{path}: fastened", ProblemError, what="part names", min_len=0)
    fastened = tuple(schema.string(f, f"{path}: fastened[{i}]", ProblemError, max_len=200) for i, f in enumerate(listed))
    later = [p.name for p in parts[1:]]
    for f in fastened:
        if f not in later:
            raise ProblemError(f"{path}: fastened names '{f}', not a part after the base; the parts after it are {later}")
    return Assembly(name, split, description, units, tuple(parts), assembled, path.parent, fastened)


def list_assemblies(split: str | None = None) -> list[str]:
    """Names of the bundled assemblies (optionally of one split)."""
    if split is not None and split not in SPLITS:
        raise ProblemError(choices_message("split", split, SPLITS))
    names = []
    for f in sorted(PARTS_DIR.glob("*/assembly.yaml")):
        if split is None or yaml.safe_load(f.read_text()).get("split") == split:
            names.append(f.parent.name)
    return names


def load_assembly(name_or_path: str | Path) -> Assembly:
    """A bundled assembly by name, or any assembly file / folder by path."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return load_assembly_file(p)
    if p.is_dir() and (p / "assembly.yaml").is_file():
        return load_assembly_file(p / "assembly.yaml")
    f = PARTS_DIR / str(name_or_path) / "assembly.yaml"
    if not f.is_file():
        raise ProblemError(choices_message("assembly", str(name_or_path), list_assemblies()))
    return load_assembly_file(f)


def turned(assembly: Assembly, deg: float, seed: int) -> Assembly:
    """The assembly turned as a whole by `deg` [deg] about a seeded random axis through the centre
    of its assembled vertices: the same product, no part at a quarter turn of the world's axes
    (a stress test of the solver's starts; `benchmarks/solve.py --turn`)."""
    from dataclasses import replace

    from scipy.spatial.transform import Rotation

    if deg == 0:
        return assembly
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    R = Rotation.from_rotvec(np.radians(deg) * axis / np.linalg.norm(axis)).as_matrix()
    T_parts = assembly.assembled
    pts = np.concatenate([p.mesh.vertices @ T_parts[p.name][:3, :3].T + T_parts[p.name][:3, 3] for p in assembly.parts])
    c = pts.mean(0)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, c - R @ c
    return replace(assembly, assembled={n: T @ P for n, P in T_parts.items()})


def assembly_from_cad(path: str | Path, units: str, tolerance: float | None = None, name: str | None = None) -> dict:
    """The assembly-file mapping (`load_assembly_file`'s format) of a STEP assembly export: one
    part per solid, each in its own frame, `mesh` the STEP file and `solid` its name there,
    `pose` where the file places it; parts in file order (the first is the base). Paths are
    relative to the STEP file's folder: write the mapping beside it, or rewrite `mesh`."""
    from sketch2pose.cad.parts import cad_parts

    path = Path(path)
    found = cad_parts(path, units, tolerance)
    parts = []
    for part, T in found:
        spec: dict = {"name": part.name, "mesh": path.name, "solid": part.name}
        if tolerance is not None:
            spec["tolerance"] = float(tolerance)
        # The file stores placements in single precision: round off its last digits' noise.
        spec["pose"] = [[round(float(x), 8 if j < 3 else 6) + 0.0 for j, x in enumerate(row)] for row in T]
        parts.append(spec)
    return {
        "name": name or path.stem,
        "split": "multi" if len(parts) > 1 else "seen",
        "description": f"imported from {path.name} ({len(parts)} solids)",
        "units": units,
        "generator": f"sketch2pose import {path.name}",
        "parts": parts,
    }


def write_assembly_from_cad(step: str | Path, out: str | Path, units: str, tolerance: float | None = None) -> Path:
    """Write `assembly_from_cad(step)` as the YAML assembly file `out` (the STEP file named
    relative to it); returns `out`."""
    import os

    step, out = Path(step), Path(out)
    data = assembly_from_cad(step, units, tolerance)
    rel = os.path.relpath(step.resolve(), out.resolve().parent)
    for spec in data["parts"]:
        spec["mesh"] = rel
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    return out
