"""PPF-Tracker behind the Tracker protocol: from the harness's types to ``ppf_tracker``.

One class serves the full method and its ablations (rows of :data:`trackers.methods.METHODS`
with other options). Each video loads the checkpoint of its (dataset, category) from
``checkpoints`` (default: the committed ``ppf_tracker/checkpoints``).
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from pathlib import Path
from typing import Literal

from ppf_tracker.checkpoint import CHECKPOINT_DIR, Checkpoint, load_checkpoint
from ppf_tracker.kinematics import Joint
from ppf_tracker.tracker import PPFTracker, TrackerConfig
from trackers.protocol import InitInfo, Observation, PartEstimates


@lru_cache(maxsize=16)
def _checkpoint(folder: str, dataset: str, category: str) -> Checkpoint:
    return load_checkpoint(Path(folder) / dataset / f"{category}.pt")


class PpfTracker:
    """PPF-Tracker: point-pair voting, keyframes and kinematic refinement.

    Args:
        keyframes: ``dynamic`` (the paper's energy rule), ``fixed`` (every
            ``keyframe_interval`` tracked frames) or ``none`` (the previous frame is always the
            reference).
        keyframe_interval: frames between keyframes in ``fixed`` mode.
        kinematics: False drops the kinematic term of the refinement.
        checkpoints: the folder of ``DATASET/CATEGORY.pt`` checkpoints; None: the committed one.
    """

    uses: frozenset[str] = frozenset()

    def __init__(
        self,
        keyframes: Literal["none", "fixed", "dynamic"] = "dynamic",
        keyframe_interval: int = 15,
        kinematics: bool = True,
        checkpoints: str | None = None,
    ) -> None:
        base = TrackerConfig().with_keyframes(mode=keyframes, interval=keyframe_interval)
        self.config = dataclasses.replace(
            base, refine=dataclasses.replace(base.refine, use_kinematics=kinematics)
        )
        self.checkpoints = str(checkpoints or CHECKPOINT_DIR)

    def reset(self, init: InitInfo) -> None:
        ckpt = _checkpoint(self.checkpoints, init.dataset, init.category)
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
