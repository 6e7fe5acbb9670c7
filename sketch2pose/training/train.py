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
        EnvConfig.from_dict(self.env)  # fail early on bad env settings
        EnvConfig.from_dict({**self.env, **self.eval_env})

    @classmethod
    def load(cls, path: str | Path) -> TrainConfig:
        p = Path(path)
        if not p.is_file():
            p = bundled_config(str(path))
        try:
            data = yaml.safe_load(p.read_text())
        except yaml.YAMLError as exc:
            raise Sketch2PoseError(f"config {p} is not valid YAML: {exc}") from None
        if not isinstance(data, dict) or "algo" not in data:
            raise Sketch2PoseError(f"config {p} must be a mapping with at least 'algo'; valid algos: {', '.join(ALGOS)}")
        names = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - names)
        if unknown:
            raise Sketch2PoseError(f"unknown config keys {unknown} in {p}; valid keys: {', '.join(sorted(names))}")
        data.setdefault("name", p.stem)
        return cls(**data)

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
    try:
        model.set_parameters(str(p), exact_match=True, device=model.device)
    except (RuntimeError, ValueError, KeyError) as exc:
        raise Sketch2PoseError(
            f"init_from: the weights of {p} do not fit this config's network (policy settings must match): {exc}"
        ) from None
    print(f"network initialised from {p}")


def resume_from(model, checkpoint: Path) -> None:
    """Continue `model` (built from the run's config) from a checkpoint zip without unpickling it:
    weights and optimiser state through SB3's `set_parameters` (weights_only), the step count
    from the zip's plain metadata (`sketch2pose.agents.model_zip`)."""
    saved = read_model_zip(checkpoint)
    try:
        model.set_parameters(str(checkpoint), exact_match=True, device=model.device)
    except (RuntimeError, ValueError, KeyError) as exc:
        raise Sketch2PoseError(f"checkpoint {checkpoint} does not fit this run's network (config changed?): {exc}") from None
    model.num_timesteps = saved.num_timesteps


def _latest_checkpoint(folder: Path) -> Path | None:
    ckpts = sorted(folder.glob("model_*_steps.zip"), key=lambda f: int(re.findall(r"_(\d+)_steps", f.name)[0]))
    return ckpts[-1] if ckpts else None


def evaluate_model(model, env_cfg: EnvConfig, episodes: int, seed: int) -> dict[str, float]:
    """Deterministic episodes on their own environment (seeds seed .. seed + episodes - 1)."""
    env = MatchSketchEnv(env_cfg)
    try:
        results = [run_episode(env, model_actor(model), seed + i) for i in range(episodes)]
    finally:
        env.close()
    return summarise(results)


def _callbacks(cfg: TrainConfig, run: Path, log_file: Path):
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback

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
            self.next = 0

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

    ckpt = CheckpointCallback(max(1, cfg.checkpoint_every // cfg.n_envs), str(run / "checkpoints"), name_prefix="model")
    return CallbackList([Progress(), Charts(), Evaluate(), ckpt])


def train(cfg: TrainConfig, run: str | Path | None = None, resume: bool = False, timesteps: int | None = None) -> Path:
    """Train (or resume) a run; returns the path of the final model."""
    import torch
    from stable_baselines3.common.utils import set_random_seed

    run = Path(run or Path("runs") / cfg.name)
    run.mkdir(parents=True, exist_ok=True)
    (run / "config.yaml").write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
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
    model = cls(
        policy, env, seed=cfg.seed, device=device, tensorboard_log=str(run / "tb"), policy_kwargs=cfg.policy_kwargs(),
        **cfg.hyperparams,
    )  # fmt: skip
    if ckpt is not None:
        print(f"resuming from {ckpt}")
        resume_from(model, ckpt)
        remaining = max(0, total - model.num_timesteps)
    else:
        remaining = total
        if cfg.init_from:
            _init_weights(model, cfg.init_from)
        warm = run / "warm_start.zip"
        if cfg.warm_start is not None:
            if resume and warm.is_file():
                print(f"warm start found: {warm}")
                model.set_parameters(str(warm), device=device)
            else:
                rounds = run / "warm_start_rounds"
                if not resume and rounds.exists():
                    shutil.rmtree(rounds)
                bc_env = MatchSketchEnv(cfg.env_config)
                history = warm_start(model, bc_env, BCConfig.from_dict(cfg.warm_start), cfg.seed, folder=rounds)
                bc_env.close()
                model.save(warm)
                shutil.rmtree(rounds, ignore_errors=True)  # warm_start.zip is the resume point now
                stats = evaluate_model(model, cfg.eval_config, cfg.eval_episodes, seed=10_000)
                (run / "warm_start.json").write_text(
                    json.dumps({"history": history, "eval": stats, "seconds": time.time() - t0}, indent=1)
                )
                with log_file.open("a") as f:
                    f.write(json.dumps({"timesteps": 0, "phase": "warm_start", "time": time.time(), **stats}) + "\n")
                print(f"warm start: eval {stats}")
    if remaining > 0:
        model.learn(remaining, callback=_callbacks(cfg, run, log_file), reset_num_timesteps=ckpt is None, tb_log_name="tb")
    model.save(run / "model.zip")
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
        candidates["warm_start.zip"] = json.loads(ws.read_text())["eval"]
    name = max(candidates, key=lambda k: _score(candidates[k]))
    shutil.copy2(run / name, run / "best_model.zip")
    (run / "best.json").write_text(json.dumps({"selected": name, "evaluations": candidates}, indent=1))
    print(f"best model: {name} (success {candidates[name].get('success_rate', 0):.2f})")


def _write_summary(cfg: TrainConfig, run: Path, seconds: float, steps: int, device: str) -> None:
    evals = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()] if (run / "log.jsonl").is_file() else []
    prev = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() else {}
    summary = {
        "name": cfg.name,
        "algo": cfg.algo,
        "timesteps": int(steps),
        "wall_seconds_total": prev.get("wall_seconds_total", 0.0) + seconds,
        "sessions": prev.get("sessions", 0) + 1,
        "devices": [*prev.get("devices", []), f"{device}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}"],
        "evaluations": evals,
    }
    (run / "summary.json").write_text(json.dumps(summary, indent=1))


RUN_RECORDS = ("config.yaml", "summary.json", "log.jsonl", "warm_start.json", "best.json")


def ship(run: str | Path, dest: str | Path) -> Path:
    """Copy a run's best model (as model.zip), config, summary and logs into an assets/models folder.

    A run that started from another run's model (`init_from`) brings that run's records along in
    `dest/init_from/`, so the shipped folder tells the whole training (two stages, their budgets).
    """
    run, dest = Path(run), Path(dest)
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
    return dest
