"""The solved assembly as glTF 2.0 binary (GLB): the parts as named nodes at their poses.

Units are metres (glTF's). The problem's world is +Z up; glTF is +Y up, so one root node,
`world`, turns the world's +Z onto glTF's +Y and each part's node under it carries T_world_part
as it is (translation in metres): a part's placement is the root's inverse times its node's
global matrix. Meshes hold positions and indices only: glTF viewers shade such triangles flat,
as CAD parts look. Each part node's `extras.step` is the problem step that placed it (-1: a
part the problem gave).
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

import numpy as np

from sketch2pose.cad.decimate import decimate
from sketch2pose.cad.parts import Part

# The world's +Z up onto glTF's +Y up: x -> x, y -> -z, z -> y.
T_GLTF_WORLD = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])
METRES_PER_UNIT = {"mm": 1e-3, "m": 1.0}
# Distinct, print-safe colours (Okabe-Ito), one per part in turn.
PALETTE = ((0.90, 0.62, 0.0), (0.34, 0.71, 0.91), (0.0, 0.62, 0.45), (0.94, 0.89, 0.26), (0.0, 0.45, 0.70),
           (0.84, 0.37, 0.0), (0.80, 0.47, 0.65), (0.6, 0.6, 0.6))  # fmt: skip
FLOAT, UINT = 5126, 5125  # glTF componentType codes
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963


def _column_major(T: np.ndarray) -> list[float]:
    return [float(x) for x in np.asarray(T, float).T.reshape(-1)]


def assembly_glb(
    parts: list[Part], T_world_parts: dict[str, np.ndarray], steps: dict[str, int], name: str = "assembly",
    max_triangles: int | None = None,
) -> bytes:  # fmt: skip
    """The GLB bytes of the parts at their poses.

    Args:
        parts: the parts, in assembly order.
        T_world_parts: part name -> (4, 4) pose [the part's units].
        steps: part name -> the step that placed it (-1: given), kept in each node's extras.
        name: the scene's name.
        max_triangles: a finer part's mesh coarsened to about this many (for a view; None: as is).
    """
    blob = bytearray()
    views, accessors, meshes, materials, nodes = [], [], [], [], []

    def view(data: bytes, target: int) -> int:
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        return len(views) - 1

    for k, part in enumerate(parts):
        m = METRES_PER_UNIT[part.units]
        mesh = part.mesh
        if max_triangles is not None and len(mesh.faces) > max_triangles:
            mesh = decimate(mesh, max_triangles)
        v = (np.asarray(mesh.vertices, float) * m).astype("<f4")
        f = np.asarray(mesh.faces).astype("<u4")
        positions, indices = view(v.tobytes(), ARRAY_BUFFER), view(f.tobytes(), ELEMENT_ARRAY_BUFFER)
        accessors.append(
            {
                "bufferView": positions,
                "componentType": FLOAT,
                "count": len(v),
                "type": "VEC3",
                "min": v.min(0).tolist(),
                "max": v.max(0).tolist(),
            }
        )
        accessors.append({"bufferView": indices, "componentType": UINT, "count": f.size, "type": "SCALAR"})
        colour = [*PALETTE[k % len(PALETTE)], 1.0]
        pbr = {"baseColorFactor": colour, "metallicFactor": 0.1, "roughnessFactor": 0.6}
        materials.append({"name": part.name, "pbrMetallicRoughness": pbr, "doubleSided": True})
        primitive = {"attributes": {"POSITION": 2 * k}, "indices": 2 * k + 1, "material": k}
        meshes.append({"name": part.name, "primitives": [primitive]})
        T = np.array(T_world_parts[part.name], float)
        T[:3, 3] *= m
        extras = {"step": int(steps.get(part.name, -1))}
        nodes.append({"name": part.name, "mesh": k, "matrix": _column_major(T), "extras": extras})
    root = {
        "name": "world",
        "children": list(range(1, len(parts) + 1)),
        "matrix": _column_major(T_GLTF_WORLD),
        "extras": {"units": "m", "up": "+Z of the problem's world, turned onto glTF's +Y by this node"},
    }
    gltf = {
        "asset": {"version": "2.0", "generator": "sketch2pose"},
        "scene": 0,
        "scenes": [{"name": name, "nodes": [0]}],
        "nodes": [root, *nodes],
        "meshes": meshes,
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    text = json.dumps(gltf, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    while len(blob) % 4:
        blob.append(0)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(text), b"JSON") + text
            + struct.pack("<I4s", len(blob), b"BIN\0") + bytes(blob))  # fmt: skip


def write_assembly_glb(
    parts: list[Part], T_world_parts: dict[str, np.ndarray], steps: dict[str, int], out: str | Path, name: str = "assembly"
) -> Path:
    """Write `assembly_glb(...)` to `out` (whole or not at all); returns `out`."""
    out = Path(out)
    tmp = out.with_name(out.name + ".part")
    tmp.write_bytes(assembly_glb(parts, T_world_parts, steps, name))
    os.replace(tmp, out)
    return out
