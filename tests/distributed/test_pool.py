import pytest

from sketch2pose.distributed import DistributedError, Pool, TaskFailure
from sketch2pose.errors import ProblemError


def square_or_refuse(x: int) -> int:
    if x < 0:
        raise ProblemError(f"{x} is negative; expected a count")
    return x * x


def pid_of(_: int) -> int:
    import os

    return os.getpid()


def test_one_worker_runs_in_this_process_in_order_and_reports_bad_input():
    with Pool() as pool:
        assert not pool.uses_ray and pool.startup_s == 0.0
        out = list(pool.run(square_or_refuse, [(2,), (-1,), (3,)]))
    assert pool.shutdown_s == 0.0
    assert [i for i, _ in out] == [0, 1, 2]
    assert out[0][1] == 4 and out[2][1] == 9
    assert isinstance(out[1][1], TaskFailure) and "negative" in out[1][1].reason


@pytest.mark.parametrize(
    ("kw", "words"), [({"workers": 0}, "from 1 to"), ({"workers": True}, "integer"), ({"address": " "}, "Ray address")]
)
def test_bad_settings_are_refused(kw, words):
    with pytest.raises(DistributedError, match=words):
        Pool(**kw)


def test_two_workers_run_on_ray_in_other_processes():
    import os

    with Pool(workers=2) as pool:
        assert pool.uses_ray and pool.startup_s > 0 and pool.shutdown_s == 0.0
        got = dict(pool.run(square_or_refuse, [(k,) for k in range(6)] + [(-2,)]))
        pids = {p for _, p in pool.run(pid_of, [(k,) for k in range(4)])}
    assert pool.shutdown_s > 0  # the embedded cluster it started is gone, and that was timed
    assert [got[k] for k in range(6)] == [k * k for k in range(6)]
    assert isinstance(got[6], TaskFailure) and "negative" in got[6].reason  # the task's own error, with its message
    assert os.getpid() not in pids
