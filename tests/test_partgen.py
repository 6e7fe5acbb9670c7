import numpy as np
import pytest
from scipy.spatial import cKDTree

from sketch2pose.partgen import FAMILIES, random_pair, random_part
from sketch2pose.poses import transform_points


def test_seeded_and_deterministic():
    a = random_pair(np.random.default_rng(7))
    b = random_pair(np.random.default_rng(7))
    np.testing.assert_array_equal(a[1].mesh.vertices, b[1].mesh.vertices)
    np.testing.assert_array_equal(a[3], b[3])
    c = random_pair(np.random.default_rng(8))
    same = a[1].mesh.vertices.shape == c[1].mesh.vertices.shape and np.allclose(a[1].mesh.vertices, c[1].mesh.vertices)
    assert not same  # another seed, another part


@pytest.mark.parametrize("family", FAMILIES)
def test_families_are_solids_with_true_symmetries(family):
    rng = np.random.default_rng(3)
    for _ in range(3):
        p = random_part(rng, family)
        assert p.mesh.is_watertight and p.mesh.volume > 0
        tree = cKDTree(p.mesh.sample(20000, seed=1))
        pts = p.mesh.sample(500, seed=0)
        for S in p.symmetry.transforms(continuous_steps=8)[1:]:
            assert np.percentile(tree.query(transform_points(S, pts))[0], 99) < 0.02 * p.size


def test_pairs_touch_and_do_not_fly_apart():
    rng = np.random.default_rng(0)
    for _ in range(10):
        base, moved, Tb, Tm = random_pair(rng)
        mb = base.mesh.copy()
        mb.apply_transform(Tb)
        pts = transform_points(Tm, moved.mesh.sample(3000, seed=0))
        gap = mb.nearest.on_surface(pts)[1].min()
        assert gap < 0.01 * base.size  # the moved part touches the base (rests on it or sits in a hole)
