"""Checkpoints: finding the last one that reads, and continuing a run from it without unpickling.

See docs/training.md, "Stopping and resuming", for what a checkpoint holds and why the resumed
PPO / RecurrentPPO run is bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from sketch2pose.agents.model_zip import read_model_zip
from sketch2pose.errors import Sketch2PoseError


def resume_from(model, checkpoint: Path, total_timesteps: int | None = None) -> dict:
    """Continue `model` (built from the run's config) from a checkpoint zip without unpickling it:
    weights and optimiser state through SB3's `set_parameters` (weights_only), the step count
    from the zip's plain metadata (`sketch2pose.agents.model_zip`).

    A checkpoint written by `sketch2pose.training.callbacks` (at a rollout's start) also holds the training state SB3
    does not save (entries `resume_state.json` and `resume_state.npz`: the random generators, the
    update count, the next evaluation and, for PPO and RecurrentPPO, every action the training
    environments took, their last observations, episode starts and LSTM states). The rebuilt
    environments, reset with the run's seed, take those actions again (environment steps only)
    and so reach the state they had at the checkpoint: the run continues as an uninterrupted one
    would (no replay when `total_timesteps` leaves no step to train). When the replay does not
    reach the saved observations (the environment changed), or the checkpoint holds no such
    state (DQN: its replay buffer is not saved; a checkpoint of an older version), the
    environments start afresh, not bit-identical to an uninterrupted run, and it says so.
    Returns what the callbacks continue from ({} when nothing)."""
    import io
    import random
    import zipfile
    from collections import deque

    import numpy as np
    import torch

    saved = read_model_zip(checkpoint)
    try:
        model.set_parameters(str(checkpoint), exact_match=True, device=model.device)
    except (RuntimeError, ValueError, KeyError) as exc:
        raise Sketch2PoseError(f"checkpoint {checkpoint} does not fit this run's network (config changed?): {exc}") from None
    model.num_timesteps = saved.num_timesteps
    try:
        with zipfile.ZipFile(checkpoint) as zf:
            if "resume_state.json" not in zf.namelist():
                print(f"{checkpoint} holds no training state: fresh environments, not bit-identical to an uninterrupted run")
                return {}
            state = json.loads(zf.read("resume_state.json"))
            with np.load(io.BytesIO(zf.read("resume_state.npz")), allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, KeyError, OSError, ValueError) as exc:
        raise Sketch2PoseError(f"checkpoint {checkpoint}: its training state does not read ({exc})") from None
    model._n_updates = state["n_updates"]
    resumed = {"next_eval": state["next_eval"]}
    if not state["environments"]:
        print(
            f"{checkpoint}: {type(model).__name__} resumes with fresh environments and an empty replay buffer "
            "(not bit-identical to an uninterrupted run)"
        )
    elif total_timesteps is None or total_timesteps > model.num_timesteps:
        env, actions = model.get_env(), arrays["actions"]
        print(f"replaying the {len(actions)} recorded steps of the {env.num_envs} training environments")
        model.ep_info_buffer = deque(maxlen=model._stats_window_size)
        model.ep_success_buffer = deque(maxlen=model._stats_window_size)
        obs, dones = env.reset(), np.ones(env.num_envs, bool)
        for a in actions:
            obs, _, dones, infos = env.step(a)
            model._update_info_buffer(infos, dones)
        if isinstance(obs, dict):
            same = all(np.array_equal(obs[k], arrays[f"last_obs_{k}"]) for k in obs)
        else:
            same = np.array_equal(obs, arrays["last_obs"])
        if same and np.array_equal(dones, arrays["episode_starts"]):
            model._last_obs, model._last_episode_starts = obs, arrays["episode_starts"]
            if "lstm_pi_h" in arrays:
                from sb3_contrib.common.recurrent.type_aliases import RNNStates

                t = {k: torch.as_tensor(arrays[f"lstm_{k}"], device=model.device) for k in ("pi_h", "pi_c", "vf_h", "vf_c")}
                model._last_lstm_states = RNNStates((t["pi_h"], t["pi_c"]), (t["vf_h"], t["vf_c"]))
        else:
            print(
                "the replayed environments do not reach the checkpoint's observations (the environment changed?): "
                "fresh environments, not bit-identical to an uninterrupted run"
            )
            model._last_obs = None  # learn() resets them
        resumed["actions"] = list(actions)
    random.setstate((state["random"][0], tuple(state["random"][1]), state["random"][2]))
    np.random.set_state((state["numpy"][0], arrays["numpy_rng"], *state["numpy"][1:]))
    torch.set_rng_state(torch.from_numpy(arrays["torch_rng"]))
    cuda = [torch.from_numpy(arrays[k]) for k in sorted(arrays) if k.startswith("cuda_rng_")]
    if cuda and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(cuda)
    return resumed


def latest_checkpoint(folder: Path) -> Path | None:
    """The highest-step checkpoint that reads whole; any above it that does not (cut short by a
    version that wrote in place, a damaged disk) is named and skipped."""
    import zipfile

    def steps(f: Path) -> int:
        return int(re.fullmatch(r"model_(\d+)_steps\.zip", f.name)[1])

    ckpts = sorted((f for f in folder.glob("model_*_steps.zip") if re.fullmatch(r"model_\d+_steps\.zip", f.name)), key=steps)
    for ckpt in reversed(ckpts):
        try:
            read_model_zip(ckpt, optimizer=True)
            with zipfile.ZipFile(ckpt) as zf:
                bad = zf.testzip()
        except (Sketch2PoseError, zipfile.BadZipFile, OSError, EOFError) as exc:
            bad = str(exc)
        if bad is None:
            return ckpt
        print(f"skipping checkpoint {ckpt}: it does not read ({bad}); trying the one before")
    return None
