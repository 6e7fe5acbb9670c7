import os
import warnings
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np
import pytest

import sketch2pose  # noqa: F401  (sets the GL backend before mujoco loads)

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
if not SHARED.is_dir():
    SHARED = Path(os.environ.get("SKETCH2POSE_SHARED", "../shared")).resolve()
FREECAD = SHARED / "data" / "freecad_sample"
NIST = SHARED / "data" / "nist_factory"


def need(path: Path) -> Path:
    if not path.exists():
        pytest.skip(f"shared data not found at {path}")
    return path


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture(autouse=True)
def _quiet_mesh_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        yield
