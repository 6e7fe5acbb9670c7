"""The video: composited frames equal full renders pixel for pixel; frames in order; errors and closing."""

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from robot_sim.arm import Cell, metric_part
from robot_sim.errors import RobotError
from robot_sim.layout import choose_assembly_frame, start_poses
from robot_sim.video import Video, scene_is_opaque
from sketch2pose.cad.library import load_assembly

SIZE = (160, 120)


@pytest.fixture(scope="module")
def cell():
    a = load_assembly("plate_peg")
    parts = [metric_part(p) for p in a.parts]
    T_ap = {}
    for p in parts:
        T = a.assembled[p.name].copy()
        T[:3, 3] *= p.to_m
        T_ap[p.name] = T
    frame = choose_assembly_frame([p.mesh for p in parts], [T_ap[p.name] for p in parts])
    T_wt = {n: frame.T_world_assembly @ T for n, T in T_ap.items()}
    return Cell(parts, start_poses({p.name: p.mesh for p in parts}, T_wt, np.random.default_rng(0)))


def _states(cell, n=4):
    """Arm configurations and a moved part, one after the other."""
    rng = np.random.default_rng(5)
    q0 = cell.q
    for _ in range(n):
        cell.set_q(q0 + rng.uniform(-0.6, 0.6, 6))
        T = cell.part_pose("peg")
        T[:3, 3] += rng.uniform(-0.05, 0.05, 3) + [0.0, 0.0, 0.06]
        cell.set_part_pose("peg", T)
        yield
    cell.reset()


def test_composited_frames_equal_full_renders(cell, tmp_path):
    assert scene_is_opaque(cell.model)
    fast = Video(cell.model, tmp_path / "fast.mp4", SIZE, 25, "overview")
    full = Video(cell.model, tmp_path / "full.mp4", SIZE, 25, "overview", composite=False)
    cam = cell.model.camera("overview").id
    try:
        assert fast.composite and not full.composite
        for _ in _states(cell):
            a, b = fast.render(cell.data), full.render(cell.data)
            assert a.shape == (SIZE[1], SIZE[0], 3) and a.dtype == np.uint8
            assert np.array_equal(a, b)
            assert (a != a[0, 0]).any(axis=2).mean() > 0.3  # not a blank image
        # The background follows a moved camera.
        key = fast.bg_key.copy()
        cell.model.cam_pos[cam] += [0.1, 0.0, 0.05]
        mujoco.mj_forward(cell.model, cell.data)
        assert np.array_equal(fast.render(cell.data), full.render(cell.data))
        assert not np.array_equal(fast.bg_key, key)
    finally:
        cell.model.cam_pos[cam] -= [0.1, 0.0, 0.05]
        mujoco.mj_forward(cell.model, cell.data)
        fast.close()
        full.close()


def test_frames_are_written_in_order(cell, tmp_path):
    v = Video(cell.model, tmp_path / "v.mp4", SIZE, 10, "overview")
    expected = []
    for _ in _states(cell, 6):
        expected.append(v.render(cell.data))
        v.frame(cell.data)
    v.close()
    v.close()  # closing twice is harmless
    assert v.frames == 6
    with pytest.raises(RobotError, match="closed"):
        v.frame(cell.data)
    with imageio.get_reader(str(tmp_path / "v.mp4")) as reader:
        assert reader.count_frames() == 6
        frames = [reader.get_data(k) for k in range(6)]
    # H.264 is lossy: each decoded frame is nearest to the frame rendered at its place.
    for k, f in enumerate(frames):
        err = [np.abs(f.astype(float) - e).mean() for e in expected]
        assert int(np.argmin(err)) == k and err[k] < 3.0


def test_a_transparent_geom_turns_compositing_off(cell, tmp_path):
    model = cell.model
    g = cell.part_geom["plate"]
    model.geom_rgba[g, 3] = 0.5
    try:
        assert not scene_is_opaque(model)
        v = Video(model, tmp_path / "t.mp4", SIZE, 10, "overview")
        assert not v.composite
        assert v.render(cell.data).shape == (SIZE[1], SIZE[0], 3)
        v.close()
    finally:
        model.geom_rgba[g, 3] = 1.0


def test_unknown_camera_is_named(cell, tmp_path):
    with pytest.raises(RobotError, match="no camera 'nope'"):
        Video(cell.model, tmp_path / "x.mp4", SIZE, 10, "nope")
