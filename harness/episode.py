"""Run one tracker over one video: build its inputs from observation arrays, time and check its
outputs. Ground truth enters only through the perturbed initial state of PROTOCOL.md (and, for a
tracker that declares them, the part labels); it is read here and nowhere else on this path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from datasets.store import Store
from geometry.rigid import orthonormalise
from harness.perturbation import InitialState, perturb_initial_state, perturbation_rng
from trackers.protocol import (
    InitInfo,
    JointInfo,
    LabelledObservation,
    Observation,
    PartEstimates,
    Tracker,
)

ROTATION_TOLERANCE = 1e-6


class InvalidOutput(ValueError):
    """A tracker's answer the harness rejects; the message says why."""


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    """What a tracker answered on one video.

    Attributes:
        frames: (T',) int64 frame indices (0 first).
        poses: (T', K, 4, 4) float64 (frame 0: the perturbed initial poses).
        extents: (T', K, 3) float64.
        step_ns: (T',) int64 wall time of each ``step`` (0 for frame 0).
        init: the perturbed initial state the tracker was given.
    """

    frames: np.ndarray
    poses: np.ndarray
    extents: np.ndarray
    step_ns: np.ndarray
    init: InitialState


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def initial_state(store: Store, video_id: str) -> InitialState:
    """The perturbed frame-0 state of a video (the same for every method)."""
    joints = store.video(video_id).joints
    gt = store.ground_truth(video_id)
    return perturb_initial_state(
        gt["poses"][0],
        gt["extents"][0],
        np.array([j.axis_direction for j in joints], dtype=np.float64).reshape(-1, 3),
        np.array([j.axis_point for j in joints], dtype=np.float64).reshape(-1, 3),
        perturbation_rng(int(store.attrs["seed"]), video_id),
    )


class VideoObservations:
    """Every observation of a video, loaded at once (loading is not timed).

    Only the ``obs`` group is read, plus ``gt/part_labels`` when ``labelled`` is set (for a
    tracker that declares ``uses = {"part_labels"}``).
    """

    def __init__(self, store: Store, video_id: str, labelled: bool) -> None:
        obs = store.observations(video_id)
        self._points = obs["points"][:]
        self._mask = obs["mask"][:]
        self._timestamps = obs["timestamps"][:]
        unit = np.float32(store.video(video_id).depth_unit_m)
        self._depth = obs["depth"][:].astype(np.float32) * unit
        self._labels = store.ground_truth(video_id)["part_labels"][:] if labelled else None

    @property
    def n_frames(self) -> int:
        return len(self._points)

    def __getitem__(self, t: int) -> Observation:
        fields = dict(
            frame=int(t),
            timestamp=float(self._timestamps[t]),
            points=_readonly(self._points[t]),
            depth=_readonly(self._depth[t]),
            mask=_readonly(self._mask[t]),
        )
        if self._labels is None:
            return Observation(**fields)
        return LabelledObservation(**fields, part_labels=_readonly(self._labels[t]))


def check_estimates(est: object, n_parts: int) -> tuple[np.ndarray, np.ndarray]:
    """Validate a tracker's answer; return float64 poses (rotations re-orthonormalised) and extents.

    Raises:
        InvalidOutput: not a PartEstimates, wrong shapes, NaN or infinity, a rotation block that
            is not orthonormal with determinant +1 within 1e-6, or extents that are not positive.
    """
    if not isinstance(est, PartEstimates):
        raise InvalidOutput(f"step returned {type(est).__name__}, not PartEstimates")
    poses = np.asarray(est.poses, dtype=np.float64)
    extents = np.asarray(est.extents, dtype=np.float64)
    if poses.shape != (n_parts, 4, 4):
        raise InvalidOutput(f"poses have shape {poses.shape}, expected {(n_parts, 4, 4)}")
    if extents.shape != (n_parts, 3):
        raise InvalidOutput(f"extents have shape {extents.shape}, expected {(n_parts, 3)}")
    if not (np.isfinite(poses).all() and np.isfinite(extents).all()):
        raise InvalidOutput("poses or extents contain NaN or infinity")
    if not np.allclose(poses[:, 3], [0, 0, 0, 1], atol=ROTATION_TOLERANCE):
        raise InvalidOutput("a pose's last row is not [0, 0, 0, 1]")
    rot = poses[:, :3, :3]
    gram = np.einsum("kji,kjl->kil", rot, rot)
    if np.abs(gram - np.eye(3)).max() > ROTATION_TOLERANCE or (
        np.abs(np.linalg.det(rot) - 1.0).max() > ROTATION_TOLERANCE
    ):
        raise InvalidOutput("a rotation block is not orthonormal with determinant +1 (within 1e-6)")
    if (extents <= 0).any():
        raise InvalidOutput("extents must be positive")
    poses = poses.copy()
    poses[:, :3, :3] = orthonormalise(rot)
    return poses, extents


def run_episode(
    tracker: Tracker, store: Store, video_id: str, frame_stride: int = 1
) -> EpisodeResult:
    """Reset the tracker on frame 0 and step it through every ``frame_stride``-th frame.

    Raises:
        InvalidOutput: from :func:`check_estimates`; any exception of the tracker propagates.
    """
    meta = store.video(video_id)
    labelled = "part_labels" in getattr(tracker, "uses", frozenset())
    observations = VideoObservations(store, video_id, labelled)
    init = initial_state(store, video_id)
    joints = tuple(
        JointInfo(
            name=j.name,
            type=j.type,
            parent=j.parent,
            child=j.child,
            axis_direction=_readonly(init.axis_directions[i]),
            axis_point=_readonly(init.axis_points[i]),
        )
        for i, j in enumerate(meta.joints)
    )
    n_parts = meta.n_parts
    tracker.reset(
        InitInfo(
            dataset=str(store.attrs["dataset"]),
            category=meta.category,
            part_names=meta.parts,
            joints=joints,
            intrinsics=meta.intrinsics,
            observation=observations[0],
            part_poses=_readonly(init.poses.copy()),
            part_extents=_readonly(init.extents.copy()),
        )
    )
    frames = np.arange(0, observations.n_frames, frame_stride, dtype=np.int64)
    poses = np.empty((len(frames), n_parts, 4, 4))
    extents = np.empty((len(frames), n_parts, 3))
    step_ns = np.zeros(len(frames), dtype=np.int64)
    poses[0], extents[0] = init.poses, init.extents
    for i, t in enumerate(frames[1:], start=1):
        obs = observations[t]
        start = time.perf_counter_ns()
        est = tracker.step(obs)
        step_ns[i] = time.perf_counter_ns() - start
        try:
            poses[i], extents[i] = check_estimates(est, n_parts)
        except InvalidOutput as exc:
            raise InvalidOutput(f"frame {t}: {exc}") from None
    return EpisodeResult(frames, poses, extents, step_ns, init)
