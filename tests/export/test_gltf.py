"""assembly.glb: read back by trimesh, every part a named node at its pose within 1e-6, in metres, +Z up under the root."""

import numpy as np
import trimesh

from sketch2pose.cad.library import load_assembly
from sketch2pose.cad.parts import load_part
from sketch2pose.export.gltf import T_GLTF_WORLD, assembly_glb, write_assembly_glb
from tests.datasets import CAD_EXPORTS


def _world(scene: trimesh.Scene, name: str, units_per_m: float) -> np.ndarray:
    T_gltf_part, _ = scene.graph.get(name)
    T = np.linalg.inv(T_GLTF_WORLD) @ T_gltf_part
    T[:3, 3] *= units_per_m
    return T


def test_every_part_is_a_named_node_at_its_pose(tmp_path):
    a = load_assembly("table")
    steps = {n: k - 1 for k, n in enumerate(a.steps)}
    out = write_assembly_glb(list(a.parts), a.assembled, steps, tmp_path / "assembly.glb", "table")
    scene = trimesh.load(out, force="scene")
    assert sorted(scene.graph.nodes_geometry) == sorted(p.name for p in a.parts)
    for p in a.parts:
        assert np.abs(_world(scene, p.name, 1000.0) - a.assembled[p.name]).max() < 1e-6, p.name
        geometry = scene.geometry[scene.graph.get(p.name)[1]]
        # Metres in the file: the mesh is the part's, 1000 times smaller.
        assert np.allclose(geometry.vertices * 1000.0, p.mesh.vertices, atol=1e-4)


def test_up_is_plus_z_of_the_world_and_the_steps_are_kept():
    import json

    part = load_part(CAD_EXPORTS / "shaft_support.step", "mm", solid="shaft")
    T = np.eye(4)
    T[:3, 3] = [0, 0, 50.0]  # 50 mm up the world's +Z
    glb = assembly_glb([part], {"shaft": T}, {"shaft": 3})
    header = json.loads(glb[20 : 20 + int.from_bytes(glb[12:16], "little")])
    root, node = header["nodes"][0], header["nodes"][1]
    assert root["extras"]["units"] == "m" and node["extras"] == {"step": 3}
    # Through the root, the world's +Z is glTF's +Y.
    M = np.array(root["matrix"]).reshape(4, 4).T @ np.array(node["matrix"]).reshape(4, 4).T
    assert np.allclose(M[:3, 3], [0, 0.05, 0])
    assert len(glb) % 4 == 0 and int.from_bytes(glb[8:12], "little") == len(glb)
