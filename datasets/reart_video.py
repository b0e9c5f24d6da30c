"""One ReArt sequence as one store video: its attributes and its observation and ground-truth
arrays, as :func:`datasets.store.write_video` takes them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from datasets.reart_kinematics import link_tracks, part_kinematics, rest_poses
from datasets.reart_observations import depth_and_part_images, observed_part_bounds, sample_points
from datasets.reart_sequence import Sequence
from datasets.store import DEPTH_UNIT_M
from datasets.video import video_rng
from datasets.video_meta import JointMeta, VideoMeta

RENDERER = "real (imported)"
PART_FRAMES = "estimated: boxes of the observed points over all frames, rest = frame 0"


@dataclass(frozen=True, eq=False)
class ReartVideo:
    """What one sequence writes into the store.

    Attributes:
        attrs: the video group's attributes (JSON).
        obs: observation arrays by name (``datasets.store.OBS_ARRAYS``).
        gt: ground-truth arrays by name (``datasets.store.GT_ARRAYS``).
        depth_beyond_range_px: depth pixels beyond the store's range, stored as 0.
    """

    attrs: dict
    obs: dict
    gt: dict
    depth_beyond_range_px: int


def build_video(seq: Sequence, n_points: int, seed: int, split: str, video_id: str) -> ReartVideo:
    """Decode, estimate and sample everything one sequence's video holds.

    Args:
        seq: the sequence (checked).
        n_points: points sampled per frame.
        seed: the store's seed (the points are drawn by category and sequence name).
        split: ``"train"`` or ``"test"``.
        video_id: the video's name in the store.

    Raises:
        ReartImportError: a depth PNG that cannot be decoded, a part without depth in any
            frame, or a frame without a depth pixel on the object.
    """
    frames, intr = seq.frames, seq.frames[0].intrinsics
    T, K = len(frames), len(seq.part_roots)
    links = link_tracks(seq)
    rest = rest_poses(links)
    depth, part_image, beyond = depth_and_part_images(seq)
    lo, hi = observed_part_bounds(seq, depth, part_image, links, rest)
    kin = part_kinematics(seq, links, rest, lo, hi)
    rng = video_rng(seed, seq.category, seq.name, 0)
    points, labels = sample_points(seq, depth, part_image, n_points, rng)

    stamps = [f.timestamp for f in frames]
    timestamps = np.array(stamps) if stamps[0] is not None else np.arange(T) / seq.fps
    camera_poses = (
        np.stack([f.camera_pose for f in frames])
        if frames[0].camera_pose is not None
        else np.broadcast_to(np.eye(4), (T, 4, 4))
    )
    meta = VideoMeta(
        video_id=video_id,
        category=seq.category,
        instance_id=seq.name,
        split=split,
        video_index=0,
        n_frames=T,
        n_points=n_points,
        fps=seq.fps,
        parts=tuple(seq.part_roots),
        joints=tuple(JointMeta.from_attrs(j) for j in kin.joints),
        intrinsics=intr,
        depth_unit_m=DEPTH_UNIT_M,
        renderer=RENDERER,
        extra={
            "source": {
                "format": "reart",
                "sequence": seq.name,
                "urdf_metas": seq.urdf_path.relative_to(seq.directory.parent).as_posix(),
                "urdf_id": seq.urdf_id if isinstance(seq.urdf_id, int | str) else None,
            },
            "part_frames": PART_FRAMES,
        },
    )
    obs = {
        "points": points,
        "depth": depth,
        "mask": part_image >= 0,
        "timestamps": timestamps,
    }
    gt = {
        "part_labels": labels,
        "part_id_image": part_image,
        "poses": kin.poses,
        "extents": np.broadcast_to(kin.extents, (T, K, 3)),
        "joint_states": kin.joint_states,
        "camera_poses": camera_poses,
        "object_pose": np.eye(4),
    }
    return ReartVideo(meta.to_attrs(), obs, gt, beyond)
