"""What a solve hands back besides result.json: the assembly as CAD and a report to look at.

- `assembly.step`: the parts at their solved poses as one STEP assembly (`step_file`);
- `assembly.glb`: the same as glTF binary, parts as named nodes (`gltf`);
- `report.html`: per step the sketch, the solved drawing, the overlay and the evidence, with a
  3-D view built step by step (`report`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sketch2pose.export.gltf import assembly_glb, write_assembly_glb
from sketch2pose.export.report import ArmSection, write_report
from sketch2pose.export.step_file import read_step_placements, write_assembly_step

__all__ = ["ArmSection", "export_files", "read_step_placements", "write_exports"]

CAD_FILES = ("assembly.step", "assembly.glb")
REPORT = "report.html"
# The report's own GLB (for its view) holds at most this many triangles a part: a vendor's
# 300k-triangle mesh would make the page tens of MB.
REPORT_MAX_TRIANGLES = 40_000


def export_files(out: str | Path, cad: bool = True) -> list[Path]:
    """The files `write_exports` writes beside the result file `out` (for `Outputs.claim`)."""
    folder = Path(out).parent
    return [folder / n for n in (CAD_FILES if cad else ())] + [folder / REPORT]


def placed(problem, result) -> tuple[list, dict[str, np.ndarray], dict[str, int]]:
    """The parts with a pose (given, or solved), their poses, and the step that placed each
    (the problem's step index; -1: given)."""
    poses = {**problem.known, **result.poses}
    steps = {n: -1 for n in problem.known}
    for s in result.steps:
        if s.subassembly:
            continue  # a sub-assembly's parts arrive with the main step that joins it
        group = problem.group(s.part)
        steps |= {m: s.index for m in group.members} if group is not None else {s.part: s.index}
    steps = {n: k for n, k in steps.items() if n in poses}
    parts = [p for p in problem.parts if p.name in poses]
    return parts, poses, steps


def write_exports(problem, result, out: str | Path, images: list[dict], cad: bool = True,
                  arm: ArmSection | None = None, title: str | None = None) -> dict[str, Path]:  # fmt: skip
    """Write assembly.step, assembly.glb (unless `cad` is False) and report.html beside the
    result file `out`; returns what was written by kind ("step", "glb", "report")."""
    out = Path(out)
    folder = out.parent
    parts, poses, steps = placed(problem, result)
    name = title or Path(problem.path).resolve().parent.name or "assembly"
    written: dict[str, Path] = {}
    if cad and parts:
        written["step"] = folder / CAD_FILES[0]
        write_assembly_step(parts, poses, written["step"], name)
        written["glb"] = write_assembly_glb(parts, poses, steps, folder / CAD_FILES[1], name)
    if "glb" in written and all(len(p.mesh.faces) <= REPORT_MAX_TRIANGLES for p in parts):
        glb = written["glb"].read_bytes()
    else:
        glb = assembly_glb(parts, poses, steps, name, max_triangles=REPORT_MAX_TRIANGLES)
    data = json.loads(out.read_text()) if out.is_file() else result.to_json(problem.units)
    subtitle = f"{problem.path} - {len(problem.parts)} parts, units {problem.units}"
    written["report"] = write_report(folder / REPORT, data, images, glb, f"{name}: {out.name}", subtitle, arm=arm)
    return written
