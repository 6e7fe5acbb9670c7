"""Model zips load without running code from them, and damaged ones give one-line errors."""

from __future__ import annotations

import base64
import io
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import pytest
import torch

from sketch2pose.agents.model_zip import read_model_zip
from sketch2pose.agents.models import DEFAULT_MODEL, load_agent
from sketch2pose.errors import ModelError


class _Touch:
    """Unpickling this creates a file: the stand-in for code a crafted zip would run."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _copy_agent(tmp_path: Path) -> Path:
    folder = tmp_path / "agent"
    folder.mkdir()
    shutil.copy2(DEFAULT_MODEL.parent / "config.yaml", folder / "config.yaml")
    return folder / "model.zip"


def _rewrite(src: Path, dst: Path, replace: dict[str, bytes]) -> None:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for name in zin.namelist():
            zout.writestr(name, replace.get(name, zin.read(name)))


def test_a_crafted_data_entry_is_never_unpickled(tmp_path):
    marker = tmp_path / "ran"
    model = _copy_agent(tmp_path)
    with zipfile.ZipFile(DEFAULT_MODEL) as z:
        data = json.loads(z.read("data"))
    payload = base64.b64encode(pickle.dumps(_Touch(marker))).decode()
    for key in ("policy_class", "observation_space", "action_space", "lr_schedule"):
        data[key] = {":type:": "<class 'object'>", ":serialized:": payload}
    _rewrite(DEFAULT_MODEL, model, {"data": json.dumps(data).encode()})
    saved = load_agent(model)
    assert not marker.exists()
    shipped = load_agent(DEFAULT_MODEL).model.policy.state_dict()
    assert all(torch.equal(v, shipped[k]) for k, v in saved.model.policy.state_dict().items())


def test_crafted_weights_are_refused_without_running(tmp_path):
    marker = tmp_path / "ran"
    model = _copy_agent(tmp_path)
    buf = io.BytesIO()
    torch.save({"weight": _Touch(marker)}, buf)
    _rewrite(DEFAULT_MODEL, model, {"policy.pth": buf.getvalue()})
    with pytest.raises(ModelError, match="weights_only") as exc:
        load_agent(model)
    assert not marker.exists()
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (b"", "not a readable zip"),
        (b"PK\x03\x04 not really", "not a readable zip"),
        (None, "not a readable zip"),  # truncated: the first half of the shipped zip
    ],
)
def test_damaged_zips_are_refused(tmp_path, content, match):
    model = _copy_agent(tmp_path)
    data = DEFAULT_MODEL.read_bytes()
    model.write_bytes(data[: len(data) // 2] if content is None else content)
    with pytest.raises(ModelError, match=match):
        load_agent(model)


def test_a_zip_without_weights_or_with_other_shapes_is_refused(tmp_path):
    model = _copy_agent(tmp_path)
    with zipfile.ZipFile(model, "w") as z:
        z.writestr("data", "{}")
    with pytest.raises(ModelError, match="holds no policy.pth"):
        read_model_zip(model)
    buf = io.BytesIO()
    torch.save({"features_extractor.cnn.0.weight": torch.zeros(3)}, buf)
    _rewrite(DEFAULT_MODEL, model, {"policy.pth": buf.getvalue()})
    with pytest.raises(ModelError, match="do not fit the network"):
        load_agent(model)


def test_the_config_beside_the_model_is_checked(tmp_path):
    model = _copy_agent(tmp_path)
    shutil.copy2(DEFAULT_MODEL, model)
    (model.parent / "config.yaml").write_text("algo: a2c\n")
    with pytest.raises(ModelError, match="recurrent_ppo, ppo, dqn"):
        load_agent(model)
    (model.parent / "config.yaml").unlink()
    with pytest.raises(ModelError, match="no config.yaml"):
        load_agent(model)


def test_the_shipped_agent_loads_for_inference_only():
    saved = load_agent(DEFAULT_MODEL)
    assert saved.model.recurrent and saved.model.policy.optimizer is None
    assert read_model_zip(DEFAULT_MODEL).meta["n_steps"] == 200
