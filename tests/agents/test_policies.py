"""The shared-weight CNN over the goal and current drawings."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gymnasium import spaces

from sketch2pose.agents.policies import SiameseCnn
from sketch2pose.errors import Sketch2PoseError


def _space(diff: bool = False) -> spaces.Dict:
    img = spaces.Box(0, 255, (2, 64, 64), np.uint8)
    return spaces.Dict({"goal": img, "current": img, **({"diff": img} if diff else {})})


@pytest.mark.parametrize("fuse_after", [1, 2, 3])
@pytest.mark.parametrize("diff", [False, True])
def test_every_fusion_point_gives_features_of_the_asked_size(fuse_after, diff):
    net = SiameseCnn(_space(diff), width=8, features_dim=32, fuse_after=fuse_after)
    x = {k: torch.rand(3, 2, 64, 64) for k in _space(diff).spaces}
    out = net(x)
    assert out.shape == (3, 32)
    assert torch.all(out.abs() <= 1.0)  # tanh features


def test_both_drawings_pass_the_same_weights():
    net = SiameseCnn(_space(), width=8, features_dim=32, fuse_after=2)
    seen = {}
    net.fuse.register_forward_hook(lambda _m, args, _out: seen.update(maps=args[0]))
    x = torch.rand(1, 2, 64, 64)
    net({"goal": x, "current": x})
    fg, fc, diff = seen["maps"].chunk(3, dim=1)
    # one trunk for both: the same drawing gives the same maps and a zero difference
    assert torch.allclose(fg, fc, atol=1e-6) and float(diff.abs().max()) < 1e-6
    assert float(fg.abs().max()) > 0
    y = torch.rand(1, 2, 64, 64)
    assert not torch.allclose(net({"goal": x, "current": y}), net({"goal": y, "current": x}))


def test_late_fusion_keeps_the_shipped_models_layout():
    # fuse_after 3 is the layout every model shipped so far was saved with
    keys = list(SiameseCnn(_space(), width=8, features_dim=32).state_dict())
    assert keys[:6] == [f"trunk.{i}.{w}" for i in (0, 2, 4) for w in ("weight", "bias")]
    assert keys[6:10] == [f"fuse.{i}.{w}" for i in (0, 2) for w in ("weight", "bias")]


def test_a_bad_fusion_point_is_explained():
    with pytest.raises(Sketch2PoseError, match=r"fuse_after must be one of \(1, 2, 3\)"):
        SiameseCnn(_space(), fuse_after=4)
