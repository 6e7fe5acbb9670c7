import numpy as np
import trimesh

from sketch2pose.cad.decimate import cluster_vertices, decimate


def test_decimate_keeps_the_shape_within_the_cell():
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=10.0)  # 81920 triangles
    out = decimate(sphere, 5000)
    assert 1000 < len(out.faces) <= 5000
    cell = np.sqrt(2.0 * sphere.area / 5000) * 1.2**3  # at most a few growth steps
    assert np.abs(np.linalg.norm(out.vertices, axis=1) - 10.0).max() < np.sqrt(3) * cell
    assert abs(out.volume / sphere.volume - 1.0) < 0.02


def test_decimate_returns_small_meshes_unchanged():
    box = trimesh.creation.box()
    assert decimate(box, 5000) is box


def test_clustering_slivers_does_not_stall():
    # A cylinder in 20 000 steps: 80 000 sliver triangles, as a fine STL export makes them.
    cyl = trimesh.creation.cylinder(radius=5.0, height=20.0, sections=20000)
    out = cluster_vertices(cyl, 0.2)
    assert len(out.faces) < 0.1 * len(cyl.faces) and out.is_watertight
    assert abs(out.volume / cyl.volume - 1.0) < 0.02
