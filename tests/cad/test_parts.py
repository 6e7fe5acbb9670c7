import warnings

import numpy as np
import pytest
import trimesh

from sketch2pose.cad.parts import MeshWarning, load_part, make_part
from sketch2pose.errors import MeshError, UnitsError
from tests.datasets import NIST


def _box_file(tmp_path, ext, size=(20, 10, 5), offset=(100.0, 0, 0)):
    m = trimesh.creation.box(size)
    m.apply_translation(offset)
    path = tmp_path / f"box{ext}"
    m.export(path)
    return path


@pytest.mark.parametrize("ext", [".stl", ".obj", ".ply"])
def test_formats_keep_the_file_frame(tmp_path, ext):
    p = load_part(_box_file(tmp_path, ext), "mm")
    np.testing.assert_allclose(p.bounds, [[90, -5, -2.5], [110, 5, 2.5]], atol=1e-6)
    assert len(p.edges.feature) == 12  # a box: 12 creases, no triangle diagonals


def test_an_ascii_stl_of_several_solids_loads_as_one_part(tmp_path):
    a, b = trimesh.creation.box((10, 10, 10)), trimesh.creation.box((4, 4, 4))
    b.apply_translation((20.0, 0, 0))
    text = "".join(trimesh.exchange.stl.export_stl_ascii(m).replace("solid ", f"solid {n}", 1) for n, m in (("a", a), ("b", b)))
    path = tmp_path / "two.stl"
    path.write_text(text)
    p = load_part(path, "mm")
    assert len(p.mesh.faces) == 24
    np.testing.assert_allclose(p.bounds, [[-5, -5, -5], [22, 5, 5]], atol=1e-6)


def test_units_and_conversion(tmp_path):
    f = _box_file(tmp_path, ".stl")
    with pytest.raises(UnitsError, match="valid choices: 'mm', 'm'"):
        load_part(f, "inch")
    p = load_part(f, "mm").in_units("m")
    assert p.units == "m"
    np.testing.assert_allclose(p.bounds[1], [0.11, 0.005, 0.0025])


def test_bad_meshes(tmp_path):
    with pytest.raises(MeshError, match="not found"):
        load_part(tmp_path / "nope.stl", "mm")
    (tmp_path / "empty.stl").write_bytes(b"")
    with pytest.raises(MeshError, match="empty"):
        load_part(tmp_path / "empty.stl", "mm")
    (tmp_path / "junk.obj").write_text("this is not a mesh\nv 1 2\n")
    with pytest.raises(MeshError):
        load_part(tmp_path / "junk.obj", "mm")
    (tmp_path / "junk.stl").write_bytes(b"solid x\n garbage \x00\xff" * 5)
    with pytest.raises(MeshError):
        load_part(tmp_path / "junk.stl", "mm")
    (tmp_path / "x.step").write_text("ISO-10303-21;")
    with pytest.raises(MeshError, match="holds no solid"):
        load_part(tmp_path / "x.step", "mm")
    (tmp_path / "x.3mf").write_text("3MF")
    with pytest.raises(MeshError, match="valid choices"):
        load_part(tmp_path / "x.3mf", "mm")
    flat = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 1, 2], [1, 3, 2]])
    with pytest.raises(MeshError, match="zero volume"):
        make_part("flat", flat, "mm")


def test_warnings_for_open_and_implausible_meshes(tmp_path):
    box = trimesh.creation.box((10, 10, 10))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2])
    with pytest.warns(MeshWarning, match="not watertight"):
        make_part("open", open_box, "mm")
    with pytest.warns(MeshWarning, match="implausible"):
        make_part("huge", trimesh.creation.box((50, 5, 5)), "m")  # a 50 m bolt
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_part("fine", trimesh.creation.box((0.05, 0.005, 0.005)), "m")


def test_subdivided_flat_faces_draw_no_triangle_edges():
    box = trimesh.creation.box((10, 10, 10)).subdivide().subdivide()
    p = make_part("sub", box, "mm")
    assert len(p.edges.feature) == 12 * 4  # each crease split in four, nothing inside faces
    assert len(p.edges.silhouette_candidates) == 0


@pytest.mark.parametrize(
    "name",
    ["insertion/round_hole_16mm.obj", "insertion/round_peg_12mm_loose.obj", "nut_bolt/nut_m12_loose.obj", "gears/gear_small.obj"],
)
def test_nist_meshes_load_without_lines_inside_flat_faces(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        p = load_part(NIST / name, "m")
    e = p.edges
    v = e.vertices
    # No drawn edge lies inside a flat face: feature edges never join coplanar faces.
    top = v[:, 2].max()
    on_top = (np.abs(v[e.feature[:, 0], 2] - top) < 1e-7) & (np.abs(v[e.feature[:, 1], 2] - top) < 1e-7)
    if "round_hole" in name:
        a, b = v[e.feature[on_top, 0]], v[e.feature[on_top, 1]]
        r = np.concatenate([np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1])])
        half = np.abs(np.concatenate([a[:, :2], b[:, :2]])).max(1)
        # every top-face line is on the outer square or the hole's circle
        on_square = np.isclose(half, half.max(), atol=1e-6)
        on_circle = np.isclose(r, r[~on_square].mean(), rtol=0.02)
        assert (on_square | on_circle).all()
    assert p.size < 0.2


@pytest.mark.slow
def test_million_triangle_mesh_draws():
    from sketch2pose.drawing.render import LineRenderer
    from sketch2pose.drawing.scene import Scene
    from sketch2pose.geometry.camera import CameraSpec

    ball = trimesh.creation.icosphere(subdivisions=8, radius=20.0)
    assert len(ball.faces) > 1_000_000
    p = make_part("ball", ball, "mm")
    with Scene([p], CameraSpec.fit(ball.vertices, (224, 224), 0.05)) as s:
        d = LineRenderer(s).draw()
    ys, xs = np.nonzero(d.lines)
    r = np.hypot(xs - 111.5, ys - 111.5)
    assert d.lines.sum() > 500 and np.ptp(r) < 4  # one clean circular outline
    assert len(p.physics_mesh(20000).faces) <= 20000


def test_flat_meshes_are_refused():
    import pytest
    import trimesh

    from sketch2pose.cad.parts import make_part
    from sketch2pose.errors import MeshError

    slanted = trimesh.Trimesh([[0, 0, 0], [1, 0.2, 0.3], [0.1, 1, 0.5]], [[0, 1, 2]], process=False)
    with pytest.raises(MeshError, match="flat"):
        make_part("triangle", slanted)


def test_faces_must_index_the_vertices():
    import numpy as np
    import pytest
    import trimesh

    from sketch2pose.cad.parts import make_part
    from sketch2pose.errors import MeshError

    tet = trimesh.Trimesh(np.eye(4)[:, :3], [[0, 1, 2], [0, 1, 99]], process=False, validate=False)
    with pytest.raises(MeshError, match="refers to vertex 99, but the mesh has 4 vertices"):
        make_part("tet", tet)


def test_a_cracked_solid_from_a_file_loads_watertight_without_a_warning(tmp_path):
    # The NIST hole blocks' STL files: faces tessellated apart along an edge (a T-junction).
    from tests.geometry.test_repair import _cracked_box

    cracked = _cracked_box()
    cracked.apply_scale(10.0)
    cracked.export(tmp_path / "cracked.stl")
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshWarning)
        part = load_part(tmp_path / "cracked.stl", "mm")
    assert part.mesh.is_watertight and abs(part.mesh.volume - 1000.0) < 1e-6
