import numpy as np
import pytest

from sketch2pose.errors import ProblemError
from sketch2pose.geometry.symmetry import Symmetry


def test_transforms_are_a_group_about_the_axis():
    s = Symmetry("nfold", (0, 0, 2), (1, 0, 0), 3)
    S = s.transforms()
    assert S.shape == (3, 4, 4)
    np.testing.assert_allclose(S[0], np.eye(4), atol=1e-12)
    np.testing.assert_allclose(S[1] @ S[1] @ S[1], np.eye(4), atol=1e-9)
    np.testing.assert_allclose(S[1][:3, :3] @ [1, 0, 0] + S[1][:3, 3], [1, 0, 0], atol=1e-12)


def test_continuous_and_none():
    assert Symmetry().transforms().shape == (1, 4, 4)
    assert Symmetry("continuous").transforms(continuous_steps=36).shape == (36, 4, 4)


def test_bad_symmetry_lists_choices():
    with pytest.raises(ProblemError, match="valid choices: 'none', 'nfold', 'continuous'"):
        Symmetry("mirror")
    with pytest.raises(ProblemError, match="n >= 2"):
        Symmetry("nfold", n=1)
    with pytest.raises(ProblemError, match="symmetry: unknown keys"):
        Symmetry.from_dict({"kind": "nfold", "n": 2, "order": 3})
    assert Symmetry.from_dict(Symmetry("nfold", n=4).to_dict()) == Symmetry("nfold", n=4)


def _detected_symmetries_agree(names: list[str]) -> None:
    from sketch2pose.cad.library import load_assembly
    from sketch2pose.geometry.symmetry import detect_symmetry

    agree = total = 0
    for name in names:
        for part in load_assembly(name).parts:
            d = detect_symmetry(part.mesh)
            total += 1
            agree += (d.kind, d.n) == (part.symmetry.kind, part.symmetry.n)
            if part.symmetry.kind == "continuous":
                assert d.kind == "continuous", part.name
            if d.kind != "none":  # whatever it finds must really map the part onto itself
                S = d.transforms(continuous_steps=7)[1]
                v = part.mesh.vertices @ S[:3, :3].T + S[:3, 3]
                _, dist, _ = part.mesh.nearest.on_surface(v[:: max(1, len(v) // 300)])
                assert dist.max() < 0.02 * part.size, part.name
    assert agree >= 0.8 * total


def test_detected_symmetry_agrees_with_the_declared_ones_on_four_assemblies():
    # continuous (peg, pulley, axle), 2-fold (plate), 5- and 6-fold (knob, stud, nut, bolt)
    _detected_symmetries_agree(["plate_peg", "pulley_axle", "knob_stud", "nut_bolt"])


@pytest.mark.slow  # 105 s: every bundled part
def test_detected_symmetry_agrees_with_the_declared_ones():
    from sketch2pose.cad.library import list_assemblies

    _detected_symmetries_agree(list_assemblies())


def test_nearest_equivalent_pose_undoes_a_turn_about_the_symmetry_axis():
    from scipy.spatial.transform import Rotation

    from sketch2pose.geometry.symmetry import Symmetry, nearest_equivalent_pose

    sym = Symmetry(kind="continuous", axis=(0.0, 0.0, 1.0), origin=(1.0, 2.0, 0.0))
    turn = np.eye(4)
    turn[:3, :3] = Rotation.from_euler("z", 150, degrees=True).as_matrix()
    turn[:3, 3] = np.array([1.0, 2.0, 0.0]) - turn[:3, :3] @ np.array([1.0, 2.0, 0.0])  # about the axis
    T = np.eye(4)
    T[:3, 3] = [10.0, 0.0, 5.0]
    out = nearest_equivalent_pose(T @ turn, sym)
    assert np.allclose(out, T, atol=1e-2)
    # Four-fold: only multiples of 90 deg are equivalent, so 100 deg comes back to 10 deg.
    sym4 = Symmetry(kind="nfold", axis=(0.0, 0.0, 1.0), n=4)
    T4 = np.eye(4)
    T4[:3, :3] = Rotation.from_euler("z", 100, degrees=True).as_matrix()
    got = Rotation.from_matrix(nearest_equivalent_pose(T4, sym4)[:3, :3]).as_euler("xyz", degrees=True)[2]
    assert abs(got - 10.0) < 1e-6


def test_surface_distance_is_exact():
    """SurfaceDistance (k-d tree candidates) equals the distance to the nearest of all triangles,
    on a mesh with long thin triangles (a cylinder's sides) as well as small ones (a sphere), and
    its bounds-first decisions are those of the exact distances."""
    import trimesh

    from sketch2pose.geometry.symmetry import SurfaceDistance

    mesh = trimesh.util.concatenate(
        [trimesh.creation.cylinder(radius=2.0, height=30.0, sections=80), trimesh.creation.icosphere(2, radius=3.0)]
    )
    mesh.apply_translation([0.0, 0.0, 20.0])
    rng = np.random.default_rng(0)
    near = mesh.sample(200, seed=1) + rng.normal(scale=0.3, size=(200, 3))  # the symmetry tests' case
    far = mesh.bounds[0] - 10.0 + rng.random((100, 3)) * (mesh.extents + 20.0)
    groups = [near, near[:, [1, 0, 2]] + [0.0, 0.0, 1.0], far]
    _, want, _ = trimesh.proximity.closest_point_naive(mesh, np.concatenate(groups))
    sd = SurfaceDistance(mesh)
    np.testing.assert_allclose(sd(np.concatenate(groups)), want, rtol=1e-12, atol=1e-12)
    for pts, d in zip(groups, np.split(want, np.cumsum([len(g) for g in groups])[:-1])):
        for mean_below, p99_below in ((0.1, 0.3), (0.3, 0.9), (1.0, 3.0), (10.0, 30.0)):
            assert sd.maps(pts, mean_below, p99_below) == bool(d.mean() < mean_below and np.percentile(d, 99) < p99_below)
