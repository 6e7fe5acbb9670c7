"""The command line's promise under fuzzing (the short profile): bad input ends in one line
`sketch2pose: error: ...` and exit status 2, or succeeds; never a traceback, never a hang.

One test per input family (tests/fuzz/families.py): first the minimal case of every root cause
found so far (KNOWN), then a few dozen generated cases, derandomized (the same cases every run, so
a failure replays) and not shrunk (shrinking would rerun the CLI hundreds of times); about a minute
in all with `pytest -n 2` on 2 cores. The long profile, which counts and groups every root cause
instead of stopping at the first, is `python benchmarks/fuzz.py` (results/fuzz.json).
"""

from __future__ import annotations

from collections.abc import Callable

from hypothesis import HealthCheck, Phase, example, given, settings

from tests.fuzz.argv import argv_cases
from tests.fuzz.case import Case, run
from tests.fuzz.configs import config_cases, model_cases
from tests.fuzz.families import KNOWN
from tests.fuzz.images import sketch_cases
from tests.fuzz.meshes import mesh_cases
from tests.fuzz.poses import poses_cases
from tests.fuzz.problems import problem_cases

SHORT = {
    "deadline": None,
    "derandomize": True,
    "database": None,
    "phases": (Phase.explicit, Phase.generate),
    "suppress_health_check": (HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.large_base_example),
    "print_blob": False,
}


def check(case: Case) -> None:
    """The case ends in ok (exit 0/1) or a clean one-line error (exit 2), within the watchdog's time."""
    out = run(case)
    assert out.kind not in ("traceback", "hang"), f"{case.family}: {case.what}\n  {case.command()}\n  -> {out.report()}"


def known(family: str) -> Callable:
    """The root causes found so far (KNOWN) as explicit examples, run before the generated ones."""

    def decorate(test: Callable) -> Callable:
        for case in KNOWN.get(family, ()):
            test = example(case)(test)
        return test

    return decorate


@settings(max_examples=80, **SHORT)
@known("problem")
@given(problem_cases())
def test_problem_files(case: Case) -> None:
    check(case)


@settings(max_examples=40, **SHORT)
@known("sketch")
@given(sketch_cases())
def test_sketches(case: Case) -> None:
    check(case)


@settings(max_examples=40, **SHORT)
@known("mesh")
@given(mesh_cases())
def test_meshes(case: Case) -> None:
    check(case)


@settings(max_examples=50, **SHORT)
@known("poses")
@given(poses_cases())
def test_poses_files(case: Case) -> None:
    check(case)


@settings(max_examples=20, **SHORT)
@known("config")
@given(config_cases())
def test_train_configs(case: Case) -> None:
    check(case)


@settings(max_examples=15, **SHORT)
@known("model")
@given(model_cases())
def test_model_files(case: Case) -> None:
    check(case)


@settings(max_examples=60, **SHORT)
@known("argv")
@given(argv_cases())
def test_command_lines(case: Case) -> None:
    check(case)
