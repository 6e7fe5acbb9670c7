import os
import warnings

os.environ.setdefault("MUJOCO_GL", "osmesa")
# One thread each for torch's BLAS and Mesa's llvmpipe: two xdist workers that each spread over
# both cores oversubscribe the machine (the default run took 8.1 min with them, 4.6 min without).
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("LP_NUM_THREADS", "1")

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


@pytest.fixture(scope="session")
def ray_cluster():
    """One embedded two-CPU Ray cluster for the tests of this process (each start costs ~6 s);
    a `Pool` entered while it is up uses it and leaves it up."""
    from sketch2pose.distributed import Pool

    pool = Pool(workers=2).__enter__()
    yield pool
    pool.__exit__(None, None, None)
