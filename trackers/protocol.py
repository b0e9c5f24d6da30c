"""What a tracker receives and returns (PROTOCOL.md), and the Tracker protocol itself.

The types carry exactly the fields PROTOCOL.md lists and nothing else: there is no field through
which a ground-truth pose, part label, canonical shape, joint state or future frame could reach a
tracker. The privileged inputs (:data:`PRIVILEGED_INPUTS`) exist only on
:class:`PrivilegedInitInfo` and :class:`PrivilegedObservation`, which the harness builds only for
a tracker that declares them in ``uses``, and only with the inputs it declares.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np

from geometry.camera import Intrinsics

PRIVILEGED_INPUTS = frozenset({"part_labels", "canonical_parts", "keyframe_reset"})
"""Every privileged input a tracker may declare in ``uses`` (PROTOCOL.md "Privileged inputs")."""

KEYFRAME_RESET_EVERY = 15
"""``keyframe_reset``: the ground-truth poses arrive with every 15th served frame (as the
authors' released evaluation resets its keyframes every 15 frames)."""


@dataclass(frozen=True, eq=False)
class JointInfo:
    """One joint of the kinematic tree, as a tracker sees it.

    Attributes:
        name: the joint's name.
        type: ``"revolute"`` or ``"prismatic"``.
        parent, child: part indices. A part that slides and turns (``slider+``) is the child
            of two consecutive joints with the same parent: the slide (prismatic), then the
            turn (revolute, its axis point given with the slide at rest); docs/PROTOCOL.md
            "The kinematic tree".
        axis_direction: (3,) float64 unit vector in the parent part's frame, **perturbed**.
        axis_point: (3,) float64 metres, a point on the axis in the parent part's frame,
            **perturbed**.
    """

    name: str
    type: Literal["revolute", "prismatic"]
    parent: int
    child: int
    axis_direction: np.ndarray
    axis_point: np.ndarray


@dataclass(frozen=True, eq=False)
class Observation:
    """One frame, built only from the store's observation arrays.

    Attributes:
        frame: frame index in the video.
        timestamp: seconds.
        points: (N, 3) float32 metres, camera frame: the object's cropped point cloud.
        depth: (H, W) float32 metres (0 = no return).
        mask: (H, W) bool, the object's instance mask.
    """

    frame: int
    timestamp: float
    points: np.ndarray
    depth: np.ndarray
    mask: np.ndarray


@dataclass(frozen=True, eq=False)
class PrivilegedObservation(Observation):
    """An observation with the privileged inputs its tracker declared (the others are None).

    Attributes:
        part_labels: (N,) uint8, the part index of every point (``part_labels``).
        keyframe_poses: (K, 4, 4) float64 ground-truth camera_from_part of this frame, on every
            :data:`KEYFRAME_RESET_EVERY`-th served frame only (``keyframe_reset``).
    """

    part_labels: np.ndarray | None = None
    keyframe_poses: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class InitInfo:
    """What a tracker gets at ``reset`` (frame 0).

    Attributes:
        dataset: the store's dataset name, e.g. ``"pm_videos"`` (a category name such as
            ``"drawer"`` exists in several datasets, with different objects).
        category: e.g. ``"laptop"``.
        part_names: K names in table order.
        joints: the kinematic tree (axes perturbed).
        intrinsics: the camera.
        observation: frame 0 (a :class:`PrivilegedObservation` for a tracker of part labels).
        part_poses: (K, 4, 4) float64 camera_from_part at frame 0, **perturbed**.
        part_extents: (K, 3) float64 metres, **perturbed**.
    """

    dataset: str
    category: str
    part_names: tuple[str, ...]
    joints: tuple[JointInfo, ...]
    intrinsics: Intrinsics
    observation: Observation
    part_poses: np.ndarray
    part_extents: np.ndarray


@dataclass(frozen=True, eq=False)
class PrivilegedInitInfo(InitInfo):
    """``InitInfo`` with the privileged inputs its tracker declared.

    Attributes:
        canonical_parts: per part, (M, 3) float32 ground-truth surface points in the part's own
            frame, metres (``canonical_parts``), or None.
    """

    canonical_parts: tuple[np.ndarray, ...] | None = None


@dataclass(frozen=True, eq=False)
class PartEstimates:
    """A tracker's answer for one frame.

    Attributes:
        poses: (K, 4, 4) float64 camera_from_part.
        extents: (K, 3) float64 metres, positive.
        joint_states: optional (J,) float64 (radians or metres); not scored directly (the
            harness scores joint states from the part poses).
    """

    poses: np.ndarray
    extents: np.ndarray
    joint_states: np.ndarray | None = None


@runtime_checkable
class Tracker(Protocol):
    """A method under test. One instance tracks one video at a time.

    Its name is its row in :data:`trackers.methods.METHODS` (or its entry point's name), not an
    attribute of the tracker.

    Attributes:
        uses: privileged inputs the method needs (a subset of :data:`PRIVILEGED_INPUTS`);
            empty for an honest method. Tables mark privileged rows with a dagger.
    """

    uses: frozenset[str]

    def reset(self, init: InitInfo) -> None:
        """Start a new video."""
        ...

    def step(self, obs: Observation) -> PartEstimates:
        """Estimate every part's pose and extents for a frame after frame 0."""
        ...
