"""Running a driver's jobs on whatever executor its caller gave it (the one seam of DESIGN.md)."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Executor, as_completed
from typing import TypeVar

J = TypeVar("J")
R = TypeVar("R")


def run_jobs(
    fn: Callable[[J], R],
    jobs: Sequence[J],
    executor: Executor | None = None,
    progress: Callable[[Iterable, int], Iterable] | None = None,
) -> list[R]:
    """Run ``fn`` on every job; results in completion order.

    Args:
        fn: a top-level (picklable) function.
        jobs: small picklable job descriptions.
        executor: anything with the ``concurrent.futures.Executor`` interface; ``None`` runs the
            jobs here, one after another.
        progress: wraps the iterator of results (e.g. a tqdm bar); gets (iterable, total).
    """
    if executor is None:
        finished: Iterable = (fn(j) for j in jobs)
    else:
        futures = [executor.submit(fn, j) for j in jobs]
        finished = (f.result() for f in as_completed(futures))
    if progress is not None:
        finished = progress(finished, len(jobs))
    return list(finished)
