"""The step camera fit: scale, centre and roll of a drawing from the base part's lines."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from sketch2pose.drawing.camera_fit import fit_camera, rolled
from sketch2pose.drawing.sketch import load_sketch
from sketch2pose.problem import load_problem
from tests.datasets import FREECAD

TRUE_UPP = 0.7  # the FreeCAD sample's mm per px


@pytest.fixture(scope="module")
def problem():
    return load_problem(FREECAD / "problems" / "goal_00.json")


def _page(angle_deg: float = 0.0) -> np.ndarray:
    """goal_00 on a 540 x 600 page, turned clockwise by angle_deg about its centre."""
    a = cv2.imread(str(FREECAD / "sketches" / "goal_00.png"), cv2.IMREAD_GRAYSCALE)
    page = np.full((600, 540), 255, np.uint8)
    page[150:374, 170:394] = a
    if angle_deg:
        m = cv2.getRotationMatrix2D((282.0, 262.0), -angle_deg, 1.0)
        page = cv2.warpAffine(page, m, (540, 600), flags=cv2.INTER_LINEAR, borderValue=255)
    return page


def test_scale_and_centre_are_fitted_within_a_percent(problem):
    true = problem.camera
    fit = fit_camera(problem.parts, problem.known, true, problem.load_sketch(0).lines)
    assert abs(fit.camera.units_per_px / TRUE_UPP - 1) < 0.01
    col, row, _ = fit.camera.project(np.asarray(true.center_world)[None])[0]
    assert np.hypot(col - 112, row - 112) < 1.0 and abs(fit.roll_deg) < 0.5


def test_a_drawing_on_a_larger_page_and_turned_is_fitted(problem):
    """The whole 540 x 600 page as the sketch (no crop), turned 2 deg as a skewed scan."""
    guess = replace(problem.camera, image_size=(540, 600))
    fit = fit_camera(problem.parts, problem.known, guess, load_sketch(_page(2.0)).lines)
    assert abs(fit.camera.units_per_px / TRUE_UPP - 1) < 0.01
    assert fit.roll_deg == pytest.approx(2.0, abs=0.5)
    col, row, _ = fit.camera.project(np.asarray(problem.camera.center_world)[None])[0]
    assert np.hypot(col - 282, row - 262) < 2.0


def test_a_given_scale_is_kept(problem):
    guess = replace(problem.camera, image_size=(540, 600), units_per_px=0.75)
    fit = fit_camera(problem.parts, problem.known, guess, load_sketch(_page()).lines, fixed_scale=True)
    assert fit.camera.units_per_px == 0.75


def test_rolled_turns_the_screen_axes_about_view_dir(problem):
    cam = rolled(problem.camera, 3.0)
    assert np.allclose(cam.view_dir, problem.camera.view_dir)
    assert np.degrees(np.arccos(np.dot(cam.screen_right, problem.camera.screen_right))) == pytest.approx(3.0)
