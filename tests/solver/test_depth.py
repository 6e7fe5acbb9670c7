import numpy as np

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.distance import chamfer_distance
from sketch2pose.drawing.render import LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_from_euler
from sketch2pose.solver.depth import mirror_symmetries, mirror_twins


def test_a_round_part_has_one_mirror_twin_and_it_draws_the_same_wireframe():
    peg = load_assembly("plate_peg").parts[-1]
    assert peg.symmetry.kind == "continuous" and len(mirror_symmetries(peg)) >= 2
    T = pose_from_euler(np.zeros(3), [20.0, -35.0, 50.0])
    c = T[:3, :3] @ peg.centre + T[:3, 3]
    cam = CameraSpec(units_per_px=peg.size / 80.0, image_size=(128, 128), center_world=tuple(c))
    (twin,) = mirror_twins(T, peg, np.asarray(cam.view_dir))  # the mirror planes through its axis give one
    assert np.allclose(twin[:3, :3] @ peg.centre + twin[:3, 3], c) and np.isclose(np.linalg.det(twin[:3, :3]), 1.0)
    with Scene([peg], cam) as scene:
        renderer = LineRenderer(scene)
        a, b = (renderer.draw({peg.name: pose}) for pose in (T, twin))
    assert chamfer_distance(a.lines, b.lines) < 0.5  # the same lines, visible and hidden together
    assert not np.allclose(twin[:3, :3], T[:3, :3], atol=1e-3)  # at another orientation
