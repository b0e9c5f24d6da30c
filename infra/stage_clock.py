"""Wall time of the stages of a repeated piece of work (a tracked frame, a rendered frame), for
``make bench``'s per-stage profiles.

The clock only reads ``time.perf_counter_ns`` around the stages; it changes no result.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager


class StageClock:
    """Milliseconds per stage, one dict per frame (``frames``), its keys ``stages`` in order."""

    def __init__(self, stages: tuple[str, ...]) -> None:
        self.stages = stages
        self.frames: list[dict[str, float]] = []

    def new_frame(self) -> None:
        """Start timing a frame: every stage at 0 ms."""
        self.frames.append(dict.fromkeys(self.stages, 0.0))

    @contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        """Add the wall time of the ``with`` block to ``stage`` of the current frame."""
        start = time.perf_counter_ns()
        try:
            yield
        finally:
            if self.frames:
                self.frames[-1][stage] += (time.perf_counter_ns() - start) / 1e6
