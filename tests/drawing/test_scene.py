import numpy as np
import pytest
import trimesh

from sketch2pose.cad.parts import make_part
from sketch2pose.drawing.scene import Scene
from sketch2pose.errors import ProblemError, UnitsError
from sketch2pose.geometry.camera import CameraSpec
from sketch2pose.geometry.poses import pose_from_euler


def _offset_part(name="p", units="mm"):
    # The file frame is far from the centroid: MuJoCo's re-centring must not leak out.
    m = trimesh.creation.box((20, 10, 6))
    m.apply_translation((30, -5, 8))
    return make_part(name, m, units)


def test_pose_applies_to_the_file_frame():
    p = _offset_part()
    cam = CameraSpec.fit(trimesh.creation.box((120, 120, 120)).vertices, (128, 128))
    T = pose_from_euler([3, 4, -2], [20, -35, 50])
    with Scene([p], cam) as s:
        s.set_pose("p", T)
        expected = p.mesh.vertices @ T[:3, :3].T + T[:3, 3]
        np.testing.assert_allclose(s.world_vertices("p"), expected, atol=1e-4)
        depth = s.render_depth()
        seg = s.render_segmentation()
    proj = cam.project(expected)
    assert np.isfinite(depth).any()
    assert depth[np.isfinite(depth)].max() == pytest.approx(proj[:, 2].max(), abs=cam.units_per_px * 1.5)
    assert set(np.unique(seg)) == {-1, 0}
    assert ((seg == 0) == np.isfinite(depth)).mean() > 0.999


def test_scene_errors():
    p = _offset_part()
    cam = CameraSpec.fit(p.mesh.vertices, (64, 64))
    with pytest.raises(UnitsError, match="in_units"):
        Scene([p, _offset_part("q", "m")], cam)
    with pytest.raises(ProblemError, match="unique"):
        Scene([p, p], cam)
    with Scene([p], cam) as s, pytest.raises(ProblemError, match="valid choices: 'p'"):
        s.set_pose("nope", np.eye(4))


def test_a_speck_of_a_part_is_a_mesh_error_not_a_mujoco_traceback():
    import warnings

    import pytest
    import trimesh

    from sketch2pose.cad.parts import make_part
    from sketch2pose.drawing.scene import Scene
    from sketch2pose.errors import MeshError
    from sketch2pose.geometry.camera import CameraSpec

    speck = trimesh.creation.box((1.0, 1.0, 1.0))
    speck.apply_scale(1e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        parts = [make_part("plate", trimesh.creation.box((100.0, 100.0, 100.0))), make_part("speck", speck)]
    with pytest.raises(MeshError, match="MuJoCo cannot compile part 'speck'"):
        Scene(parts, CameraSpec(units_per_px=1.0, image_size=(64, 64)))
