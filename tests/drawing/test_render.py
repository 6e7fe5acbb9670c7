import cv2
import numpy as np
import pytest

from sketch2pose.cad.library import list_assemblies, load_assembly
from sketch2pose.cad.parts import load_part
from sketch2pose.drawing.distance import skeleton_chamfer
from sketch2pose.drawing.manual import draw_manual
from sketch2pose.drawing.render import LineRenderer, LineStyle, stamp, stamp_max
from sketch2pose.drawing.scene import Scene
from sketch2pose.geometry.poses import pose_from_euler
from sketch2pose.problem import load_poses, load_problem
from tests.datasets import FREECAD


def _freecad_goal(k):
    problem = load_problem(FREECAD / "problems" / f"goal_{k:02d}.json")
    truth = load_poses(FREECAD / "problems" / f"goal_{k:02d}.truth.json")
    full = cv2.imread(str(FREECAD / "sketches" / f"goal_{k:02d}.png"), cv2.IMREAD_GRAYSCALE) < 128
    visible = cv2.imread(str(FREECAD / "sketches" / f"goal_{k:02d}.visible.png"), cv2.IMREAD_GRAYSCALE) < 128
    return problem, {**problem.known, **truth}, full, visible


@pytest.mark.parametrize("k", range(5))
def test_agrees_with_freecad(k):
    problem, poses, full, visible = _freecad_goal(k)
    with Scene(list(problem.parts), problem.camera) as scene:
        d = LineRenderer(scene).draw(poses)
    assert skeleton_chamfer(d.lines, full) <= 0.35
    assert skeleton_chamfer(d.visible, visible) <= 0.20


@pytest.mark.parametrize(
    "perturb",
    ["shift_1mm", "half_pixel", "scale_2pct", "recentred_mesh"],
)
def test_agreement_test_catches_errors(perturb):
    problem, poses, full, visible = _freecad_goal(0)
    parts, camera = list(problem.parts), problem.camera
    poses = dict(poses)
    if perturb == "shift_1mm":
        T = poses["peg"].copy()
        T[:3, 3] += [1.0, 0.0, 0.0]  # 1 mm along world x
        poses["peg"] = T
    elif perturb == "half_pixel":
        from dataclasses import replace

        c = np.asarray(camera.center_world) + 0.5 * camera.units_per_px * np.asarray(camera.screen_right)
        camera = replace(camera, center_world=tuple(c))
    elif perturb == "scale_2pct":
        from dataclasses import replace

        camera = replace(camera, units_per_px=camera.units_per_px * 1.02)
    else:  # the pose applied to a mesh re-centred on its centroid, as MuJoCo stores it
        from sketch2pose.cad.parts import make_part

        peg = problem.part("peg")
        m = peg.mesh.copy()
        m.apply_translation(-m.center_mass)
        parts = [problem.part("plate"), make_part("peg", m, "mm")]
    with Scene(parts, camera) as scene:
        d = LineRenderer(scene).draw(poses)
    assert skeleton_chamfer(d.lines, full) > 0.35 or skeleton_chamfer(d.visible, visible) > 0.20


@pytest.mark.parametrize("name", list_assemblies())
def test_bundled_assemblies_draw_in_view(name):
    a = load_assembly(name)
    cam = a.camera(128)
    drawings = draw_manual(a, cam)
    assert len(drawings) == len(a.parts)
    for k, d in enumerate(drawings):
        assert d.lines.any() and d.image.dtype == np.uint8 and set(np.unique(d.image)) <= {0, 255}
        for p in a.parts[: k + 1]:
            T = a.assembled[p.name]
            assert cam.in_view(p.mesh.vertices @ T[:3, :3].T + T[:3, 3], border_px=2).all(), p.name
    # a part moved by the task's range (30 % of the largest part) stays in view
    moved = a.parts[-1]
    T = a.assembled[moved.name] @ pose_from_euler([0.3 * a.size, 0, 0], [0, 0, 0])
    pts = moved.mesh.vertices @ T[:3, :3].T + T[:3, 3]
    assert cam.in_view(pts).all()


def test_hidden_switch_masks_and_sizes():
    a = load_assembly("plate_peg")
    for size in (64, 128, 224):
        with Scene(list(a.parts), a.camera(size)) as scene:
            r = LineRenderer(scene)
            d = r.draw(a.assembled, masks=True)
            assert d.image.shape == (size, size)
            assert d.hidden.any() and not (d.hidden & d.visible).any()
            no_hidden = r.draw(hidden=False)
            assert not no_hidden.hidden.any()
            np.testing.assert_array_equal(no_hidden.visible, d.visible)
            assert set(np.unique(d.masks)) == {-1, 0, 1}
            assert (np.isfinite(d.depth) == (d.masks >= 0)).mean() > 0.99
            only_base = r.draw(parts=["plate"], masks=True)
            assert set(np.unique(only_base.masks)) == {-1, 0}


def test_hidden_lines_are_dashed():
    a = load_assembly("plate_peg")
    style = LineStyle.for_image(224)
    with Scene(list(a.parts), a.camera(224)) as scene:
        d = LineRenderer(scene, style).draw(a.assembled)
        solid = LineRenderer(scene, LineStyle(dash_off_px=0.0)).draw(a.assembled)
    # dashes leave out about off / (on + off) of the hidden length
    ratio = d.hidden.sum() / solid.hidden.sum()
    assert 0.45 < ratio < 0.8


def test_nist_mesh_draws(tmp_path):
    import warnings

    from sketch2pose.cad.parts import MeshWarning
    from sketch2pose.geometry.camera import CameraSpec
    from tests.datasets import NIST

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        hole = load_part(NIST / "insertion" / "round_hole_16mm.obj", "m")
        peg = load_part(NIST / "insertion" / "round_peg_16mm_loose.obj", "m")
    T = np.eye(4)
    T[2, 3] = 0.004
    cam = CameraSpec.fit(np.concatenate([hole.mesh.vertices, peg.mesh.vertices + T[:3, 3]]), (224, 224))
    with Scene([hole, peg], cam) as s:
        d = LineRenderer(s).draw({"round_peg_16mm_loose": T})
    assert d.visible.any() and d.hidden.any()


def test_segments_are_cut_to_the_view_before_sampling():
    import numpy as np

    from sketch2pose.drawing.render import clip_to_view

    a = np.array([[10.0, 10.0, 0.0], [-1e12, 50.0, 0.0], [-1e9, -1e9, 0.0]])
    b = np.array([[20.0, 20.0, 1.0], [1e12, 50.0, 2.0], [-1e9 + 1, -1e9, 0.0]])
    ca, cb, p0, dp, kept = clip_to_view(a, b, np.zeros(3), np.array([14.0, 2e12, 1.0]), 100, 100)
    assert kept.tolist() == [0, 1]  # the segment far outside is dropped
    assert np.array_equal(ca[0], a[0]) and np.array_equal(cb[0], b[0])  # inside: untouched
    assert np.allclose(ca[1, :2], [-2.0, 50.0]) and np.allclose(cb[1, :2], [102.0, 50.0])
    assert np.isclose(dp[1], 104.0) and np.isclose(p0[1], 1e12 - 2.0)  # the dash phase moves with the cut


def test_a_tiny_pixel_size_draws_without_asking_for_billions_of_samples():
    import numpy as np
    import trimesh

    from sketch2pose.cad.parts import make_part
    from sketch2pose.drawing.render import LineRenderer
    from sketch2pose.drawing.scene import Scene
    from sketch2pose.geometry.camera import CameraSpec

    part = make_part("box", trimesh.creation.box((100.0, 60.0, 40.0)))
    with Scene([part], CameraSpec(units_per_px=1e-6, image_size=(64, 64), center_world=(50.0, 30.0, 20.0))) as scene:
        d = LineRenderer(scene).draw({"box": np.eye(4)})
    assert d.image.shape == (64, 64)  # a corner of the box, 1e8 px away from the others


def test_kept_depth_of_unmoved_parts_draws_as_a_fresh_renderer():
    """A renderer that keeps the placed parts' depth and lines between drawings (the solver's
    case: one part moves) draws exactly what a fresh renderer draws at the same poses."""
    a = load_assembly("table")
    truth = dict(a.assembled)
    moved = a.parts[-1].name
    rng = np.random.default_rng(0)
    with Scene(list(a.parts), a.camera(224)) as scene:
        kept = LineRenderer(scene)
        for _ in range(4):
            T = truth[moved].copy()
            T[:3, 3] += rng.normal(size=3) * 5.0
            d = kept.draw({**truth, moved: T})
            alone = kept.draw(parts=[moved])
            with Scene(list(a.parts), a.camera(224)) as fresh_scene:
                fresh = LineRenderer(fresh_scene).draw({**truth, moved: T})
                fresh_alone = LineRenderer(fresh_scene).draw(parts=[moved])
            assert np.array_equal(d.image, fresh.image)
            assert np.array_equal(d.depth, fresh.depth)
            assert np.array_equal(alone.image, fresh_alone.image)


def test_depth_read_in_a_box_is_the_full_depth_there():
    a = load_assembly("plate_peg")
    with Scene(list(a.parts), a.camera(224)) as scene:
        scene.set_poses(a.assembled)
        full = scene.render_depth()
        box = (40, 50, 170, 160)
        part = scene.render_depth(box)
    inside = np.zeros(full.shape, bool)
    inside[50:160, 40:170] = True
    assert np.isfinite(full[inside]).any()
    assert np.array_equal(part[inside], full[inside])
    assert np.isneginf(part[~inside]).all()


def test_stamp_max_gives_each_pixel_the_largest_label_covering_it():
    rng = np.random.default_rng(0)
    cols, rows = rng.uniform(-3, 40, 300), rng.uniform(-3, 30, 300)
    labels = rng.integers(1, 6, 300)
    for width in (1, 2, 3):
        want = np.zeros((30, 40), np.uint8)
        for k in range(1, 6):  # the per-label stamps, the larger label painted over the smaller
            want[stamp((30, 40), cols[labels == k], rows[labels == k], width)] = k
        assert np.array_equal(stamp_max((30, 40), cols, rows, labels, width), want)
