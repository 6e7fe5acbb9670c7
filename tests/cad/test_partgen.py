import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from sketch2pose.cad.partgen import FAMILIES, MATES, random_pair, random_part
from sketch2pose.geometry.poses import transform_points


def test_seeded_and_deterministic():
    a = random_pair(np.random.default_rng(7))
    b = random_pair(np.random.default_rng(7))
    np.testing.assert_array_equal(a[1].mesh.vertices, b[1].mesh.vertices)
    np.testing.assert_array_equal(a[3], b[3])
    c = random_pair(np.random.default_rng(8))
    same = a[1].mesh.vertices.shape == c[1].mesh.vertices.shape and np.allclose(a[1].mesh.vertices, c[1].mesh.vertices)
    assert not same  # another seed, another part


def _assert_symmetry_holds(part) -> None:
    """Each declared symmetry maps the surface onto itself (99 % of samples within 2 % of the size)."""
    tree = cKDTree(part.mesh.sample(20000, seed=1))
    pts = part.mesh.sample(500, seed=0)
    for S in part.symmetry.transforms(continuous_steps=8)[1:]:
        assert np.percentile(tree.query(transform_points(S, pts))[0], 99) < 0.02 * part.size


@pytest.mark.parametrize("family", FAMILIES)
def test_families_are_solids_with_true_symmetries(family):
    rng = np.random.default_rng(3)
    for _ in range(3):
        p = random_part(rng, family)
        assert p.mesh.is_watertight and p.mesh.volume > 0
        _assert_symmetry_holds(p)


def test_pairs_touch_and_do_not_fly_apart():
    rng = np.random.default_rng(0)
    for _ in range(10):
        base, moved, Tb, Tm = random_pair(rng)
        mb = base.mesh.copy()
        mb.apply_transform(Tb)
        pts = transform_points(Tm, moved.mesh.sample(3000, seed=0))
        gap = mb.nearest.on_surface(pts)[1].min()
        assert gap < 0.01 * base.size  # the moved part touches the base (rests on it or sits in a hole)


def _pool_digest(mates=None) -> str:
    import hashlib

    h = hashlib.sha1()
    for i in range(12):
        pair = random_pair(np.random.default_rng([0, i])) if mates is None else random_pair(np.random.default_rng([0, i]), mates)
        for a in (pair[0].mesh.vertices, pair[1].mesh.vertices, pair[2], pair[3]):
            h.update(np.round(np.asarray(a, float), 6).tobytes())
    return h.hexdigest()


def test_default_mates_keep_the_pool_the_shipped_agents_trained_on():
    # the digest of the first 12 pairs of pool 0 before the slot and under mates existed
    assert _pool_digest() == "f177401cb4adfb564451386694508c4947d7a7a1"
    assert _pool_digest(("top", "hole")) == _pool_digest()


@pytest.mark.parametrize("mate", MATES)
def test_each_mate_touches_without_overlap_and_keeps_its_symmetry(mate):
    rng = np.random.default_rng(5)
    for _ in range(4):
        base, moved, Tb, Tm = random_pair(rng, (mate,))
        mb, mm = base.mesh.copy(), moved.mesh.copy()
        mb.apply_transform(Tb)
        mm.apply_transform(Tm)
        gap = mb.nearest.on_surface(mm.sample(3000, seed=0))[1].min()
        assert gap < 0.01 * base.size
        overlap = trimesh.boolean.intersection([mb, mm], engine="manifold")
        assert overlap.volume < 0.01 * mm.volume  # fits: sits in, on or through the base, not inside it
        _assert_symmetry_holds(moved)


def test_under_pins_sit_below_the_base_and_slots_hide_the_slider():
    rng = np.random.default_rng(1)
    base, moved, Tb, Tm = random_pair(rng, ("under",))
    assert transform_points(Tm, moved.mesh.vertices)[:, 2].min() < transform_points(Tb, base.mesh.vertices)[:, 2].min() - 1.0
    base, moved, Tb, Tm = random_pair(rng, ("slot",))
    zb = transform_points(Tb, base.mesh.vertices)[:, 2]
    zm = transform_points(Tm, moved.mesh.vertices)[:, 2]
    assert zm.min() > zb.min() and zm.min() < zb.max()  # the slider's foot lies inside the rail


def test_unknown_mate_lists_the_valid_ones():
    with pytest.raises(ValueError, match="slot"):
        random_pair(np.random.default_rng(0), ("dovetail",))
