"""The config and model families: what `train` and `evaluate` load before doing any work.

Training configs are a tiny valid one (1 dummy env, 32 px, 4-step episodes, a warm start of 8
states) with one value that must be refused, run with `--timesteps 0`, so that one accepted by
mistake costs about a second; also broken config files and bad `train` options. Models are the
shipped one (assets/models/ppo_lstm) with its zip broken (cut, emptied, members dropped, cut or
replaced, 50 MB of zeros) and the config.yaml beside it changed, given to `evaluate --only freecad`
with no FreeCAD folder (it loads the model, then runs nothing); in the long profile a model that
cannot load now and then goes to `solve --method agent`.
"""

from __future__ import annotations

import copy
import zipfile
from collections.abc import Callable
from functools import cache
from typing import Any

import yaml
from hypothesis import strategies as st

from tests.fuzz.case import ROOT, Case, FileSpec, make_case
from tests.fuzz.documents import DEEP, Edit, custom_edit, drop_edit, encode, set_edit, short
from tests.fuzz.inputs import MODEL_CONFIG, MODEL_ZIP, SAMPLE, sample_files

# -- family: training configs --------------------------------------------------------------------------
BASE_CONFIG: dict[str, Any] = {
    "name": "fuzz",
    "algo": "ppo",
    "seed": 0,
    "total_timesteps": 0,
    "n_envs": 1,
    "vec_env": "dummy",
    "env": {"sources": ["plate_peg"], "image_size": 32, "max_steps": 4},
    "policy": {"features_width": 4, "features_dim": 16, "fuse_after": 2, "net_arch": [16]},
    "hyperparams": {"n_steps": 8, "batch_size": 8, "n_epochs": 1},
    "checkpoint_every": 1000,
    "eval_every": 1000,
    "eval_episodes": 1,
    "eval_env": {"max_steps": 4},
    "device": "cpu",
}
# A warm start this small collects 8 states: a case that gets past its checks costs a second.
BASE_WARM = {"steps_per_round": 8, "rounds": 1, "epochs": 1, "batch_size": 4, "chunk": 2, "max_episode_steps": 2, "workers": 1}


def _config_edits() -> list[Edit]:
    """Values that must be refused before training; none that would train long if accepted
    (no huge step counts, episode counts or environment counts)."""
    e: list[Edit] = []
    top = {
        "algo": ("a2c", 5, None, ["ppo"], {"ppo": 1}),
        "seed": ("x", 1.5, -1, None, 2**70),
        "total_timesteps": ("many", -5, 1.5, None),
        "n_envs": (0, -1, "2", 1.5, None),
        "vec_env": ("fork", 5, None),
        "env": ([], "x", 5),
        "policy": ([], "x", 5, None),
        "hyperparams": ([], "x", 5, None),
        "warm_start": ([], "x", 5),
        "checkpoint_every": (0, -5, "x", None),
        "eval_every": (0, -1, "x", None),
        "eval_episodes": (-1, 0, "x", 1.5, None),
        "eval_env": ([], "x", 5),
        "device": ("tpu", 5, None, ["cpu"]),
        "init_from": ("nonexistent/model.zip", 5, [], "../c.yaml"),
    }
    for key, values in top.items():
        e += [set_edit(key, value=v) for v in values]
    e += [set_edit("env", value=None, expect=None), set_edit("device", value="cuda", expect=None)]
    e += [set_edit(k, value=1, label=f"unknown top-level key {k!r}") for k in ("epochs", "learning_rate", "Name", "env_config")]
    e += [drop_edit("algo")]
    env = {
        "sources": ([], "nosuch", ["nosuch"], 5, [5], None),
        "image_size": (8, "64", -1, 64.5, None, 0),
        "max_steps": (0, -1, "x", None),
        "action_type": ("x", 5),
        "supersample": (0, 2.5, "2"),
        "task_repeats": (0, -1),
        "goal_pool": (0, -3, "x"),
        "procedural_weight": (2.0, -1.0, "x"),
        "start_rotation_deg": (5, [1], [1, 2, 3], "x", None),
        "start_translation_frac": (5, [float("nan"), 0.3]),
        "success_px": ("x", None),
        "distance": ("x",),
    }
    for key, values in env.items():
        e += [set_edit("env", key, value=v) for v in values]
    e += [
        set_edit(sect, k, value=1, label=f"unknown key {sect}.{k}") for sect in ("env", "eval_env") for k in ("sorces", "lr", "")
    ]
    policy = {
        "features_width": (0, -4, "x", 2.5, None),
        "features_dim": (0, -1, "x"),
        "fuse_after": (0, 99, "x", -1),
        "net_arch": ("x", [-1], [0], [[16]], 5, None),
        "lstm_hidden_size": (0,),
        "log_std_init": ("x",),
    }
    for key, values in policy.items():
        e += [set_edit("policy", key, value=v) for v in values]
    e += [set_edit("policy", k, value=1, label=f"unknown key policy.{k}") for k in ("width", "lstm", "")]
    hyper = {
        "n_steps": (0, -8, "x", 1.5),
        "batch_size": (0, -1, "x"),
        "gamma": (2.0, "x", -1.0),
        "learning_rate": ("x", -1.0, None),
        "n_epochs": (0, -1, "x"),
        "clip_range": ("x",),
    }
    for key, values in hyper.items():
        e += [set_edit("hyperparams", key, value=v) for v in values]
    e += [
        set_edit("hyperparams", k, value=1, label=f"unknown key hyperparams.{k}") for k in ("lr", "learning rate", "policy", "")
    ]
    warm = {
        "steps_per_round": (-5, "x", 0, None),
        "rounds": (-1, "x"),
        "workers": (0, "2"),
        "loss": ("x",),
        "epochs": ("x", -1),
        "batch_size": (0,),
        "lr": ("x",),
        "independent_rounds": (5,),
        "chunk": (0,),
    }
    for key, values in warm.items():
        e += [custom_edit(f"warm_start.{key} = {short(v)}", _warm_edit(key, v)) for v in values]
    e += [custom_edit(f"unknown key warm_start.{k}", _warm_edit(k, 1)) for k in ("steps", "rounds ", "")]
    for name in ("../..", "", "a/b", 5, None, ["x"]):
        e.append(set_edit("name", value=name, label=f"name = {name!r} and no --run"))
    return e


def _warm_edit(key: str, value: Any) -> Callable[[dict], None]:
    def edit(doc: dict) -> None:
        doc["warm_start"] = {**BASE_WARM, key: value}

    return edit


CONFIG_EDITS = _config_edits()
CONFIG_FILES: tuple[tuple[str, FileSpec | None, str], ...] = (
    ("not YAML", ("bytes", b"name: [x\nalgo: : :\n"), ".yaml"),
    ("empty file", ("bytes", b""), ".yaml"),
    ("a list", ("bytes", b"- algo: ppo\n"), ".yaml"),
    ("a scalar", ("bytes", b"ppo\n"), ".yaml"),
    ("non-UTF-8 bytes", ("bytes", b"name: fuzz\xff\nalgo: ppo\n"), ".yaml"),
    ("a folder", ("dir",), ".yaml"),
    ("does not exist", None, ".yaml"),
    (f"YAML nested {DEEP} deep", ("bytes", b"algo: ppo\nenv: " + b"[" * DEEP + b"]" * DEEP + b"\n"), ".yaml"),
    ("a PNG", ("copy", f"{SAMPLE}/sketches/goal_01.png"), ".yaml"),
    ("a PNG named .png", ("copy", f"{SAMPLE}/sketches/goal_01.png"), ".png"),
    ("a problem JSON", ("copy", f"{SAMPLE}/problems/goal_01.json"), ".json"),
)


@st.composite
def config_cases(draw: st.DrawFn, slow: bool = False) -> Case:
    """Training configs (tiny: 1 dummy env, 32 px, 4-step episodes) with one value that must be
    refused before training starts, run with --timesteps 0 so that one accepted by mistake costs
    about a second (model built, saved and evaluated on one episode)."""
    doc = copy.deepcopy(BASE_CONFIG)
    files: dict[str, FileSpec] = {}
    argv = ["train", "{d}/c.yaml", "--run", "{d}/run", "--timesteps", "0"]
    mode = draw(st.sampled_from(("edit",) * 6 + ("file", "argv")))
    expect: bool | None = True
    if mode == "edit":
        label, edit, expect = draw(st.sampled_from(CONFIG_EDITS))
        edit(doc)
        if doc.get("init_from") == "../c.yaml":
            label = "init_from = the config file itself (relative to the working directory)"
        if label.startswith("name = "):
            argv = ["train", "{d}/c.yaml", "--timesteps", "0"]  # the run folder is runs/<name> under {d}/cwd
        files["c.yaml"] = ("bytes", encode(doc, "yaml"))
        what = label
    elif mode == "file":
        label, spec, suffix = draw(st.sampled_from(CONFIG_FILES))
        if spec is not None:
            files[f"c{suffix}"] = spec
        argv[1] = "{d}/c" + suffix
        what = f"config file: {label}"
    else:
        files["c.yaml"] = ("bytes", encode(doc, "yaml"))
        files["exists.txt"] = ("bytes", b"x")
        c, run = ("train", "{d}/c.yaml"), ("--run", "{d}/run")
        variants = (
            ("--timesteps -5", (*c, *run, "--timesteps", "-5"), True),
            ("--timesteps abc", (*c, *run, "--timesteps", "abc"), True),
            ("--timesteps 1.5", (*c, *run, "--timesteps", "1.5"), True),
            ("--device tpu", (*c, *run, "--timesteps", "0", "--device", "tpu"), True),
            ("--run names an existing file", (*c, "--run", "{d}/exists.txt", "--timesteps", "0"), True),
            ("--ship names an existing file", (*c, *run, "--timesteps", "0", "--ship", "{d}/exists.txt"), True),
            ("--resume with no checkpoint", (*c, *run, "--timesteps", "0", "--resume"), False),
            ("--run ''", (*c, "--run", "", "--timesteps", "0"), None),
        )
        what, argv, expect = draw(st.sampled_from(variants))
    return make_case("config", what, tuple(argv), files, expect)


# -- family: model files -------------------------------------------------------------------------------
EVAL_ARGV = ("evaluate", "--only", "freecad", "--freecad", "{d}/no_freecad", "--episodes", "1", "--out", "{d}/out")


@cache
def _model_size() -> int:
    return (ROOT / MODEL_ZIP).stat().st_size


@cache
def _model_members() -> dict[str, int]:
    with zipfile.ZipFile(ROOT / MODEL_ZIP) as z:
        return {i.filename: i.file_size for i in z.infolist()}


@cache
def _model_config() -> dict:
    return yaml.safe_load((ROOT / MODEL_CONFIG).read_text())


@st.composite
def model_zips(draw: st.DrawFn) -> tuple[str, FileSpec, bool, bool | None]:
    """(label, spec, surely broken, expect_error) of a model.zip; "surely broken" ones cannot get
    past loading (they may go to `solve`, which would otherwise run the solver)."""
    kind = draw(
        st.sampled_from(
            ("valid", "zero", "truncated", "garbage", "member garbage", "member dropped", "member cut", "empty zip", "zeros")
        )
    )
    if kind == "valid":
        return ("the shipped model.zip", ("copy", MODEL_ZIP), False, False)
    if kind == "zero":
        return ("model.zip of zero bytes", ("bytes", b""), True, True)
    if kind == "truncated":
        n = draw(st.integers(1, _model_size() - 1))
        return (f"model.zip cut to {n} of {_model_size()} bytes", ("truncate", MODEL_ZIP, n), True, True)
    if kind == "garbage":
        data = draw(st.binary(min_size=1, max_size=2000))
        return (f"model.zip of {len(data)} random bytes", ("bytes", data), True, True)
    members = sorted(_model_members())
    member = draw(st.sampled_from(members))
    # Only policy.pth is needed to act: the loader builds the network from config.yaml and reads
    # nothing but plain JSON from `data` (sketch2pose/agents/model_zip.py).
    needed = True if member == "policy.pth" else None
    if kind == "member garbage":
        data = draw(st.one_of(st.binary(max_size=200), st.sampled_from((b"{}", b"[]", b"null", b'{"policy_class": 5}'))))
        return (f"model.zip with {member} = {short(data, 40)}", ("zip", MODEL_ZIP, ((member, data),)), False, needed)
    if kind == "member dropped":
        return (f"model.zip without {member}", ("zip", MODEL_ZIP, ((member, None),)), False, needed)
    if kind == "member cut":
        n = draw(st.integers(0, max(0, _model_members()[member] - 1)))
        return (f"model.zip with {member} cut to {n} bytes", ("zip", MODEL_ZIP, ((member, n),)), False, needed)
    if kind == "empty zip":
        return ("an empty zip", ("zip", MODEL_ZIP, tuple((m, None) for m in members)), True, True)
    zeros = ("zip", MODEL_ZIP, (("policy.pth", ("zeros", 50_000_000)),))
    return ("model.zip with policy.pth = 50 MB of zeros", zeros, False, True)


@st.composite
def model_configs(draw: st.DrawFn) -> tuple[str, FileSpec | None, bool]:
    """(label, spec or None for no file, valid) of the config.yaml beside a model."""
    base = _model_config()
    kind = draw(st.sampled_from(("valid",) * 4 + ("missing", "file", "edit", "edit", "edit")))
    if kind == "valid":
        return ("", ("copy", MODEL_CONFIG), True)
    if kind == "missing":
        return ("no config.yaml beside it", None, False)
    if kind == "file":
        label, data = draw(
            st.sampled_from(
                (
                    ("config.yaml not YAML", b"algo: [x\n: :"),
                    ("config.yaml empty", b""),
                    ("config.yaml a list", b"- recurrent_ppo\n"),
                    ("config.yaml non-UTF-8", b"algo: recurrent_ppo\nname: \xff\n"),
                )
            )
        )
        return (label, ("bytes", data), False)
    edits = (
        ("algo: a2c", {"algo": "a2c"}),
        ("algo: ppo (the zip is recurrent_ppo)", {"algo": "ppo"}),
        ("algo: dqn (the zip is recurrent_ppo)", {"algo": "dqn"}),
        ("algo: null", {"algo": None}),
        ("policy.features_width 16 (the weights are 32 wide)", {"policy": {**base.get("policy", {}), "features_width": 16}}),
        ("policy.lstm_hidden_size 64", {"policy": {**base.get("policy", {}), "lstm_hidden_size": 64}}),
        ("unknown key policy.width", {"policy": {**base.get("policy", {}), "width": 3}}),
        ("policy: a list", {"policy": [1, 2]}),
        ("policy.net_arch 'x'", {"policy": {**base.get("policy", {}), "net_arch": "x"}}),
        ("env.image_size 32 (trained at 64)", {"env": {**base.get("env", {}), "image_size": 32}}),
        ("env.action_type discrete", {"env": {**base.get("env", {}), "action_type": "discrete"}}),
        ("unknown key env.sorces", {"env": {**base.get("env", {}), "sorces": ["seen"]}}),
        ("env: a string", {"env": "seen"}),
    )
    label, change = draw(st.sampled_from(edits))
    return (f"config.yaml {label}", ("bytes", encode({**base, **change}, "yaml")), False)


@st.composite
def model_cases(draw: st.DrawFn, slow: bool = False) -> Case:
    """A model (its zip and the config.yaml beside it) for `evaluate --model` (or --fine), which
    loads it before anything else; in the long profile now and then `solve --method agent`."""
    zlabel, zspec, broken, zbad = draw(model_zips())
    clabel, cspec, cvalid = draw(model_configs())
    if zlabel == "the shipped model.zip" and cvalid and draw(st.integers(0, 3)) > 0:
        zlabel, zspec, broken, zbad = ("model.zip of zero bytes", ("bytes", b""), True, True)
    files: dict[str, FileSpec] = {}
    files["m/model.zip"] = zspec
    if cspec is not None:
        files["m/config.yaml"] = cspec
    model = "{d}/m/model.zip"
    where = draw(st.sampled_from(("--model",) * 6 + ("--model folder", "--fine", "path")))
    labels = [x for x in (zlabel, clabel) if x]
    expect: bool | None = True if not cvalid else zbad
    if where == "path":
        variant = draw(st.sampled_from(("nonexistent", "empty folder", "config.yaml", "a folder without model.zip")))
        model = {
            "nonexistent": "{d}/nothing.zip",
            "empty folder": "{d}/empty",
            "config.yaml": "{d}/m/config.yaml",
            "a folder without model.zip": "{d}/m/sub",
        }[variant]
        files["empty"] = ("dir",)
        files["m/sub/x"] = ("bytes", b"")
        labels, expect = [f"--model {variant}"], True
    if slow and broken and where == "--model" and draw(st.integers(0, 9)) == 0:
        files.update(sample_files())
        argv: tuple[str, ...] = ("solve", "{d}/problems/p.json", "--model", model, "--method", "agent", "--out", "{d}/out/r.json")
    elif where == "--fine":
        argv = (*EVAL_ARGV, "--fine", model)
        labels = [f"--fine {x}" for x in labels]
    else:
        if where == "--model folder":
            model = "{d}/m"
            labels.insert(0, "--model names the folder")
        argv = (*EVAL_ARGV, "--model", model)
    return make_case("model", "; ".join(labels), argv, files, expect)
