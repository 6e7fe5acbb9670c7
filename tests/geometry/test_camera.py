import json

import numpy as np
import pytest

from sketch2pose.errors import CameraError
from sketch2pose.geometry.camera import ISO_SCREEN_RIGHT, ISO_SCREEN_UP, ISO_VIEW_DIR, CameraSpec
from tests.datasets import FREECAD


def _spec():
    return json.loads((FREECAD / "problems" / "goal_00.json").read_text())["camera"]


def test_reads_problem_camera_and_maps_pixels():
    cam = CameraSpec.from_dict(_spec())
    c = np.asarray(cam.center_world)
    np.testing.assert_allclose(cam.project(c)[:2], [112, 112])
    p = c + 7.0 * np.asarray(cam.screen_right) + 3.5 * np.asarray(cam.screen_up) + 5 * np.asarray(cam.view_dir)
    np.testing.assert_allclose(cam.project(p), [112 + 10, 112 - 5, 5])
    assert CameraSpec.from_dict(cam.to_dict()) == cam


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"projection": "perspective"}, "valid choices: 'orthographic'"),
        ({"view_dir": [1, 0, 0]}, "orthogonal"),
        ({"view_dir": [1, 1, 1]}, "unit vector"),
        ({"view_dir": list(-ISO_VIEW_DIR)}, "left-handed"),
        ({"units_per_px": 0}, "units_per_px"),
        ({"units_per_px": "big"}, "units_per_px"),
        ({"image_size": [224]}, "image_size"),
        ({"image_size": [0, 224]}, "image_size"),
        ({"center_world": [0, 0]}, "center_world"),
    ],
)
def test_bad_camera_specs(change, message):
    spec = {**_spec(), **change}
    with pytest.raises(CameraError, match=message):
        CameraSpec.from_dict(spec)


def test_missing_keys_are_named():
    spec = _spec()
    del spec["units_per_px"], spec["center_world"]
    with pytest.raises(CameraError, match="lacks units_per_px, center_world"):
        CameraSpec.from_dict(spec)


def test_fit_and_resize_keep_the_view_box(rng):
    pts = rng.normal(size=(100, 3)) * 20
    cam = CameraSpec.fit(pts, (224, 224), margin=0.1)
    assert cam.in_view(pts).all()
    small = cam.resized(64)
    assert small.view_size == pytest.approx(cam.view_size)
    np.testing.assert_allclose(small.project(pts)[:, :2], cam.project(pts)[:, :2] * 64 / 224)
    assert np.allclose(cam.axes, [ISO_SCREEN_RIGHT, ISO_SCREEN_UP, ISO_VIEW_DIR])
