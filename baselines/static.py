"""``static``: keeps the initial estimate for the whole video, the floor every method must beat."""

from __future__ import annotations

from trackers.protocol import InitInfo, Observation, PartEstimates


class StaticTracker:
    """Returns the (perturbed) frame-0 poses and extents at every frame."""

    uses: frozenset[str] = frozenset()

    def reset(self, init: InitInfo) -> None:
        self._estimate = PartEstimates(init.part_poses.copy(), init.part_extents.copy())

    def step(self, obs: Observation) -> PartEstimates:
        return self._estimate
