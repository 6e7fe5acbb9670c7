import numpy as np
import pytest

from sketch2pose.errors import ProblemError
from sketch2pose.symmetry import Symmetry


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
    with pytest.raises(ProblemError, match="unknown symmetry keys"):
        Symmetry.from_dict({"kind": "nfold", "n": 2, "order": 3})
    assert Symmetry.from_dict(Symmetry("nfold", n=4).to_dict()) == Symmetry("nfold", n=4)


def test_detected_symmetry_agrees_with_the_declared_ones():
    from sketch2pose.library import list_assemblies, load_assembly
    from sketch2pose.symmetry import detect_symmetry

    agree = total = 0
    for name in list_assemblies():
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
