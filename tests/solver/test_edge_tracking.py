import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sketch2pose.cad.library import load_assembly
from sketch2pose.drawing.render import LineRenderer
from sketch2pose.drawing.scene import Scene
from sketch2pose.drawing.sketch import load_sketch
from sketch2pose.geometry.poses import pose_about_centre, pose_errors
from sketch2pose.solver.edge_tracking import EdgeTracker
from sketch2pose.solver.scoring import Scorer


@pytest.fixture(scope="module")
def step():
    """plate_peg at 224 px: the plate placed, the peg's goal drawn by our renderer."""
    a = load_assembly("plate_peg")
    cam = a.camera(224)
    base, moved = a.parts[0], a.parts[-1]
    scene = Scene(list(a.parts), cam)
    scene.set_poses(a.assembled)
    sketch = load_sketch(LineRenderer(scene).draw(a.assembled).image)
    yield scene, cam, base, moved, a.assembled, sketch
    scene.close()


def _start(part, T_true, cam, rot_deg, shift_px, seed):
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    R = Rotation.from_rotvec(np.radians(rot_deg) * axis / np.linalg.norm(axis)).as_matrix()
    c = T_true[:3, :3] @ part.centre + T_true[:3, 3]
    d = rng.normal(size=2)
    d = shift_px * cam.units_per_px * d / np.linalg.norm(d)
    return pose_about_centre(
        part.centre, R @ T_true[:3, :3], c + d[0] * np.asarray(cam.screen_right) + d[1] * np.asarray(cam.screen_up)
    )


def test_tracking_recovers_a_perturbed_pose_in_a_few_drawings(step):
    scene, cam, base, part, truth, sketch = step
    for seed in range(3):
        scorer = Scorer(scene, [base.name], part.name, sketch.lines, sketch.raw)
        T0 = _start(part, truth[part.name], cam, 4.0, 3.0, seed)
        res = EdgeTracker(scorer, part, cam).track(T0, iterations=12)
        e0 = pose_errors(T0, truth[part.name], part.mesh.vertices, symmetry=part.symmetry, units_per_px=cam.units_per_px)
        e = pose_errors(res.T, truth[part.name], part.mesh.vertices, symmetry=part.symmetry, units_per_px=cam.units_per_px)
        # MSPD: the symmetry-aware image displacement [px]; a peg 40 px long hides a degree in 0.35 px.
        assert e.mspd_px < 0.15 * e0.mspd_px and e.rotation_deg < 1.5, seed
        assert e.translation_in_plane < 0.3 * cam.units_per_px, seed
        assert res.renders == scorer.renders <= 12
        assert res.distance == pytest.approx(scorer(res.T))


def test_tracking_never_ends_worse_than_it_started(step):
    scene, cam, base, part, truth, sketch = step
    scorer = Scorer(scene, [base.name], part.name, sketch.lines, sketch.raw)
    for seed in range(3):
        T0 = _start(part, truth[part.name], cam, 25.0, 15.0, seed)  # far outside the basin
        d0 = scorer(T0)
        res = EdgeTracker(scorer, part, cam).track(T0, iterations=6)
        assert res.distance <= d0 + 1e-12


def testprojection_jacobian_matches_finite_differences(step):
    scene, cam, base, part, truth, sketch = step
    tracker = EdgeTracker(Scorer(scene, [base.name], part.name, sketch.lines, sketch.raw), part, cam)
    T = _start(part, truth[part.name], cam, 2.0, 1.0, 7)
    pts = tracker.samples(T)[::50]
    X = pts @ T[:3, :3].T + T[:3, 3]
    J = tracker.projection_jacobian(X, T)
    h = 1e-5
    for k in range(5):
        x = np.zeros(5)
        x[k] = h
        Tp, Tm = tracker.moved(T, x), tracker.moved(T, -x)
        num = (cam.project(pts @ Tp[:3, :3].T + Tp[:3, 3]) - cam.project(pts @ Tm[:3, :3].T + Tm[:3, 3]))[:, :2] / (2 * h)
        assert np.allclose(num, J[:, :, k], atol=1e-4), k
