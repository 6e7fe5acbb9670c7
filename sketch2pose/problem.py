"""Problem files (PROBLEM.md): parts, the camera of the drawings and one sketch per step."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import yaml

from sketch2pose.cad.parts import Part, check_units, load_part
from sketch2pose.drawing.sketch import Sketch, load_sketch
from sketch2pose.errors import ProblemError, Sketch2PoseError
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import as_pose
from sketch2pose.geometry.symmetry import Symmetry, detect_symmetry

REQUIRED = ("units", "camera", "parts", "steps")


@dataclass(frozen=True)
class Step:
    """One manual step: the sketch showing every part so far plus the one it adds."""

    sketch: Path
    adds: str


@dataclass(frozen=True, eq=False)
class Problem:
    """A parsed problem file.

    Attributes:
        path: the problem file.
        units: unit of meshes, poses and units_per_px.
        camera: the drawings' camera.
        parts: every part, in file order.
        known: name -> T_world_part of the parts already placed.
        steps: steps in assembly order.
        camera_unknown: camera keys the file left out ("units_per_px", "center_world"): the
            solver fits them from the drawing of the placed parts.
    """

    path: Path
    units: str
    camera: CameraSpec
    parts: tuple[Part, ...]
    known: dict[str, np.ndarray]
    steps: tuple[Step, ...]
    camera_unknown: tuple[str, ...] = ()

    def part(self, name: str) -> Part:
        return next(p for p in self.parts if p.name == name)

    def load_sketch(self, k: int) -> Sketch:
        return load_sketch(self.steps[k].sketch, self.camera)


def _read(path: Path) -> dict:
    if not path.is_file():
        raise ProblemError(f"problem file not found: {path}")
    text = path.read_text()
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise ProblemError(f"problem file {path} is not valid {'JSON' if path.suffix == '.json' else 'YAML'}: {exc}") from None
    if not isinstance(data, dict):
        raise ProblemError(f"problem file {path} must hold a mapping with keys {', '.join(REQUIRED)}")
    return data


def load_problem(path: str | Path, *, check_sketches: bool = True) -> Problem:
    """Read and validate a problem file (JSON, or YAML with the same keys)."""
    path = Path(path)
    data = _read(path)
    missing = [k for k in REQUIRED if k not in data]
    if missing:
        raise ProblemError(f"problem file {path} lacks {', '.join(missing)}; expected keys: {', '.join(REQUIRED)}")
    units = check_units(data["units"])
    cam_spec = data["camera"]
    unscaled = tuple(k for k in ("units_per_px", "center_world") if isinstance(cam_spec, dict) and k not in cam_spec)
    if unscaled:
        # Fitted at solve time from the drawing of the placed parts (sketch2pose.drawing.camera_fit).
        cam_spec = {"units_per_px": 1.0, "center_world": [0.0, 0.0, 0.0], **cam_spec}
    camera = CameraSpec.from_dict(cam_spec)
    if not isinstance(data["parts"], list) or not data["parts"]:
        raise ProblemError(f"'parts' of {path} must be a non-empty list of {{name, mesh[, pose]}}")
    parts, known = [], {}
    for i, spec in enumerate(data["parts"]):
        if not isinstance(spec, dict) or "name" not in spec or "mesh" not in spec:
            raise ProblemError(f"part {i} of {path} needs 'name' and 'mesh', got {spec!r}")
        name = str(spec["name"])
        if any(p.name == name for p in parts):
            raise ProblemError(f"part name '{name}' appears twice in {path}")
        try:
            part = load_part(path.parent / spec["mesh"], units, name, Symmetry.from_dict(spec.get("symmetry")))
            if "symmetry" not in spec:
                # Not declared: found from the mesh (declare "none" to switch this off).
                part = replace(part, symmetry=detect_symmetry(part.mesh))
        except Sketch2PoseError as exc:
            raise type(exc)(f"part '{name}' of {path}: {exc}") from None
        parts.append(part)
        if spec.get("pose") is not None:
            known[name] = as_pose(spec["pose"], f"pose of part '{name}' in {path}")
    names = [p.name for p in parts]
    if not isinstance(data["steps"], list) or not data["steps"]:
        raise ProblemError(f"'steps' of {path} must be a non-empty list of {{sketch, adds}}")
    steps = []
    for k, st in enumerate(data["steps"]):
        if not isinstance(st, dict) or "sketch" not in st or "adds" not in st:
            raise ProblemError(f"step {k} of {path} needs 'sketch' and 'adds', got {st!r}")
        if st["adds"] not in names:
            raise ProblemError(
                f"step {k} of {path} adds part '{st['adds']}', which is not listed in 'parts' ({', '.join(names)})"
            )
        if st["adds"] in known:
            raise ProblemError(f"step {k} of {path} adds part '{st['adds']}', which already has a pose")
        sketch = path.parent / st["sketch"]
        if check_sketches:
            load_sketch(sketch, camera)  # existence, readability and size, with the sketch module's errors
        steps.append(Step(sketch, st["adds"]))
    if not known:
        raise ProblemError(f"no part of {path} has a pose: the base part must be placed (give it a 'pose')")
    return Problem(path, units, camera, tuple(parts), known, tuple(steps), unscaled)


def load_poses(path: str | Path) -> dict[str, np.ndarray]:
    """Read {"poses": {name: 4x4}} (truth files, or poses to draw)."""
    path = Path(path)
    data = _read(path)
    if "poses" not in data or not isinstance(data["poses"], dict):
        raise ProblemError(f'poses file {path} must hold {{"poses": {{name: 4x4}}}}')
    return {str(k): as_pose(v, f"pose of '{k}' in {path}") for k, v in data["poses"].items()}
