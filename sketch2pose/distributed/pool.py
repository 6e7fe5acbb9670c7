"""Independent tasks on Ray: an embedded local cluster, or an existing one by its address.

The work units of sketch2pose (a problem to solve, an episode to evaluate, a batch of states to
label) are independent and take seconds each, so they run as plain Ray tasks: one CPU each,
retried by Ray when the worker or its node dies (`max_retries`), results taken as they complete.
With one worker and no address nothing is started: the tasks run in this process, in order, as
they always did (no Ray import, no start-up cost).

On a real cluster: start it (`ray start --head` on one machine, `ray start --address HEAD:6379`
on the others, each in an environment where `pip install sketch2pose` and its assets are
present, or use a Ray runtime environment that carries the package), then give the head's
address (`--address HEAD:6379`, or `auto` on a cluster node).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from sketch2pose.errors import Sketch2PoseError

# Each task uses one core: BLAS/OpenMP pools and Mesa llvmpipe's render threads inside a task
# would fight the other tasks for it.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "LP_NUM_THREADS")
MAX_WORKERS = 4096


class DistributedError(Sketch2PoseError):
    """Ray cannot be started or reached, or a setting of the pool is invalid."""


@dataclass(frozen=True)
class TaskFailure:
    """A task that did not return: Ray gave up on it (its worker or node died more often than
    the retries allow) or it raised. `reason` says which and why."""

    reason: str


@dataclass
class Pool:
    """Where tasks run.

    Attributes:
        workers: tasks at once in an embedded local cluster (its CPUs); ignored with `address`.
        address: an existing Ray cluster ("HOST:PORT" or "auto"); None: local.
        retries: times Ray reruns a task whose worker or node died.
        warm: modules every worker imports before the first task (sketch2pose's solver pulls in
            MuJoCo, SciPy, OpenCV: seconds per process), counted in the start-up.
        startup_s: seconds Ray took to start or connect, and the workers to import `warm`
            (0 when nothing was started) [s].
        shutdown_s: seconds an embedded cluster took to shut down at the exit (0 for none or a
            cluster this pool did not start) [s].
    """

    workers: int = 1
    address: str | None = None
    retries: int = 3
    warm: tuple[str, ...] = ()
    startup_s: float = field(default=0.0, init=False)
    shutdown_s: float = field(default=0.0, init=False)
    _ray: Any = field(default=None, init=False, repr=False)
    _owned: bool = field(default=False, init=False, repr=False)

    def __post_init__(self) -> None:
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or not 1 <= self.workers <= MAX_WORKERS:
            raise DistributedError(f"workers must be an integer from 1 to {MAX_WORKERS}, got {self.workers!r}")
        if self.address is not None and (not isinstance(self.address, str) or not self.address.strip()):
            raise DistributedError(f"address must be a Ray address such as 'HOST:6379' or 'auto', got {self.address!r}")

    @property
    def uses_ray(self) -> bool:
        return self.workers > 1 or self.address is not None

    def __enter__(self) -> Pool:
        if not self.uses_ray:
            return self
        t0 = time.perf_counter()
        try:
            import ray
        except ImportError:
            raise DistributedError("Ray is not installed: pip install 'ray>=2.40' (or run with --workers 1)") from None
        if ray.is_initialized():  # this process is already connected (a caller's cluster): use it, leave it up
            self._ray, self._owned = ray, False
            self._warm_up()
            self.startup_s = time.perf_counter() - t0
            return self
        env = {k: os.environ[k] for k in ("MUJOCO_GL", "PYOPENGL_PLATFORM") if k in os.environ}
        env.update(dict.fromkeys(THREAD_VARIABLES, "1"))
        kw: dict = {"runtime_env": {"env_vars": env}, "log_to_driver": False, "configure_logging": False}
        try:
            if self.address is None:
                # "local": a new embedded cluster, never one a `ray start` on this machine left behind
                ray.init(address="local", num_cpus=self.workers, include_dashboard=False, **kw)
            else:
                ray.init(address=self.address, **kw)
        except Exception as exc:  # Ray raises ConnectionError, RuntimeError, ValueError... on a bad address
            where = f"the Ray cluster at {self.address}" if self.address else "a local Ray cluster"
            raise DistributedError(f"could not start or reach {where}: {' '.join(str(exc).split())[:200]}") from None
        self._ray, self._owned = ray, True
        self._warm_up()
        self.startup_s = time.perf_counter() - t0
        return self

    def _warm_up(self) -> None:
        if self.warm:
            ray = self._ray
            n = self.workers if self.address is None else max(1, int(ray.cluster_resources().get("CPU", 1)))
            ray.get([ray.remote(num_cpus=1)(import_modules).remote(self.warm) for _ in range(n)])

    def __exit__(self, *exc: object) -> None:
        if self._ray is not None:
            if self._owned:
                t0 = time.perf_counter()
                self._ray.shutdown()
                self.shutdown_s = time.perf_counter() - t0
            self._ray = None

    def share(self, obj: object) -> object:
        """`obj` stored once in the cluster for many tasks (a model); pass the result as a task's
        argument. Without Ray, `obj` itself."""
        return obj if self._ray is None else self._ray.put(obj)

    def run(self, fn: Callable, args: Sequence[tuple]) -> Iterator[tuple[int, Any]]:
        """Call `fn(*args[i])` for every i; yield (i, result) as each completes (a TaskFailure for
        a task that raised or that Ray gave up on). `fn` must be a module-level function (it is
        imported by name on the workers)."""
        if self._ray is None:
            if self.uses_ray:
                raise DistributedError("Pool.run outside `with Pool(...)`: Ray is not started")
            for i, a in enumerate(args):
                try:
                    yield i, fn(*a)
                except Sketch2PoseError as exc:
                    yield i, TaskFailure(str(exc))
            return
        ray = self._ray
        remote = ray.remote(num_cpus=1, max_retries=self.retries, retry_exceptions=False)(fn)
        pending = {remote.remote(*a): i for i, a in enumerate(args)}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                i = pending.pop(ref)
                try:
                    yield i, ray.get(ref)
                except Exception as exc:  # RayTaskError (the task raised), WorkerCrashedError, NodeDiedError...
                    cause = getattr(exc, "cause", None) or exc
                    yield i, TaskFailure(f"{type(cause).__name__}: {' '.join(str(cause).split())[:300]}")


def import_modules(names: tuple[str, ...]) -> int:
    """Import `names` (a worker's warm-up); returns the process id."""
    import importlib

    for name in names:
        importlib.import_module(name)
    # Long enough that each worker takes one of the warm-up tasks, not one worker all of them.
    time.sleep(0.5)
    return os.getpid()
