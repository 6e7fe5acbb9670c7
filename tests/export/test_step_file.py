"""assembly.step: read back by OpenCASCADE (XCAF) and by the project's own STEP reader, every
placement as written, STEP parts as their exact BREP, mesh parts as faceted solids."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from sketch2pose.cad.parts import load_part
from sketch2pose.cad.step import read_cad
from sketch2pose.export.step_file import read_step_placements, step_leaves, write_assembly_step
from tests.datasets import CAD_EXPORTS, FREECAD

FREECAD_LIB = Path("/usr/lib/freecad/lib")


def _parts_and_poses(seed: int = 0):
    rng = np.random.default_rng(seed)
    parts = [
        load_part(CAD_EXPORTS / "shaft_support.step", "mm", solid="block"),
        load_part(CAD_EXPORTS / "shaft_support.step", "mm", solid="shaft"),
        load_part(CAD_EXPORTS / "plate_peg.step", "mm", name="peg2", solid="peg"),
        load_part(FREECAD / "parts" / "plate.stl", "mm"),
    ]
    poses = {}
    for p in parts:
        T = np.eye(4)
        T[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        T[:3, 3] = rng.uniform(-200, 200, 3)
        poses[p.name] = T
    return parts, poses


def test_placements_read_back_within_1e_6_and_step_parts_keep_their_brep(tmp_path):
    parts, poses = _parts_and_poses()
    out = tmp_path / "assembly.step"
    how = write_assembly_step(parts, poses, out, "bench")
    assert how == {"block": "brep", "shaft": "brep", "peg2": "brep", "plate": "faceted"}
    back = read_step_placements(out)
    assert set(back) == set(poses)
    for name, T in poses.items():
        assert np.abs(back[name] - T).max() < 1e-6, name
    # The exact BREP: cylinders, not facets (the shaft's BREP has 3 faces, a faceted one hundreds).
    leaves = {leaf.name: leaf for leaf in step_leaves(out)}
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    def faces(shape):
        e, n = TopExp_Explorer(shape, TopAbs_FACE), 0
        while e.More():
            n, _ = n + 1, e.Next()
        return n

    assert faces(leaves["shaft"].shape) == 3
    assert faces(leaves["plate"].shape) > 20


def test_the_project_reader_finds_every_part_where_it_was_put(tmp_path):
    parts, poses = _parts_and_poses(1)
    out = tmp_path / "assembly.step"
    write_assembly_step(parts, poses, out)
    solids = {s.name: s for s in read_cad(out, 1000.0).solids}
    assert set(solids) == set(poses)
    for p in parts:
        s = solids[p.name]
        world = s.vertices @ s.T_file_solid[:3, :3].T + s.T_file_solid[:3, 3]
        want = p.mesh.vertices @ poses[p.name][:3, :3].T + poses[p.name][:3, 3]
        # Re-tessellated from the BREP: every vertex within a chord's deviation of the part's surface.
        d, _ = cKDTree(want).query(world)
        assert np.median(d) < 0.5 and np.abs(world.mean(0) - want.mean(0)).max() < 1.0, p.name


def test_a_metre_problem_is_written_in_millimetres_and_read_back_in_metres(tmp_path):
    part = load_part(FREECAD / "parts" / "peg.stl", "mm")
    metres = load_part(CAD_EXPORTS / "shaft_support.step", "m", solid="collar")
    T = np.eye(4)
    T[:3, 3] = [0.1, -0.2, 0.3]
    out = tmp_path / "a.step"
    write_assembly_step([part, metres], {"peg": np.eye(4), "collar": T}, out)
    assert "SI_UNIT(.MILLI.,.METRE.)" in out.read_text().replace(" ", "")
    assert np.abs(read_step_placements(out, "m")["collar"] - T).max() < 1e-9


@pytest.mark.slow
@pytest.mark.skipif(
    not FREECAD_LIB.is_dir() or shutil.which("python3") is None, reason="FreeCAD is not installed (apt-get install freecad)"
)
def test_freecad_opens_the_assembly_with_the_same_placements(tmp_path):
    parts, poses = _parts_and_poses(2)
    out = tmp_path / "assembly.step"
    write_assembly_step(parts, poses, out)
    script = f"""
import sys, json
sys.path.append("{FREECAD_LIB}")
import FreeCAD
# The legacy importer: FreeCAD 0.20's default one ends the process when run without its GUI.
prefs = FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/Import")
prefs.SetBool("UseLinkGroup", False)
prefs.SetInt("ImportMode", 0)
prefs.SetBool("UseLegacyImporter", True)
import Import
doc = FreeCAD.newDocument("check")
Import.insert("{out}", "check")
found = {{}}
for o in doc.Objects:
    if o.TypeId == "Part::Feature":
        found[o.Label] = [list(r) for r in zip(*[iter(o.getGlobalPlacement().toMatrix().A)] * 4)]
print(json.dumps(found))
"""
    # FreeCAD saves its preferences on exit: a HOME of the test's own keeps the user's untouched.
    env = {**os.environ, "HOME": str(tmp_path)}
    run = subprocess.run(["python3", "-c", script], capture_output=True, text=True, timeout=120, env=env)
    found = __import__("json").loads(run.stdout.strip().splitlines()[-1])
    for name, T in poses.items():
        assert name in found, (name, sorted(found))
        assert np.abs(np.array(found[name]) - T).max() < 1e-6, name


def test_a_fine_mesh_goes_in_coarsened_and_still_where_it_was(tmp_path, monkeypatch):
    import trimesh

    from sketch2pose.cad.parts import make_part
    from sketch2pose.export import step_file

    monkeypatch.setattr(step_file, "FACETED_MAX_TRIANGLES", 500)
    ball = make_part("ball", trimesh.creation.icosphere(4, radius=20.0), "mm")  # 5120 triangles
    T = np.eye(4)
    T[:3, 3] = [10.0, 20.0, 30.0]
    out = tmp_path / "ball.step"
    assert write_assembly_step([ball], {"ball": T}, out) == {"ball": "faceted"}
    solid = read_cad(out, 1000.0).solids[0]
    assert len(solid.faces) <= 1000  # coarsened (each planar face may be split again when read)
    world = solid.vertices @ solid.T_file_solid[:3, :3].T + solid.T_file_solid[:3, 3]
    assert np.abs(np.linalg.norm(world - T[:3, 3], axis=1) - 20.0).max() < 1.5  # on the sphere still
