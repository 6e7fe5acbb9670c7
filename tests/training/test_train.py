import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from sketch2pose.agents.models import DEFAULT_MODEL, load_agent, load_model
from sketch2pose.agents.rollout import model_actor, run_episode
from sketch2pose.cad.library import ASSETS_DIR
from sketch2pose.envs.match_sketch import MatchSketchEnv
from sketch2pose.errors import Sketch2PoseError
from sketch2pose.training.config import CONFIG_DIR, TrainConfig
from sketch2pose.training.runs import ship
from sketch2pose.training.train import train
from sketch2pose.training.warm_start import BCConfig

SMOKE = {"n_steps": 32, "batch_size": 32, "n_epochs": 1}


def _smoke(name: str, **extra) -> TrainConfig:
    cfg = TrainConfig.load(name)
    hp = dict(cfg.hyperparams)
    if cfg.algo == "dqn":
        hp.update(learning_starts=32, buffer_size=500, batch_size=16)
    else:
        hp.update(SMOKE)
    env = {**cfg.env, "sources": ["plate_peg", "procedural"], "procedural_pool": 4, "max_steps": 20}
    return replace(
        cfg, total_timesteps=128, n_envs=2, vec_env="dummy", hyperparams=hp, env=env, checkpoint_every=64,
        eval_every=10_000, eval_episodes=2, warm_start=None, **extra,
    )  # fmt: skip


@pytest.mark.parametrize("name", ["agent_stage1", "ppo", "ppo_discrete", "dqn"])
def test_each_algorithm_trains_a_few_hundred_steps(name, tmp_path):
    path = train(_smoke(name), run=tmp_path / name)
    model = load_model(path)
    assert model.num_timesteps >= 128
    assert (tmp_path / name / "config.yaml").is_file() and (tmp_path / name / "summary.json").is_file()
    assert list((tmp_path / name / "checkpoints").glob("model_*_steps.zip"))
    assert list((tmp_path / name / "tb").glob("**/events.out.tfevents.*"))
    evals = [json.loads(x) for x in (tmp_path / name / "log.jsonl").read_text().splitlines()]
    assert evals and "success_rate" in evals[0]


def test_resume_continues_from_the_last_checkpoint(tmp_path):
    cfg = _smoke("ppo")
    train(cfg, run=tmp_path / "r", timesteps=64)
    path = train(cfg, run=tmp_path / "r", resume=True, timesteps=192)
    assert load_model(path).num_timesteps >= 192
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["sessions"] == 2 and len(summary["devices"]) == 2


@pytest.mark.parametrize("independent_rounds", [0, 1])
def test_warm_start_lowers_the_cloning_loss(tmp_path, independent_rounds):
    bc = {"steps_per_round": 96, "rounds": 2, "epochs": 2, "chunk": 8, "batch_size": 32, "independent_rounds": independent_rounds}
    cfg = replace(_smoke("agent_stage1"), warm_start=bc)
    train(cfg, run=tmp_path / "w", timesteps=0)
    ws = json.loads((tmp_path / "w" / "warm_start.json").read_text())
    assert len(ws["history"]) == 2 and all(np.isfinite(h["bc/action_mse"]) for h in ws["history"])
    # independent states carry no return: the value head learns from the rollout rounds only
    assert ("bc/value_mse" in ws["history"][0]) == (independent_rounds == 0) and "bc/value_mse" in ws["history"][1]
    assert (tmp_path / "w" / "warm_start.zip").is_file()


def test_a_warm_start_stopped_midway_resumes_after_its_last_round(tmp_path, monkeypatch):
    import torch

    import sketch2pose.training.warm_start as bc

    spec = {"steps_per_round": 64, "rounds": 2, "epochs": 1, "chunk": 8, "batch_size": 32}
    cfg = replace(_smoke("agent_stage1"), warm_start=spec)
    train(cfg, run=tmp_path / "whole", timesteps=0)

    calls, collect = [], bc.rollouts

    def stop_in_round_two(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt  # the run is stopped during round 2's collection
        return collect(*args, **kwargs)

    monkeypatch.setattr(bc, "rollouts", stop_in_round_two)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, run=tmp_path / "stopped", timesteps=0)
    rounds = tmp_path / "stopped" / "warm_start_rounds"
    assert (rounds / "rounds.json").is_file()
    with pytest.raises(Sketch2PoseError, match="other settings"):
        bc._load_rounds(rounds, load_model(tmp_path / "whole" / "warm_start.zip"), np.random.default_rng(0), {"rounds": 3})
    done = bc.resume_spec(BCConfig.from_dict(spec), cfg.seed)  # the stopped run's settings
    data_file = rounds / "round_0_data.npz"
    good = data_file.read_bytes()
    data_file.write_bytes(b"not an npz")
    with pytest.raises(Sketch2PoseError, match="unreadable round"):
        bc._load_rounds(rounds, load_model(tmp_path / "whole" / "warm_start.zip"), np.random.default_rng(0), done)
    data_file.write_bytes(good)
    monkeypatch.setattr(bc, "rollouts", collect)
    train(cfg, run=tmp_path / "stopped", resume=True, timesteps=0)
    assert not (tmp_path / "stopped" / "warm_start_rounds").exists()
    whole, resumed = (json.loads((tmp_path / r / "warm_start.json").read_text())["history"] for r in ("whole", "stopped"))
    assert resumed == whole
    a, b = (load_model(tmp_path / r / "warm_start.zip").policy.state_dict() for r in ("whole", "stopped"))
    assert all(torch.allclose(a[k], b[k]) for k in a)


def test_the_training_device_is_checked():
    import torch

    from sketch2pose.training.config import resolve_device

    with pytest.raises(Sketch2PoseError, match="valid choices"):
        replace(_smoke("ppo"), device="tpu")
    assert resolve_device("auto") == ("cuda" if torch.cuda.is_available() else "cpu")
    assert resolve_device("cpu") == "cpu"
    if not torch.cuda.is_available():
        with pytest.raises(Sketch2PoseError, match="sees no GPU"):
            resolve_device("cuda")


def test_bad_configs_are_explained(tmp_path):
    with pytest.raises(Sketch2PoseError, match="bundled configs"):
        TrainConfig.load("no_such_config")
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"algo": "a2c"}))
    with pytest.raises(Sketch2PoseError, match="valid choices"):
        TrainConfig.load(bad)
    bad.write_text(yaml.safe_dump({"algo": "ppo", "learning_rat": 1}))
    with pytest.raises(Sketch2PoseError, match="unknown config keys"):
        TrainConfig.load(bad)


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ({"hyperparams": {"n_step": 64}}, r"unknown hyperparams \['n_step'\] for ppo; valid: .*n_steps"),
        ({"hyperparams": {"gamma": 2}}, "hyperparams.gamma must be <= 1"),
        ({"hyperparams": {"gamma": "x"}}, "hyperparams.gamma must be a finite number"),
        ({"hyperparams": {"n_epochs": 0}}, "hyperparams.n_epochs must be an integer >= 1"),
        ({"hyperparams": {"seed": 3}}, "unknown hyperparams"),  # set at the top, not here
        ({"policy": {"net_arch": [0]}}, r"policy.net_arch\[0\] must be an integer from 1"),
        ({"policy": {"features_width": "wide"}}, "policy.features_width must be an integer"),
        ({"env": {"image_size": 64.5}}, "env setting image_size must be an integer"),
        ({"env": {"sources": [3]}}, "env setting sources must be a name or a list of names"),
        ({"warm_start": {"rounds": -1}}, "warm_start.rounds must be an integer"),
        ({"warm_start": {"lr": 0}}, "warm_start.lr must be positive"),
        ({"total_timesteps": -5}, "total_timesteps must be an integer"),
        ({"eval_episodes": 0}, "eval_episodes must be an integer from 1"),
        ({"name": "../.."}, "not a run name"),
        ({"name": "a/b"}, "not a run name"),
    ],
)
def test_config_values_are_checked_where_they_are_read(tmp_path, spec, match):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"algo": "ppo", **spec}))
    with pytest.raises(Sketch2PoseError, match=match):
        TrainConfig.load(bad)


def test_a_run_folder_is_resumed_or_started_over_never_mixed(tmp_path):
    from sketch2pose.training.runs import prepare_run_folder

    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "model_64_steps.zip").write_bytes(b"x")
    (run / ".warm_start.zip.tmp").write_bytes(b"cut short")
    (run / "notes.txt").write_text("the user's")
    with pytest.raises(Sketch2PoseError, match="--resume"):
        prepare_run_folder(run, resume=False, force=False)
    with pytest.raises(Sketch2PoseError, match="give one of them"):
        prepare_run_folder(run, resume=True, force=True)
    prepare_run_folder(run, resume=True, force=False)
    assert (run / "checkpoints").is_dir()
    prepare_run_folder(run, resume=False, force=True)
    assert sorted(p.name for p in run.iterdir()) == ["notes.txt"]


def test_the_shipped_model_solves_a_seen_episode():
    assert DEFAULT_MODEL.is_file(), "ship a model: see README (train agent_stage1, then agent_stage2 --ship)"
    assert DEFAULT_MODEL.stat().st_size < 30 * 2**20
    for f in ("config.yaml", "summary.json"):
        assert (DEFAULT_MODEL.parent / f).is_file()
    saved = load_agent(DEFAULT_MODEL)
    model, cfg = saved.model, saved.config["env"]
    bench = {"sources": ["seen"], "goal_mode": "assembled", "start_translation_frac": [0.3, 0.3], "start_rotation_deg": [30, 30]}
    env = MatchSketchEnv({**cfg, **bench})
    results = [run_episode(env, model_actor(model), seed) for seed in range(5)]
    env.close()
    assert any(r.success for r in results)
    assert min(r.rotation_error_deg for r in results) < 5.0


def test_ship_refuses_big_models(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"0" * (31 * 2**20))
    with pytest.raises(Sketch2PoseError, match="30 MB"):
        ship(run, tmp_path / "dest")


def test_init_from_starts_the_network_from_a_saved_model(tmp_path):
    first = train(_smoke("ppo"), run=tmp_path / "a")
    model = load_model(first)
    again = replace(_smoke("ppo"), total_timesteps=0, init_from=str(first))
    second = load_model(train(again, run=tmp_path / "b"))
    for (k, v), (_, w) in zip(model.policy.state_dict().items(), second.policy.state_dict().items(), strict=True):
        assert np.array_equal(v.numpy(), w.numpy()), k
    # shipped, the second stage brings the first stage's records along
    dest = ship(tmp_path / "b", tmp_path / "shipped")
    first_cfg = yaml.safe_load((dest / "init_from" / "config.yaml").read_text())
    assert first_cfg["name"] == again.name and "init_from" not in {k for k, v in first_cfg.items() if v}
    assert (dest / "init_from" / "summary.json").is_file()
    with pytest.raises(Sketch2PoseError, match="init_from: model not found"):
        train(replace(again, init_from=str(tmp_path / "none.zip")), run=tmp_path / "c")
    with pytest.raises(Sketch2PoseError, match="sketch2pose train no_such_run"):
        train(replace(again, init_from="runs/no_such_run/best_model.zip"), run=tmp_path / "c")
    other = replace(again, policy={**again.policy, "features_dim": 64})
    with pytest.raises(Sketch2PoseError, match="do not fit"):
        train(other, run=tmp_path / "d")


@pytest.mark.parametrize(
    "path", sorted(CONFIG_DIR.rglob("*.yaml")), ids=lambda p: p.relative_to(CONFIG_DIR).with_suffix("").as_posix()
)
def test_every_bundled_config_is_valid(path):
    cfg = TrainConfig.load(path)
    assert cfg.name == path.stem
    cfg.env_config, cfg.eval_config  # noqa: B018 (validates the env settings)
    if cfg.warm_start is not None:
        BCConfig.from_dict(cfg.warm_start)
    cfg.policy_kwargs()
    if cfg.init_from:
        source = Path(cfg.init_from)
        if source.parts[0] == "runs":
            # a run of another bundled config, trained first (the README says which)
            source_cfg = TrainConfig.load(source.parts[1])
        else:
            assert (ASSETS_DIR.parent / source).is_file()
            source_cfg = TrainConfig.load(ASSETS_DIR.parent / source.parent / "config.yaml")
        # the weights fit only a network of the same shape (set_parameters would refuse them)
        assert source_cfg.policy_kwargs() == cfg.policy_kwargs()
