"""``ppf-tracker`` and its ablations: adapters from the harness's types to ``ppf_tracker``.

- ``ppf-tracker``: dynamic keyframes, kinematic refinement (the full method);
- ``ppf-tracker/kf-none``: the previous frame's estimate is always the reference (chained);
- ``ppf-tracker/kf-fixed``: a new keyframe every 15 tracked frames;
- ``ppf-tracker/kf-dynamic``: the paper's energy rule (the same configuration as the full
  method, registered under the ablation's name so Table 2 lists it);
- ``ppf-tracker/no-kin``: dynamic keyframes, no kinematic term.

Each loads the checkpoint of the video's (dataset, category) from ``ppf_tracker/checkpoints``,
or from the folder named by the environment variable ``PPFBENCH_CHECKPOINTS`` when it is set.
"""

from __future__ import annotations

import dataclasses
import os
from functools import lru_cache
from pathlib import Path
from typing import ClassVar

from baselines.protocol import InitInfo, Observation, PartEstimates
from baselines.registry import register
from ppf_tracker.checkpoint import CHECKPOINT_DIR, Checkpoint, load_checkpoint
from ppf_tracker.kinematics import Joint
from ppf_tracker.refine import RefineConfig
from ppf_tracker.tracker import PPFTracker, TrackerConfig

CHECKPOINTS_ENV = "PPFBENCH_CHECKPOINTS"


def checkpoint_dir() -> Path:
    """The folder checkpoints are read from (``$PPFBENCH_CHECKPOINTS`` or the committed one)."""
    return Path(os.environ.get(CHECKPOINTS_ENV) or CHECKPOINT_DIR)


@lru_cache(maxsize=16)
def _checkpoint(folder: str, dataset: str, category: str) -> Checkpoint:
    return load_checkpoint(Path(folder) / dataset / f"{category}.pt")


class _PpfAdapter:
    name: ClassVar[str]
    uses: ClassVar[frozenset[str]] = frozenset()
    config: ClassVar[TrackerConfig] = TrackerConfig()

    def reset(self, init: InitInfo) -> None:
        ckpt = _checkpoint(str(checkpoint_dir()), init.dataset, init.category)
        self._tracker = PPFTracker(ckpt, self.config.for_dataset(init.dataset))
        joints = [
            Joint(j.type, j.parent, j.child, j.axis_direction, j.axis_point) for j in init.joints
        ]
        self._tracker.reset(
            init.observation.points,
            init.part_names,
            init.part_poses,
            init.part_extents,
            joints,
            init.observation.timestamp,
        )

    def step(self, obs: Observation) -> PartEstimates:
        poses, extents = self._tracker.step(obs.points, obs.timestamp)
        return PartEstimates(poses, extents)


@register("ppf-tracker")
class PpfTracker(_PpfAdapter):
    """PPF-Tracker: dynamic keyframes and kinematic refinement."""

    name: ClassVar[str] = "ppf-tracker"


@register("ppf-tracker/kf-none")
class PpfTrackerKfNone(_PpfAdapter):
    """Ablation: no keyframes; every frame is the next one's reference."""

    name: ClassVar[str] = "ppf-tracker/kf-none"
    config: ClassVar[TrackerConfig] = TrackerConfig().with_keyframes(mode="none")


@register("ppf-tracker/kf-fixed")
class PpfTrackerKfFixed(_PpfAdapter):
    """Ablation: a new keyframe every 15 tracked frames."""

    name: ClassVar[str] = "ppf-tracker/kf-fixed"
    config: ClassVar[TrackerConfig] = TrackerConfig().with_keyframes(mode="fixed", interval=15)


@register("ppf-tracker/kf-dynamic")
class PpfTrackerKfDynamic(_PpfAdapter):
    """Ablation row of the full method: the paper's dynamic keyframe rule."""

    name: ClassVar[str] = "ppf-tracker/kf-dynamic"


@register("ppf-tracker/no-kin")
class PpfTrackerNoKin(_PpfAdapter):
    """Ablation: dynamic keyframes, no kinematic term in the refinement."""

    name: ClassVar[str] = "ppf-tracker/no-kin"
    config: ClassVar[TrackerConfig] = dataclasses.replace(
        TrackerConfig(), refine=RefineConfig(use_kinematics=False)
    )
