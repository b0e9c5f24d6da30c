"""Executors for generation and evaluation jobs (the ``concurrent.futures.Executor`` seam)."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import Executor, ProcessPoolExecutor

_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")


def _single_threaded_worker() -> None:
    """Worker initialiser: one thread for numpy's BLAS and for torch, per process."""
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
        initializer=_single_threaded_worker,
    )
