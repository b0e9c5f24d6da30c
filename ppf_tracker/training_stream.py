"""Training samples drawn afresh while the network trains: a stream of new frames of the
train-split instances, rendered in worker processes, and a ring of recent frames for the batches.

The stream is deterministic: draw ``i`` is a pure function of ``(seed, i)``
(:meth:`datasets.training_frames.FrameSource.draw`), and draws are consumed in order whatever
the workers' timing. Every optimiser step takes ``fresh`` new frames from the stream and fills
the rest of its batch with frames drawn at random from the ring of the last ``ring`` frames, so
the rendering (one core per worker) keeps pace with the network on the other core.
"""

from __future__ import annotations

import multiprocessing
from collections import deque
from concurrent.futures import Future, ProcessPoolExecutor

import numpy as np

from datasets.training_frames import DrawnFrames, FrameSource
from infra.executors import worker_dies_with_parent
from infra.memory import keep_freed_memory
from ppf_tracker.samples import Sample

_SOURCE: FrameSource | None = None
_PARTS: tuple[str, ...] = ()


def samples_of(drawn: DrawnFrames, part_names: tuple[str, ...]) -> list[Sample]:
    """The frames of a draw as training samples in the category's global part order."""
    unknown = [p for p in drawn.parts if p not in part_names]
    if unknown:
        raise ValueError(f"instance {drawn.instance_id} has parts {unknown} the category lacks")
    n_parts = len(part_names)
    to_global = np.full(256, n_parts, np.int64)
    to_global[: len(drawn.parts)] = [part_names.index(p) for p in drawn.parts]
    samples = []
    for t in range(len(drawn.points)):
        poses = np.full((n_parts, 4, 4), np.nan)
        extents = np.full((n_parts, 3), np.nan)
        poses[to_global[: len(drawn.parts)]] = drawn.poses[t]
        extents[to_global[: len(drawn.parts)]] = drawn.extents[t]
        samples.append(Sample(drawn.points[t], to_global[drawn.labels[t]], poses, extents))
    return samples


def _init_worker(store_attrs: dict, category: str, instances: list[str], parts) -> None:
    """A render worker: one torch thread, the source of its draws, and an end with the
    training process (a killed ``ppfbench train`` used to leave its worker running)."""
    global _SOURCE, _PARTS
    import torch

    worker_dies_with_parent()
    keep_freed_memory()  # its frames' image-sized temporaries reuse the last frame's memory
    torch.set_num_threads(1)
    _SOURCE = FrameSource(store_attrs, category, instances)
    _PARTS = tuple(parts)


def _draw(seed: int, index: int, frames: int) -> list[Sample]:
    assert _SOURCE is not None
    return samples_of(_SOURCE.draw(seed, index, frames), _PARTS)


class SampleStream:
    """Draws ``seed``'s frames in order in ``workers`` processes (at most ``prefetch`` draws
    ahead), starting at draw ``start``.

    Args:
        store_attrs, category, instances: what is drawn (see ``FrameSource``).
        part_names: the category's global part order.
        frames: frames per draw.
    """

    def __init__(
        self,
        store_attrs: dict,
        category: str,
        instances: list[str],
        part_names: tuple[str, ...],
        seed: int,
        frames: int,
        workers: int = 1,
        start: int = 0,
        prefetch: int = 4,
    ) -> None:
        self.seed, self.frames, self.next_draw = seed, frames, start
        self._pool = ProcessPoolExecutor(
            workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_worker,
            initargs=(store_attrs, category, list(instances), tuple(part_names)),
        )
        self._pending: deque[Future] = deque()
        self._ready: deque[Sample] = deque()
        self._submitted = start
        self._prefetch = max(prefetch, workers)
        self._fill()

    def _fill(self) -> None:
        while len(self._pending) < self._prefetch:
            self._pending.append(self._pool.submit(_draw, self.seed, self._submitted, self.frames))
            self._submitted += 1

    def take(self, n: int) -> list[Sample]:
        """The next ``n`` samples of the stream (waits for the workers when needed)."""
        while len(self._ready) < n:
            self._ready.extend(self._pending.popleft().result())
            self.next_draw += 1
            self._fill()
        return [self._ready.popleft() for _ in range(n)]

    @property
    def draws_consumed(self) -> int:
        """Draws fully or partly taken (where a resumed stream starts)."""
        return self.next_draw

    def close(self) -> None:
        """Stop the workers."""
        self._pool.shutdown(wait=False, cancel_futures=True)


def draw_all(
    store_attrs: dict,
    category: str,
    instances: list[str],
    part_names: tuple[str, ...],
    seed: int,
    draws: int,
    frames: int,
    workers: int = 1,
) -> list[Sample]:
    """Draws ``0 .. draws-1`` of a stream, all at once (the fixed validation set)."""
    stream = SampleStream(
        store_attrs, category, instances, part_names, seed, frames, workers, prefetch=draws
    )
    try:
        return stream.take(draws * frames)
    finally:
        stream.close()


class SampleRing:
    """The last ``capacity`` frames of a stream; each batch is ``fresh`` new frames plus frames
    drawn uniformly from the ring."""

    def __init__(self, stream: SampleStream, capacity: int, fresh: int) -> None:
        self.stream, self.fresh = stream, fresh
        self._ring: deque[Sample] = deque(maxlen=capacity)

    def fill(self, n: int) -> list[Sample]:
        """Take ``n`` frames into the ring (before training starts); returns them."""
        new = self.stream.take(n)
        self._ring.extend(new)
        return new

    def batch(self, size: int, rng: np.random.Generator) -> list[Sample]:
        new = self.stream.take(self.fresh)
        old = [self._ring[i] for i in rng.integers(0, len(self._ring), size - len(new))]
        self._ring.extend(new)
        return new + old
