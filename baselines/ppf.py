"""PPF-Tracker behind the Tracker protocol: from the harness's types to ``ppf_tracker``.

One class serves the full method and its ablations (rows of :data:`trackers.methods.METHODS`
with other options). Each video loads the checkpoint of its (dataset, category) from
``checkpoints`` (default: the committed ``ppf_tracker/checkpoints``).
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

from ppf_tracker.checkpoint import (
    CHECKPOINT_DIR,
    Checkpoint,
    load_checkpoint,
    validation_rotation_deg,
)
from ppf_tracker.kinematics import Joint
from ppf_tracker.settings import TrackerConfig
from ppf_tracker.tracker import PPFTracker
from trackers.protocol import InitInfo, Observation, PartEstimates


@lru_cache(maxsize=16)
def _checkpoint(path: Path) -> tuple[Checkpoint, float | None]:
    """A checkpoint and its network's validation rotation error (degrees; None: unrecorded)."""
    return load_checkpoint(path), validation_rotation_deg(path)


class PpfTracker:
    """PPF-Tracker: point-pair voting, keyframes and kinematic refinement.

    Args:
        keyframes: ``dynamic`` (the paper's energy rule; a prismatic child part takes every
            frame, ``TrackerConfig.sliding_keyframes``), ``fixed`` (every ``keyframe_interval``
            tracked frames) or ``none`` (the previous frame is always the reference); the
            ablations' ``fixed`` and ``none`` apply to every part.
        keyframe_interval: frames between keyframes in ``fixed`` mode.
        kinematics: False drops the kinematic term of the refinement.
        canonical: the part models are the ground-truth canonical part clouds (privileged:
            declares ``canonical_parts``), as the paper's energies assume.
        keyframe_reset: take the ground-truth poses every 15 frames as every part's pose and
            keyframe (privileged: declares ``keyframe_reset``), as the authors' released
            evaluation does.
        relocalise: search lost child parts along their joints against the depth image
            (``ppf_tracker/relocalise.py``; off in the full method).
        checkpoints: the folder of ``DATASET/CATEGORY.pt`` checkpoints; None: the committed one.
        settings: ``TrackerConfig`` fields by dotted name (``{"refine.iterations": 3}``; see
            :meth:`TrackerConfig.with_settings`), set after the dataset's own settings and
            before the network's vote sigma (``evaluate --settings``: validation sweeps).
    """

    def __init__(
        self,
        keyframes: Literal["none", "fixed", "dynamic"] = "dynamic",
        keyframe_interval: int = 15,
        kinematics: bool = True,
        canonical: bool = False,
        keyframe_reset: bool = False,
        checkpoints: str | None = None,
        relocalise: bool = False,
        settings: dict[str, Any] | None = None,
    ) -> None:
        self.uses: frozenset[str] = frozenset(
            name
            for name, on in (("canonical_parts", canonical), ("keyframe_reset", keyframe_reset))
            if on
        )
        base = TrackerConfig().with_keyframes(mode=keyframes, interval=keyframe_interval)
        if keyframes != "dynamic":  # an ablation's keyframe rule is every part's
            base = dataclasses.replace(base, sliding_keyframes=None)
        self.config = dataclasses.replace(
            base,
            refine=dataclasses.replace(base.refine, use_kinematics=kinematics),
            relocalise=dataclasses.replace(base.relocalise, enabled=relocalise),
        )
        self.checkpoints = str(checkpoints or CHECKPOINT_DIR)
        self.settings = dict(settings or {})
        self.config.with_settings(self.settings)  # a bad name or value fails here, at make

    @property
    def stage_frames(self) -> list[dict[str, float]]:
        """Milliseconds per stage of every tracked frame of the current video
        (:mod:`ppf_tracker.stage_clock`; ``make bench`` prints their medians)."""
        tracker = getattr(self, "_tracker", None)
        return list(tracker.clock.frames) if tracker is not None else []

    def reset(self, init: InitInfo) -> None:
        ckpt, validation_deg = _checkpoint(
            Path(self.checkpoints) / init.dataset / f"{init.category}.pt"
        )
        config = (
            self.config.for_dataset(init.dataset)
            .with_settings(self.settings)
            .for_network(validation_deg)
        )
        self._tracker = PPFTracker(ckpt, config)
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
            getattr(init, "canonical_parts", None) if "canonical_parts" in self.uses else None,
            init.intrinsics,
        )

    def step(self, obs: Observation) -> PartEstimates:
        reset = getattr(obs, "keyframe_poses", None) if "keyframe_reset" in self.uses else None
        poses, extents = self._tracker.step(obs.points, obs.timestamp, reset, obs.depth, obs.mask)
        return PartEstimates(poses, extents)
