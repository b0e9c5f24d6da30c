"""Run one tracker over one video: build its inputs from observation arrays, time and check its
outputs. Ground truth enters only through the perturbed initial state of PROTOCOL.md and, for a
tracker that declares them, the privileged inputs (the part labels, the canonical part clouds,
the ground-truth reset every 15 frames); it is read here and nowhere else on this path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from datasets.store import Store
from geometry.rigid import orthonormalise
from harness.perturbation import InitialState, perturb_initial_state, perturbation_rng
from harness.tracker_process import TrackerFailed
from trackers.protocol import (
    KEYFRAME_RESET_EVERY,
    PRIVILEGED_INPUTS,
    InitInfo,
    JointInfo,
    Observation,
    PartEstimates,
    PrivilegedInitInfo,
    PrivilegedObservation,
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
        step_ns: (T',) int64 wall time of each ``step`` (0 for frame 0 and for the frames
            after a failure, which were not run).
        init: the perturbed initial state the tracker was given.
        reset_ns: wall time of ``reset``.
        handed_out: the privileged inputs the tracker was handed (its row's dagger).
        failed_at: the index into ``frames`` from which the tracker gave no valid answer (it
            raised, answered wrongly or its process ended), or None; from there on ``poses``
            and ``extents`` hold its last valid answer (PROTOCOL.md "Failures").
        failure: what went wrong, one line, or None.
        timed: False for predictions made elsewhere (``ppfbench score``): no step has a time.
    """

    frames: np.ndarray
    poses: np.ndarray
    extents: np.ndarray
    step_ns: np.ndarray
    init: InitialState
    reset_ns: int = 0
    handed_out: frozenset[str] = frozenset()
    failed_at: int | None = None
    failure: str | None = None
    timed: bool = True


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _frame_copy(a: np.ndarray) -> np.ndarray:
    """A read-only copy owning its memory (``.base`` is None): one frame, not a view."""
    out = np.array(a, copy=True, order="C")
    out.setflags(write=False)
    return out


def _depth_in_metres(depth: np.ndarray, unit: np.float32) -> np.ndarray:
    """(H, W) float32 metres from a stored frame in units of ``unit``; read-only, memory of its
    own (like :func:`_frame_copy`)."""
    out = depth.astype(np.float32)
    out *= unit
    out.setflags(write=False)
    return out


def initial_state(store: Store, video_id: str) -> InitialState:
    """The perturbed frame-0 state of a video (the same for every method)."""
    joints = store.video(video_id).joints
    return perturb_initial_state(
        store.read(video_id, "gt/poses", [0])[0],
        store.read(video_id, "gt/extents", [0])[0],
        np.array([j.axis_direction for j in joints], dtype=np.float64).reshape(-1, 3),
        np.array([j.axis_point for j in joints], dtype=np.float64).reshape(-1, 3),
        perturbation_rng(int(store.attrs["seed"]), video_id),
    )


class VideoObservations:
    """The observations of the frames a tracker is served, loaded at once (not timed).

    Only those frames are read, only from the ``obs`` group, plus what the tracker declared in
    ``uses``: ``gt/part_labels`` of those frames, and for ``keyframe_reset`` the ground-truth
    poses of every :data:`KEYFRAME_RESET_EVERY`-th served frame; each checked against the
    checksums written with the video. Every array a
    tracker is handed holds its one frame, in memory of its own (no view of the video).
    """

    def __init__(
        self, store: Store, video_id: str, uses: frozenset[str], frames: np.ndarray
    ) -> None:
        self._index = {int(t): i for i, t in enumerate(frames)}
        self._uses = uses
        self._points = store.read(video_id, "obs/points", frames)
        self._mask = store.read(video_id, "obs/mask", frames)
        self._timestamps = store.read(video_id, "obs/timestamps", frames)
        # kept as stored (uint16) and converted to metres frame by frame as served: half the
        # memory of the video in float32, and no whole-video temporaries
        self._depth = store.read(video_id, "obs/depth", frames)
        self._depth_unit = np.float32(store.video(video_id).depth_unit_m)
        labelled = "part_labels" in uses
        self._labels = store.read(video_id, "gt/part_labels", frames) if labelled else None
        self._resets: dict[int, np.ndarray] = {}
        if "keyframe_reset" in uses:
            at = frames[KEYFRAME_RESET_EVERY::KEYFRAME_RESET_EVERY]
            if len(at):
                poses = store.read(video_id, "gt/poses", at)
                self._resets = {int(t): poses[j] for j, t in enumerate(at)}

    def __getitem__(self, t: int) -> Observation:
        i = self._index[int(t)]
        fields = dict(
            frame=int(t),
            timestamp=float(self._timestamps[i]),
            points=_frame_copy(self._points[i]),
            depth=_depth_in_metres(self._depth[i], self._depth_unit),
            mask=_frame_copy(self._mask[i]),
        )
        if self._labels is None and "keyframe_reset" not in self._uses:
            return Observation(**fields)
        labels = None if self._labels is None else _frame_copy(self._labels[i])
        reset = self._resets.get(int(t))
        return PrivilegedObservation(
            **fields,
            part_labels=labels,
            keyframe_poses=None if reset is None else _frame_copy(reset),
        )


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


def _reason(exc: Exception) -> str:
    text = str(exc) if isinstance(exc, TrackerFailed) else f"{type(exc).__name__}: {exc}"
    return text.splitlines()[0][:500] if text else type(exc).__name__


def run_episode(
    tracker: Tracker, store: Store, video_id: str, frame_stride: int = 1
) -> EpisodeResult:
    """Reset the tracker on frame 0 and step it through every ``frame_stride``-th frame.

    A tracker that raises, answers something :func:`check_estimates` refuses, or whose process
    ends does not stop the episode early: the failure is recorded in the result and its last
    valid answer (the initial state, if it failed at ``reset``) is held for every later frame.
    """
    meta = store.video(video_id)
    uses = frozenset(getattr(tracker, "uses", frozenset())) & PRIVILEGED_INPUTS
    failed_at, failure = None, None
    canonical = None
    if "canonical_parts" in uses:
        if store.has(video_id, "gt/canonical_points"):
            canonical = tuple(_frame_copy(c) for c in store.read(video_id, "gt/canonical_points"))
        else:
            failed_at, failure = (
                1,
                (
                    "reset: the store has no canonical part points (gt/canonical_points); "
                    "generate it again with this version to evaluate a canonical_parts tracker"
                ),
            )
            uses = uses - {"canonical_parts"}
    frames = np.arange(0, meta.n_frames, frame_stride, dtype=np.int64)
    observations = VideoObservations(store, video_id, uses, frames)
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
    poses = np.empty((len(frames), n_parts, 4, 4))
    extents = np.empty((len(frames), n_parts, 3))
    step_ns = np.zeros(len(frames), dtype=np.int64)
    poses[0], extents[0] = init.poses, init.extents
    common = dict(
        dataset=str(store.attrs["dataset"]),
        category=meta.category,
        part_names=meta.parts,
        joints=joints,
        intrinsics=meta.intrinsics,
        observation=observations[0],
        part_poses=_readonly(init.poses.copy()),
        part_extents=_readonly(init.extents.copy()),
    )
    info = (
        InitInfo(**common)
        if canonical is None
        else PrivilegedInitInfo(**common, canonical_parts=canonical)
    )
    start = time.perf_counter_ns()
    if failed_at is None:
        try:
            tracker.reset(info)
        except Exception as exc:  # recorded; the initial state is held
            failed_at, failure = 1, f"reset: {_reason(exc)}"
    reset_ns = time.perf_counter_ns() - start
    for i, t in enumerate(frames[1:], start=1):
        if failed_at is not None:
            break
        obs = observations[t]
        start = time.perf_counter_ns()
        try:
            est = tracker.step(obs)
            step_ns[i] = time.perf_counter_ns() - start
            poses[i], extents[i] = check_estimates(est, n_parts)
        except Exception as exc:
            step_ns[i] = 0
            failed_at, failure = i, f"frame {t}: {_reason(exc)}"
    if failed_at is not None:
        poses[failed_at:] = poses[failed_at - 1]
        extents[failed_at:] = extents[failed_at - 1]
    return EpisodeResult(frames, poses, extents, step_ns, init, reset_ns, uses, failed_at, failure)
