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
