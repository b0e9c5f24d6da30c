"""Wall time of each stage of PPF-Tracker's frame, for ``make bench``'s per-stage profile.

The clock only reads ``time.perf_counter_ns`` around the stages; it changes no result.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

STAGES = (
    "prediction",
    "support",
    "inputs",
    "encoder",
    "segmentation",
    "pairs",
    "pair_head",
    "voting",
    "observed",
    "icp_align",
    "refinement",
    "relocalise",
    "keyframe_energy",
    "model_fusion",
)
"""The stages of one tracked frame, in the order they run:

prediction (the child parts moved on by their last motion), support (support-plane
removal), inputs (subsampling and normals), encoder (the point network),
segmentation (part assignment from the mask and the model distances), pairs (pair sampling),
pair_head (the pair head's distributions), voting (rotation and translation votes, extents),
observed (each part's points for the refinement), icp_align (open3d ICP from the previous pose),
refinement (the kinematic refinement, both starts), relocalise (the joint search of the child
parts against the depth image), keyframe_energy (the dynamic rule's energy)
and model_fusion (growing a part model at a new keyframe)."""


class StageClock:
    """Milliseconds per stage, one dict per tracked frame (``frames``)."""

    def __init__(self) -> None:
        self.frames: list[dict[str, float]] = []

    def new_frame(self) -> None:
        """Start timing a frame: every stage at 0 ms."""
        self.frames.append(dict.fromkeys(STAGES, 0.0))

    @contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        """Add the wall time of the ``with`` block to ``stage`` of the current frame."""
        start = time.perf_counter_ns()
        try:
            yield
        finally:
            if self.frames:
                self.frames[-1][stage] += (time.perf_counter_ns() - start) / 1e6
