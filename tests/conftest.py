import os
import warnings

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np
import pytest

import sketch2pose  # noqa: F401  (sets the GL backend before mujoco loads)


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture(autouse=True)
def _quiet_mesh_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        yield
