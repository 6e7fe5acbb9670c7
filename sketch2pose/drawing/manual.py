"""An assembly's manual: one drawing per step (parts added in order), written as PNGs plus a
problem file in the format of PROBLEM.md and its truth file."""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np

from sketch2pose.cad.library import Assembly
from sketch2pose.drawing.render import Drawing, LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.camera import CameraSpec


def draw_manual(assembly: Assembly, camera: CameraSpec | None = None, hidden: bool = True) -> list[Drawing]:
    """Drawing k shows parts[0..k] at their assembled poses (k = 0: the base alone)."""
    camera = camera or assembly.camera()
    with Scene(list(assembly.parts), camera) as scene:
        scene.set_poses(assembly.assembled)
        renderer = LineRenderer(scene)
        return [renderer.draw(parts=assembly.steps[: k + 1], hidden=hidden) for k in range(len(assembly.parts))]


def write_manual(
    assembly: Assembly, out_dir: str | Path, camera: CameraSpec | None = None, groups: list[list[str]] | None = None
) -> dict[str, Path]:
    """Write step_NN.png for every step, problem.json and problem.truth.json; return the paths.

    `groups`: the parts each step adds, in assembly order (default: one part a step); a step's
    drawing shows the assembly once its group is in."""
    out = Path(out_dir)
    (out / "sketches").mkdir(parents=True, exist_ok=True)
    camera = camera or assembly.camera()
    groups = [[n] for n in assembly.steps[1:]] if groups is None else [list(g) for g in groups]
    if [n for g in groups for n in g] != assembly.steps[1:]:
        raise ValueError(f"groups {groups} must cover the steps after the base in order: {assembly.steps[1:]}")
    drawings = draw_manual(assembly, camera)
    ends = [0] + list(np.cumsum([len(g) for g in groups]))  # the drawing after each step's last part
    paths: dict[str, Path] = {}
    for k, end in enumerate(ends):
        p = out / "sketches" / f"step_{k:02d}.png"
        cv2.imwrite(str(p), drawings[end].image)
        paths[f"step_{k:02d}"] = p
    base = assembly.parts[0]
    parts = []
    for part in assembly.parts:
        entry = {"name": part.name, "mesh": os.path.relpath(part.source, out), "symmetry": part.symmetry.to_dict()}
        entry |= part.cad_keys()
        if part is base:
            entry["pose"] = assembly.assembled[part.name].tolist()
        parts.append(entry)
    problem = {
        "units": assembly.units,
        "camera": camera.to_dict(),
        "parts": parts,
        "steps": [{"sketch": f"sketches/step_{k + 1:02d}.png", "adds": g if len(g) > 1 else g[0]} for k, g in enumerate(groups)],
        "base_sketch": "sketches/step_00.png",
    }
    truth = {"poses": {n: np.asarray(assembly.assembled[n]).tolist() for n in assembly.steps[1:]}}
    paths["problem"] = out / "problem.json"
    paths["truth"] = out / "problem.truth.json"
    paths["problem"].write_text(json.dumps(problem, indent=1))
    paths["truth"].write_text(json.dumps(truth, indent=1))
    return paths
