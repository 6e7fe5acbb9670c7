"""Reading an SB3 model zip without running code from it.

SB3's own `load` unpickles the zip's `data` entry (cloudpickle: the policy class, the spaces, the
schedules), so a crafted `model.zip` executes code when it is loaded. This reader takes only
  - `policy.pth` (and `policy.optimizer.pth` when asked): tensors, read with
    `torch.load(weights_only=True)`, which refuses anything but tensors and plain containers;
  - the plain JSON values of `data` (`num_timesteps`, `n_steps`, ...); every pickled value
    (a mapping holding ":serialized:") is dropped unread.
What the pickles described (network, spaces) is rebuilt from the `config.yaml` beside the model.
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sketch2pose.errors import ModelError

POLICY_ENTRY = "policy.pth"
OPTIMIZER_ENTRY = "policy.optimizer.pth"
DATA_ENTRY = "data"
# A shipped model is ~6 MB and the cap for shipping is 30 MB; anything far larger is not ours
# (or a zip bomb), and is refused before it is decompressed.
MAX_ENTRY_BYTES = 512 * 2**20


@dataclass(frozen=True)
class ModelZip:
    """What a model zip holds that is safe to read.

    Attributes:
        path: the zip.
        policy: the policy's state dict (name -> tensor).
        optimizer: the optimiser's state dict, or None when not asked for or absent.
        meta: the plain JSON values of the zip's `data` entry (pickled values left out).
    """

    path: Path
    policy: dict = field(repr=False)
    optimizer: dict | None = field(repr=False, default=None)
    meta: dict = field(default_factory=dict)

    @property
    def num_timesteps(self) -> int:
        """Reinforcement-learning steps the model was trained for (0 when the zip does not say)."""
        n = self.meta.get("num_timesteps", 0)
        return n if isinstance(n, int) and n >= 0 else 0


def _tensors(zf: zipfile.ZipFile, name: str, path: Path) -> dict:
    import pickle

    import torch

    try:
        obj = torch.load(io.BytesIO(zf.read(name)), map_location="cpu", weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, zipfile.BadZipFile, OSError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(
            f"model {path}: entry {name} is not a tensor file that loads with weights_only "
            f"(it may hold code, or be damaged): {first[:200]}"
        ) from None
    if not isinstance(obj, dict) or not all(isinstance(v, torch.Tensor) for v in obj.values()):
        if name == OPTIMIZER_ENTRY and isinstance(obj, dict):
            return obj  # an optimiser state: nested dicts of tensors and numbers
        raise ModelError(f"model {path}: entry {name} is not a state dict (name -> tensor)")
    return obj


def _plain(data: bytes) -> dict:
    try:
        raw = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
        return {}
    if not isinstance(raw, dict):
        return {}
    return {k: v for k, v in raw.items() if not (isinstance(v, dict) and ":serialized:" in v)}


def read_model_zip(path: str | Path, optimizer: bool = False) -> ModelZip:
    """Read the tensors and plain metadata of the model zip at `path`; ModelError when it is not one."""
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"model not found: {path} (expected a model.zip written by sketch2pose train)")
    try:
        with zipfile.ZipFile(path) as zf:
            sizes = {i.filename: i.file_size for i in zf.infolist()}
            if POLICY_ENTRY not in sizes:
                raise ModelError(f"model {path} holds no {POLICY_ENTRY}; expected a model.zip written by sketch2pose train")
            big = [n for n, s in sizes.items() if s > MAX_ENTRY_BYTES]
            if big:
                raise ModelError(
                    f"model {path}: entry {big[0]} unpacks to {sizes[big[0]] / 2**20:.0f} MiB, over the 512 MiB limit"
                )
            policy = _tensors(zf, POLICY_ENTRY, path)
            opt = _tensors(zf, OPTIMIZER_ENTRY, path) if optimizer and OPTIMIZER_ENTRY in sizes else None
            meta = _plain(zf.read(DATA_ENTRY)) if DATA_ENTRY in sizes else {}
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError, NotImplementedError) as exc:
        raise ModelError(
            f"model {path} is not a readable zip ({exc}); expected a model.zip written by sketch2pose train"
        ) from None
    return ModelZip(path, policy, opt, meta)


def load_state(module: Any, state: dict, path: Path, what: str = "policy") -> None:
    """`module.load_state_dict(state)` (strict); ModelError naming the mismatch when the shapes or names differ."""
    try:
        module.load_state_dict(state, strict=True)
    except (RuntimeError, KeyError, ValueError) as exc:
        first = str(exc).strip().splitlines()
        detail = "; ".join(line.strip() for line in first[:3])
        raise ModelError(
            f"model {path}: its {what} weights do not fit the network its config.yaml describes: {detail[:300]}"
        ) from None
