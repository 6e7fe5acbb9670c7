"""`sketch2pose train CONFIG`: one readable training entry for every agent.

The YAML config names the algorithm ("recurrent_ppo", "ppo", "dqn"), the environment settings
(`EnvConfig`), the network, the algorithm's hyperparameters, an optional warm start (`BCConfig`),
checkpoints and evaluation. The run folder holds the config, TensorBoard scalars (SB3's rollout/
and train/, plus charts/ and eval/), checkpoints, `log.jsonl` (one line per evaluation) and the
final `model.zip`. A run stopped midway resumes from its last checkpoint with --resume.
"""

from __future__ import annotations

import json
import logging
import os
import re
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from sketch2pose import schema
from sketch2pose.agents.model_zip import read_model_zip
from sketch2pose.agents.models import ALGOS, algo_class, policy_kwargs
from sketch2pose.agents.rollout import model_actor, run_episode, summarise
from sketch2pose.cad.library import ASSETS_DIR
from sketch2pose.envs.config import EnvConfig
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.errors import Sketch2PoseError, choices_message
from sketch2pose.training.warm_start import BCConfig, warm_start

log = logging.getLogger(__name__)
DEVICES = ("auto", "cpu", "cuda")
CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ENV_ID = "sketch2pose/MatchSketch-v0"


def bundled_configs() -> dict[str, Path]:
    """The bundled configs by name (their path under CONFIG_DIR without .yaml, e.g. "baselines/dqn")."""
    return {f.relative_to(CONFIG_DIR).with_suffix("").as_posix(): f for f in sorted(CONFIG_DIR.rglob("*.yaml"))}


def bundled_config(name: str) -> Path:
    """A bundled config by its name ("agent_stage1", "baselines/dqn") or by its file's stem ("dqn")."""
    known = bundled_configs()
    if name in known:
        return known[name]
    by_stem = [f for f in known.values() if f.stem == name]
    if len(by_stem) == 1:
        return by_stem[0]
    raise Sketch2PoseError(f"config {name} is neither a file nor a bundled config; bundled configs: {', '.join(known)}")


RUN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")


def check_run_name(name: object) -> str:
    """A run name: letters, digits, "_", "-", "." (not leading), at most 100 characters; it names
    a folder under runs/, so no path separators and no "..": a run never lands outside it."""
    if not isinstance(name, str) or not RUN_NAME.fullmatch(name) or ".." in name:
        raise Sketch2PoseError(
            f"config name {name!r} is not a run name; expected letters, digits, '_', '-' or '.' (no '/', no '..'), "
            "at most 100 characters"
        )
    return name


def check_hyperparams(algo: str, hyperparams: dict) -> None:
    """Hyperparameter names must be keyword arguments of the algorithm's constructor (listed when not);
    those the config sets elsewhere (policy, env, seed, device, policy_kwargs) are refused."""
    import inspect

    cls, _ = algo_class(algo)
    reserved = {"policy", "env", "seed", "device", "policy_kwargs", "tensorboard_log", "_init_setup_model"}
    valid = sorted(set(inspect.signature(cls.__init__).parameters) - reserved - {"self", "args", "kwargs"})
    unknown = sorted(set(hyperparams) - set(valid))
    if unknown:
        raise Sketch2PoseError(f"unknown hyperparams {unknown} for {algo}; valid: {', '.join(valid)}")


@dataclass(frozen=True)
class TrainConfig:
    """A training run.

    Attributes:
        name: run name (the run folder's default name).
        algo: "recurrent_ppo", "ppo" or "dqn".
        seed: seed of everything (environments, network initialisation, warm start).
        total_timesteps: reinforcement-learning steps (after the warm start).
        n_envs: environments collecting in parallel.
        vec_env: "subproc" (one process each) or "dummy" (in this process).
        env: EnvConfig settings of the training environments.
        policy: network settings (features_width, features_dim, fuse_after, net_arch, lstm_hidden_size).
        hyperparams: keyword arguments of the SB3 algorithm.
        warm_start: BCConfig settings, or None for none.
        checkpoint_every: steps between checkpoints.
        eval_every: steps between evaluations.
        eval_episodes: episodes per evaluation.
        eval_env: EnvConfig settings of the evaluation environment (over `env`).
        init_from: a saved model (zip; absolute, or relative to the working directory or the
            repository) whose weights start the network instead of a random initialisation
            (fine-tuning; the network settings must match), or None.
        device: where the network trains: "cpu", "cuda", or "auto" (cuda when torch sees a GPU).
            The drawings render on the GL backend MUJOCO_GL names (osmesa on CPU, egl on a GPU).
    """

    name: str
    algo: str
    seed: int = 0
    total_timesteps: int = 100_000
    n_envs: int = 2
    vec_env: str = "subproc"
    env: dict = field(default_factory=dict)
    policy: dict = field(default_factory=dict)
    hyperparams: dict = field(default_factory=dict)
    warm_start: dict | None = None
    checkpoint_every: int = 10_000
    eval_every: int = 10_000
    eval_episodes: int = 20
    eval_env: dict = field(default_factory=dict)
    init_from: str | None = None
    device: str = "auto"

    def __post_init__(self) -> None:
        if self.algo not in ALGOS:
            raise Sketch2PoseError(choices_message("algo", self.algo, ALGOS))
        if self.device not in DEVICES:
            raise Sketch2PoseError(choices_message("device", self.device, DEVICES))
        if self.vec_env not in ("subproc", "dummy"):
            raise Sketch2PoseError(choices_message("vec_env", self.vec_env, ("subproc", "dummy")))
        check_run_name(self.name)
        schema.integer(self.seed, "seed", Sketch2PoseError, lo=0, hi=2**32 - 1)
        schema.integer(self.total_timesteps, "total_timesteps", Sketch2PoseError, lo=0, hi=10**10)
        schema.integer(self.n_envs, "n_envs", Sketch2PoseError, lo=1, hi=256)
        schema.integer(self.checkpoint_every, "checkpoint_every", Sketch2PoseError, lo=1, hi=10**10)
        schema.integer(self.eval_every, "eval_every", Sketch2PoseError, lo=1, hi=10**10)
        schema.integer(self.eval_episodes, "eval_episodes", Sketch2PoseError, lo=0, hi=10**6)
        for key in ("env", "policy", "hyperparams", "eval_env"):
            if not isinstance(getattr(self, key), dict):
                raise Sketch2PoseError(f"config '{key}' must be a mapping of setting: value, got {getattr(self, key)!r}"[:200])
        if self.init_from is not None:
            schema.string(self.init_from, "init_from", Sketch2PoseError)
        EnvConfig.from_dict(self.env)  # fail early on bad env settings
        EnvConfig.from_dict({**self.env, **self.eval_env})
        if self.warm_start is not None:
            BCConfig.from_dict(self.warm_start)
        check_hyperparams(self.algo, self.hyperparams)
        self.policy_kwargs()

    @classmethod
    def load(cls, path: str | Path) -> TrainConfig:
        p = Path(path)
        if not p.is_file():
            p = bundled_config(str(path))
        data = schema.read_mapping(p, "config", Sketch2PoseError)
        if "algo" not in data:
            raise Sketch2PoseError(f"config {p} must be a mapping with at least 'algo'; valid algos: {', '.join(ALGOS)}")
        names = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - names)
        if unknown:
            raise Sketch2PoseError(f"unknown config keys {unknown} in {p}; valid keys: {', '.join(sorted(names))}")
        data.setdefault("name", p.stem)
        try:
            return cls(**data)
        except Sketch2PoseError as exc:
            raise Sketch2PoseError(f"config {p}: {exc}") from None

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    @property
    def env_config(self) -> EnvConfig:
        env = dict(self.env)
        if self.algo == "dqn":
            env["action_type"] = "discrete"
        return EnvConfig.from_dict(env)

    def policy_kwargs(self) -> dict:
        """SB3 policy_kwargs of this config's network."""
        return policy_kwargs(self.algo, self.policy, self.env_config.action_type)

    @property
    def eval_config(self) -> EnvConfig:
        return EnvConfig.from_dict({**self.env_config.to_dict(), **self.eval_env})


def resolve_device(name: str) -> str:
    """ "cpu" or "cuda" for a config's device ("auto": cuda when torch sees a GPU)."""
    import torch

    if name not in DEVICES:
        raise Sketch2PoseError(choices_message("device", name, DEVICES))
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and not torch.cuda.is_available():
        raise Sketch2PoseError(
            "device cuda was asked for but torch sees no GPU (torch.cuda.is_available() is False; a CPU "
            "build of torch or no driver); use device: cpu or auto"
        )
    return name


def make_vec_env(cfg: TrainConfig, seed: int):
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    cls = SubprocVecEnv if cfg.vec_env == "subproc" and cfg.n_envs > 1 else DummyVecEnv
    return sb3_make_vec_env(ENV_ID, n_envs=cfg.n_envs, seed=seed, vec_env_cls=cls, env_kwargs={"config": cfg.env_config})


def _init_weights(model, init_from: str) -> None:
    """Start the network from a saved model's weights (loaded with weights_only=True by SB3)."""
    p = Path(init_from)
    if not p.is_absolute() and not p.is_file():
        p = ASSETS_DIR.parent / init_from
    if not p.is_file():
        hint = ""
        parts = Path(init_from).parts
        if len(parts) > 2 and parts[0] == "runs":
            hint = f" (a run's model exists once that run is trained: sketch2pose train {parts[1]} --run runs/{parts[1]})"
        raise Sketch2PoseError(f"init_from: model not found: {init_from}{hint}")
    read_model_zip(p)  # a damaged or crafted zip is refused here, with its reason
    try:
        model.set_parameters(str(p), exact_match=True, device=model.device)
    except (RuntimeError, ValueError, KeyError) as exc:
        raise Sketch2PoseError(
            f"init_from: the weights of {p} do not fit this config's network (policy settings must match): {exc}"
        ) from None
    print(f"network initialised from {p}")


def resume_from(model, checkpoint: Path, total_timesteps: int | None = None) -> dict:
    """Continue `model` (built from the run's config) from a checkpoint zip without unpickling it:
    weights and optimiser state through SB3's `set_parameters` (weights_only), the step count
    from the zip's plain metadata (`sketch2pose.agents.model_zip`).

    A checkpoint written by `_callbacks` (at a rollout's start) also holds the training state SB3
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


def _latest_checkpoint(folder: Path) -> Path | None:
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


def evaluate_model(model, env_cfg: EnvConfig, episodes: int, seed: int) -> dict[str, float]:
    """Deterministic episodes on their own environment (seeds seed .. seed + episodes - 1)."""
    env = MatchSketchEnv(env_cfg)
    try:
        results = [run_episode(env, model_actor(model), seed + i) for i in range(episodes)]
    finally:
        env.close()
    return summarise(results)


def _callbacks(cfg: TrainConfig, run: Path, log_file: Path, resumed: dict | None = None):
    """The training callbacks; `resumed`: what `resume_from` read from the checkpoint."""
    import io
    import random
    import zipfile

    import numpy as np
    import torch
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

    resumed = resumed or {}

    class Charts(BaseCallback):
        """charts/: episode length, success and final errors of the training episodes."""

        def _on_step(self) -> bool:
            for info, done in zip(self.locals["infos"], self.locals["dones"]):
                if done:
                    self.logger.record_mean("charts/episode_length", info["steps"])
                    self.logger.record_mean("charts/success", float(info.get("success", False)))
                    self.logger.record_mean("charts/rotation_error_deg", info["rotation_error_deg"])
            return True

    class Evaluate(BaseCallback):
        """eval/: deterministic episodes every cfg.eval_every steps, a line each in log.jsonl."""

        def __init__(self) -> None:
            super().__init__()
            self.next = resumed.get("next_eval", 0)

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                self.next = self.num_timesteps + cfg.eval_every
                stats = evaluate_model(self.model, cfg.eval_config, cfg.eval_episodes, seed=10_000)
                for k, v in stats.items():
                    self.logger.record(f"eval/{k}", v)
                with log_file.open("a") as f:
                    f.write(json.dumps({"timesteps": int(self.num_timesteps), "time": time.time(), **stats}) + "\n")
            return True

    class Progress(BaseCallback):
        """A tqdm bar over the run's steps (SB3's own bar needs `rich`)."""

        def _on_training_start(self) -> None:
            from tqdm import tqdm

            self.bar = tqdm(
                total=self.locals["total_timesteps"], initial=self.model.num_timesteps, desc=cfg.name, unit="step", mininterval=5
            )

        def _on_step(self) -> bool:
            self.bar.update(self.num_timesteps - self.bar.n)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    class Checkpoint(BaseCallback):
        """checkpoints/model_<steps>_steps.zip at the first rollout start on or after each multiple
        of cfg.checkpoint_every steps, and at the end: between rollouts, where the network, its optimiser, the
        random generators and the environments' actions so far (on-policy algorithms) tell the
        whole training state (`resume_from`). Written to a hidden temporary name in the same
        folder, then renamed: a run killed while saving leaves the previous checkpoints intact."""

        def __init__(self, evaluate: Evaluate) -> None:
            super().__init__()
            self.evaluate, self.every = evaluate, max(1, cfg.checkpoint_every)
            self.actions = list(resumed.get("actions", []))  # each vectorised step's actions

        def _on_training_start(self) -> None:
            self.on_policy = isinstance(self.model, OnPolicyAlgorithm)
            self.next = (self.model.num_timesteps // self.every + 1) * self.every

        def _on_step(self) -> bool:
            if self.on_policy:
                self.actions.append(np.array(self.locals["clipped_actions"]))
            return True

        def _on_rollout_start(self) -> None:
            if self.model.num_timesteps >= self.next:
                self.next = (self.model.num_timesteps // self.every + 1) * self.every
                self.save()

        def _on_training_end(self) -> None:
            self.save()  # after the last update, a rollout boundary too: a longer --timesteps continues here

        def save(self) -> None:
            m = self.model
            np_state = np.random.get_state()
            state = {
                "num_timesteps": int(m.num_timesteps),
                "n_updates": int(m._n_updates),
                "next_eval": int(self.evaluate.next),
                "environments": self.on_policy,
                "random": random.getstate(),
                "numpy": [np_state[0], *(v.item() if hasattr(v, "item") else v for v in np_state[2:])],
            }
            arrays = {"numpy_rng": np_state[1], "torch_rng": torch.get_rng_state().numpy()}
            if m.device.type == "cuda":
                arrays.update({f"cuda_rng_{i}": s.numpy() for i, s in enumerate(torch.cuda.get_rng_state_all())})
            if self.on_policy:
                n_envs, shape = m.get_env().num_envs, m.action_space.shape
                arrays["actions"] = np.stack(self.actions) if self.actions else np.zeros((0, n_envs, *shape))
                arrays["episode_starts"] = np.asarray(m._last_episode_starts)
                obs = m._last_obs
                arrays.update({f"last_obs_{k}": v for k, v in obs.items()} if isinstance(obs, dict) else {"last_obs": obs})
                lstm = getattr(m, "_last_lstm_states", None)
                if lstm is not None:
                    for name, t in zip(("pi_h", "pi_c", "vf_h", "vf_c"), (*lstm.pi, *lstm.vf)):
                        arrays[f"lstm_{name}"] = t.detach().cpu().numpy()
            buf, npz = io.BytesIO(), io.BytesIO()
            m.save(buf)
            np.savez(npz, **arrays)
            with zipfile.ZipFile(buf, "a", compression=zipfile.ZIP_DEFLATED) as zf:
                zf.writestr("resume_state.json", json.dumps(state))
                zf.writestr("resume_state.npz", npz.getvalue())
            folder = run / "checkpoints"
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"model_{m.num_timesteps}_steps.zip"
            tmp = folder / f".{path.name}.tmp"
            with tmp.open("wb") as f:
                f.write(buf.getvalue())
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)

    evaluate = Evaluate()
    return CallbackList([Progress(), Charts(), evaluate, Checkpoint(evaluate)])


def train(cfg: TrainConfig, run: str | Path | None = None, resume: bool = False, timesteps: int | None = None) -> Path:
    """Train (or resume) a run; returns the path of the final model.

    Every file a resume reads is written whole or not at all (to a hidden temporary name in the
    same folder, then renamed), so a run killed at any moment continues with `resume`
    (docs/training.md, "Stopping and resuming")."""
    import torch
    from stable_baselines3.common.utils import set_random_seed

    def write(path: Path, text: str) -> None:
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)

    def save(model, path: Path) -> None:
        tmp = path.with_name(f".{path.name}.tmp")
        with tmp.open("wb") as f:
            model.save(f)
        os.replace(tmp, path)

    run = Path(run or Path("runs") / cfg.name)
    run.mkdir(parents=True, exist_ok=True)
    write(run / "config.yaml", yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    log_file = run / "log.jsonl"
    set_random_seed(cfg.seed)
    torch.set_num_threads(max(1, torch.get_num_threads()))
    device = resolve_device(cfg.device)
    print(f"training on {device} (MUJOCO_GL={os.environ.get('MUJOCO_GL')})")
    env = make_vec_env(cfg, cfg.seed)
    cls, policy = algo_class(cfg.algo)
    total = timesteps if timesteps is not None else cfg.total_timesteps
    ckpt = _latest_checkpoint(run / "checkpoints") if resume else None
    t0 = time.time()
    try:
        model = cls(
            policy, env, seed=cfg.seed, device=device, tensorboard_log=str(run / "tb"), policy_kwargs=cfg.policy_kwargs(),
            **cfg.hyperparams,
        )  # fmt: skip
    except (AssertionError, ValueError, TypeError) as exc:  # SB3 checks its arguments with assertions
        env.close()
        detail = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise Sketch2PoseError(f"config {cfg.name}: {cfg.algo} refused its hyperparams {cfg.hyperparams}: {detail}") from None
    warm, resumed = run / "warm_start.zip", {}
    if ckpt is not None:
        print(f"resuming from {ckpt}")
        resumed = resume_from(model, ckpt, total_timesteps=total)
    if resume and log_file.is_file():
        # The evaluations of the steps to be redone go: those of the warm start unless it is done,
        # those of the reinforcement learning after the checkpoint (all of them without one).
        text = log_file.read_text()
        lines, kept = text.splitlines(), []
        for line in lines:
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by a kill
            if not isinstance(rec, dict):
                continue
            if rec.get("phase") == "warm_start":
                if warm.is_file():
                    kept.append(line)
            elif ckpt is not None and isinstance(rec.get("timesteps"), int) and rec["timesteps"] <= model.num_timesteps:
                kept.append(line)
        if len(kept) < len(lines) or not text.endswith("\n"):
            write(log_file, "".join(f"{line}\n" for line in kept))
        if len(kept) < len(lines):
            print(f"{log_file}: {len(lines) - len(kept)} lines of the steps to be redone left out")
    if ckpt is not None:
        remaining = max(0, total - model.num_timesteps)
    else:
        remaining = total
        if cfg.init_from:
            _init_weights(model, cfg.init_from)
        if cfg.warm_start is not None:
            rounds = run / "warm_start_rounds"
            if resume and warm.is_file():
                print(f"warm start found: {warm}")
                model.set_parameters(str(warm), device=device)
                shutil.rmtree(rounds, ignore_errors=True)  # left by a run stopped as it saved warm_start.zip
            else:
                if not resume and rounds.exists():
                    shutil.rmtree(rounds)
                bc_env = MatchSketchEnv(cfg.env_config)
                history = warm_start(model, bc_env, BCConfig.from_dict(cfg.warm_start), cfg.seed, folder=rounds)
                bc_env.close()
                stats = evaluate_model(model, cfg.eval_config, cfg.eval_episodes, seed=10_000)
                write(
                    run / "warm_start.json",
                    json.dumps({"history": history, "eval": stats, "seconds": time.time() - t0}, indent=1),
                )
                with log_file.open("a") as f:
                    f.write(json.dumps({"timesteps": 0, "phase": "warm_start", "time": time.time(), **stats}) + "\n")
                save(model, warm)  # the resume point from now on
                shutil.rmtree(rounds, ignore_errors=True)
                print(f"warm start: eval {stats}")
    if remaining > 0:
        callbacks = _callbacks(cfg, run, log_file, resumed)
        model.learn(remaining, callback=callbacks, reset_num_timesteps=ckpt is None, tb_log_name="tb")
    save(model, run / "model.zip")
    env.close()
    final = evaluate_model(model, cfg.eval_config, cfg.eval_episodes, seed=10_000)
    with log_file.open("a") as f:
        f.write(json.dumps({"timesteps": int(model.num_timesteps), "phase": "final", "time": time.time(), **final}) + "\n")
    _select_best(run, final)
    _write_summary(cfg, run, time.time() - t0, model.num_timesteps, device)
    return run / "model.zip"


def _score(stats: dict) -> tuple[float, float]:
    """Model selection: success rate first, then the lower median rotation error."""
    return (stats.get("success_rate", 0.0), -stats.get("median_rotation_error_deg", 180.0))


def _select_best(run: Path, final: dict) -> None:
    """best_model.zip: the final model or the warm start, whichever evaluated better (RL
    fine-tuning can undo a warm start); best.json says which and why."""
    candidates = {"model.zip": final}
    ws = run / "warm_start.json"
    if ws.is_file() and (run / "warm_start.zip").is_file():
        try:
            candidates["warm_start.zip"] = json.loads(ws.read_text())["eval"]
        except (json.JSONDecodeError, KeyError, TypeError):
            print(f"{ws} does not read: the warm start is left out of the model selection")
    name = max(candidates, key=lambda k: _score(candidates[k]))
    shutil.copy2(run / name, run / ".best_model.zip.tmp")
    os.replace(run / ".best_model.zip.tmp", run / "best_model.zip")
    (run / ".best.json.tmp").write_text(json.dumps({"selected": name, "evaluations": candidates}, indent=1))
    os.replace(run / ".best.json.tmp", run / "best.json")
    print(f"best model: {name} (success {candidates[name].get('success_rate', 0):.2f})")


def _write_summary(cfg: TrainConfig, run: Path, seconds: float, steps: int, device: str) -> None:
    evals = []
    if (run / "log.jsonl").is_file():
        for line in (run / "log.jsonl").read_text().splitlines():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by a kill
            evals.append(rec)
    try:
        prev = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() else {}
    except json.JSONDecodeError:
        print(f"{run / 'summary.json'} does not read: the earlier sessions are left out of the new one")
        prev = {}
    summary = {
        "name": cfg.name,
        "algo": cfg.algo,
        "timesteps": int(steps),
        "wall_seconds_total": prev.get("wall_seconds_total", 0.0) + seconds,
        "sessions": prev.get("sessions", 0) + 1,
        "devices": [*prev.get("devices", []), f"{device}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}"],
        "evaluations": evals,
    }
    (run / ".summary.json.tmp").write_text(json.dumps(summary, indent=1))
    os.replace(run / ".summary.json.tmp", run / "summary.json")


RUN_RECORDS = ("config.yaml", "summary.json", "log.jsonl", "warm_start.json", "best.json")
RUN_STATE = ("model.zip", "checkpoints", "warm_start.zip", "warm_start_rounds")  # what --resume continues from
RUN_OUTPUTS = (*RUN_STATE, "best_model.zip", "tb", *RUN_RECORDS)


def prepare_run_folder(run: Path, resume: bool, force: bool) -> None:
    """Check a run folder before training: a folder that holds a run is continued (`resume`) or
    started over (`force`: the run's own files are deleted, nothing else); never both, never silently."""
    run = Path(run)
    if run.exists() and not run.is_dir():
        raise Sketch2PoseError(f"run folder {run} is an existing file; name a folder (--run)")
    if resume and force:
        raise Sketch2PoseError("--resume continues a run and --force starts it over; give one of them")
    held = [n for n in RUN_STATE if (run / n).exists()]
    if not held or resume:
        return
    if not force:
        raise Sketch2PoseError(
            f"run folder {run} already holds a run ({', '.join(held)}); continue it with --resume, or give --force "
            "to start it over (its checkpoints and models are deleted)"
        )
    for name in RUN_OUTPUTS:
        p = run / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()


def ship_outputs(run: Path, dest: Path, force: bool = False):
    """The files `ship` writes into `dest`, checked (`sketch2pose.outputs`): run this before training
    so a bad --ship is found before the run, not after it."""
    from sketch2pose.outputs import OutputError, Outputs

    if dest.resolve() == run.resolve():
        raise OutputError(f"--ship {dest} is the run folder itself; name the folder the model is shipped to")
    outputs = Outputs("train --ship", [run / "model.zip", run / "best_model.zip"], force=force)
    outputs.folder(dest)
    for name in ("model.zip", *RUN_RECORDS):
        outputs.claim(dest / name)
    return outputs


def ship(run: str | Path, dest: str | Path, force: bool = False) -> Path:
    """Copy a run's best model (as model.zip), config, summary and logs into an assets/models folder.

    A run that started from another run's model (`init_from`) brings that run's records along in
    `dest/init_from/`, so the shipped folder tells the whole training (two stages, their budgets).
    """
    run, dest = Path(run), Path(dest)
    outputs = ship_outputs(run, dest, force)
    dest.mkdir(parents=True, exist_ok=True)
    best = run / "best_model.zip"
    shutil.copy2(best if best.is_file() else run / "model.zip", dest / "model.zip")
    for name in RUN_RECORDS:
        if (run / name).is_file():
            shutil.copy2(run / name, dest / name)
    shutil.rmtree(dest / "init_from", ignore_errors=True)
    init_from = yaml.safe_load((run / "config.yaml").read_text()).get("init_from") if (run / "config.yaml").is_file() else None
    source = Path(init_from).parent if init_from else None
    if source is not None and (source / "config.yaml").is_file() and source.resolve() != dest.resolve():
        (dest / "init_from").mkdir()
        for name in RUN_RECORDS:
            if (source / name).is_file():
                shutil.copy2(source / name, dest / "init_from" / name)
    size = (dest / "model.zip").stat().st_size / 2**20
    if size > 30:
        (dest / "model.zip").unlink()
        raise Sketch2PoseError(f"model is {size:.1f} MB; shipped models must stay under 30 MB")
    outputs.record()
    return dest
