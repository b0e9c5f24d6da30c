"""Executors for generation and evaluation jobs (the ``concurrent.futures.Executor`` seam).

Generators, training-data preparation and the harness take an executor from their caller and
never know which one runs their jobs: ``None`` (this process), a local process pool
(:func:`local_executor`), or a Ray cluster (:class:`RayExecutor`). Every worker runs one job at a
time with one thread for numpy's BLAS and for torch.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor

from infra.memory import MALLOC_ENV, keep_freed_memory

_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")
EXECUTORS = ("local", "ray")
_PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """In a worker: end when the process that started it ends (Linux: a parent-death signal;
    elsewhere a no-op), and leave Ctrl-C to the driver, which reports it in one line."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def worker_dies_with_parent() -> None:
    """:func:`die_with_parent` in a multiprocessing worker (a pool's initialiser), which also
    ends at once where its parent ended before the signal was set (it would never come). Not
    for ``preexec_fn``: a process forked by a worker has the worker, not the worker's parent,
    as its parent."""
    die_with_parent()
    parent = multiprocessing.parent_process()
    if parent is not None and os.getppid() != parent.pid:
        os._exit(1)


def single_threaded_worker() -> None:
    """Worker initialiser: one thread for numpy's BLAS and for torch, per process; freed memory
    kept for reuse (:mod:`infra.memory`); the worker dies with its driver."""
    worker_dies_with_parent()
    keep_freed_memory()
    for var in _THREAD_VARS:
        os.environ[var] = "1"
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # torch is a dependency, but generation does not need it
        pass


def local_executor(workers: int) -> Executor | None:
    """A process pool of ``workers`` spawned processes, one thread each; ``None`` for 1 worker.

    ``None`` tells the callers to run their jobs in this process, which keeps tracebacks simple
    and costs no start-up.
    """
    if workers < 1:
        raise ValueError("--workers must be at least 1")
    if workers == 1:
        return None
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=single_threaded_worker,
    )


class RayExecutor(Executor):
    """Jobs as Ray tasks, one CPU each, retried when their worker dies.

    Args:
        address: an existing cluster (``"auto"``, ``"ray://host:10001"`` or ``"host:6379"``);
            ``None`` starts a local one on this machine, stopped again by :meth:`shutdown`.
        num_cpus: CPUs of a local cluster (``None``: all); ignored with ``address``.
        max_retries: how often a task whose worker process dies is run again. Jobs are
            idempotent (each writes only its own files, under a temporary name, renamed when
            complete), so a retry starts clean. Exceptions raised by a job are not retried.

    Every node of a cluster needs ppfbench installed in the same environment as the driver.
    """

    def __init__(
        self, address: str | None = None, num_cpus: int | None = None, max_retries: int = 3
    ) -> None:
        import ray

        self._ray = ray
        self._max_retries = max_retries
        self._owns_cluster = False
        runtime_env = {"env_vars": {**{var: "1" for var in _THREAD_VARS}, **MALLOC_ENV}}
        if not ray.is_initialized():
            kwargs: dict = {
                "include_dashboard": False,
                "log_to_driver": False,
                "runtime_env": runtime_env,
                "configure_logging": False,
            }
            if address is None:
                kwargs["num_cpus"] = num_cpus
            ray.init(address=address, **kwargs)
            self._owns_cluster = address is None
        self._remote: dict[Callable, object] = {}

    def submit(self, fn: Callable, /, *args, **kwargs) -> Future:
        """Run ``fn(*args, **kwargs)`` as a Ray task; returns a ``concurrent.futures.Future``."""
        remote = self._remote.get(fn)
        if remote is None:
            remote = self._ray.remote(num_cpus=1, max_retries=self._max_retries)(fn)
            self._remote[fn] = remote
        return remote.remote(*args, **kwargs).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop the local cluster this executor started (a cluster given by address stays)."""
        if self._owns_cluster and self._ray.is_initialized():
            self._ray.shutdown()
            self._owns_cluster = False


def make_executor(kind: str, workers: int = 2, address: str | None = None) -> Executor | None:
    """The executor the command line asks for.

    Args:
        kind: ``local`` (a process pool of ``workers``; ``None`` for one worker) or ``ray``.
        workers: local processes, or the CPUs of a local Ray cluster.
        address: an existing Ray cluster (only with ``ray``).

    Raises:
        ValueError: an unknown kind, ``--address`` without Ray, or fewer than one worker.
    """
    if kind not in EXECUTORS:
        raise ValueError(f"unknown executor {kind!r}; known: {', '.join(EXECUTORS)}")
    if workers < 1:
        raise ValueError("--workers must be at least 1")
    if kind == "local":
        if address is not None:
            raise ValueError("--address needs --executor ray")
        return local_executor(workers)
    return RayExecutor(address=address, num_cpus=workers)
