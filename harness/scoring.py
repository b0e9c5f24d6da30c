"""Score one episode against the store's ground truth: one row per scored frame and part.

This is the only place where a tracker's answer meets ground truth. Frame 0 is not scored.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from datasets.store import Store
from datasets.video_meta import JointMeta
from geometry.joints import (
    joint_motion,
    joint_state_from_poses,
    part_joint_groups,
    slide_state_from_poses,
)
from geometry.rigid import invert
from harness.episode import EpisodeResult
from metrics import (
    LOST_ROTATION_DEG,
    LOST_TRANSLATION_M,
    aabb_iou_legacy,
    joint_state_error,
    lost_frame,
    obb_iou_batch,
    rotation_error_deg,
    translation_error_m,
)


def rest_child_in_parent(
    joints: list[JointMeta], parent_pose: np.ndarray, child_pose: np.ndarray, q: np.ndarray
) -> np.ndarray:
    """(4, 4) parent_from_child with the part's joints at rest, from one ground-truth frame.

    Args:
        joints: the part's joints, one, or a slider+ part's slide and turn (in that order).
        q: (len(joints),) their states in that frame.
    """
    motion = np.eye(4)
    for joint, state in zip(joints, q, strict=True):
        rest = float(np.clip(0.0, joint.lower, joint.upper))
        d, p = np.asarray(joint.axis_direction), np.asarray(joint.axis_point)
        motion = motion @ joint_motion(joint.type, d, p, state - rest)
    return invert(motion) @ invert(parent_pose) @ child_pose


def part_joint_states(
    joints: list[JointMeta], parent_poses: np.ndarray, child_poses: np.ndarray, rest: np.ndarray
) -> list[np.ndarray]:
    """Each of a part's joint states, relative to rest, read from (T, 4, 4) part poses.

    A slider+ part (a prismatic then a revolute joint, docs/PROTOCOL.md) reads its slide with
    the turn taken out (:func:`geometry.joints.slide_state_from_poses`).
    """
    if len(joints) > 1:
        if [j.type for j in joints] != ["prismatic", "revolute"]:
            raise ValueError(
                f"part {joints[0].child} has joints {[j.type for j in joints]}; a part with two "
                "joints must slide, then turn (prismatic, revolute)"
            )
        slide, turn = joints
        d_t, p_t = np.asarray(turn.axis_direction), np.asarray(turn.axis_point)
        return [
            slide_state_from_poses(
                parent_poses, child_poses, np.asarray(slide.axis_direction), p_t, rest
            ),
            joint_state_from_poses(parent_poses, child_poses, "revolute", d_t, p_t, rest),
        ]
    (joint,) = joints
    d, p = np.asarray(joint.axis_direction), np.asarray(joint.axis_point)
    return [joint_state_from_poses(parent_poses, child_poses, joint.type, d, p, rest)]


def score_episode(
    store: Store, video_id: str, method: str, privileged: bool, result: EpisodeResult
) -> pd.DataFrame:
    """The per-frame rows of docs/RESULTS.md for one method on one video."""
    meta = store.video(video_id)
    frames = result.frames[1:]
    all_gt_poses = store.read(video_id, "gt/poses")
    gt_poses = all_gt_poses[frames]
    gt_extents = store.read(video_id, "gt/extents")[frames]
    gt_q = store.read(video_id, "gt/joint_states")
    pred_poses, pred_extents = result.poses[1:], result.extents[1:]
    n_frames, n_parts = len(frames), meta.n_parts

    rot = rotation_error_deg(pred_poses[..., :3, :3], gt_poses[..., :3, :3])
    trans = translation_error_m(pred_poses[..., :3, 3], gt_poses[..., :3, 3])
    flat = (n_frames * n_parts, 4, 4)
    iou = obb_iou_batch(
        pred_poses.reshape(flat),
        pred_extents.reshape(-1, 3),
        gt_poses.reshape(flat),
        gt_extents.reshape(-1, 3),
    ).reshape(n_frames, n_parts)
    iou_legacy = aabb_iou_legacy(
        pred_poses.reshape(flat),
        pred_extents.reshape(-1, 3),
        gt_poses.reshape(flat),
        gt_extents.reshape(-1, 3),
    ).reshape(n_frames, n_parts)

    # joint_err / joint_type: the part's (first) joint; joint2_*: a slider+ part's turn
    joint_err = np.full((2, n_frames, n_parts), np.nan)
    joint_type = [[""] * n_parts, [""] * n_parts]
    for ids in part_joint_groups([joint.child for joint in meta.joints]):
        joints = [meta.joints[j] for j in ids]
        p, c = joints[0].parent, joints[0].child
        rest = rest_child_in_parent(joints, all_gt_poses[0, p], all_gt_poses[0, c], gt_q[0, ids])
        q_pred = part_joint_states(joints, pred_poses[:, p], pred_poses[:, c], rest)
        q_true = part_joint_states(joints, gt_poses[:, p], gt_poses[:, c], rest)
        for i, joint in enumerate(joints):
            joint_err[i, :, c] = joint_state_error(q_pred[i], q_true[i], joint.type)
            joint_type[i][c] = joint.type

    lost = np.zeros((n_frames, n_parts), dtype=bool)
    for k in range(n_parts):
        first = lost_frame(rot[:, k], trans[:, k], LOST_ROTATION_DEG, LOST_TRANSLATION_M)
        if first is not None:
            lost[first:, k] = True
    step_ms = result.step_ns[1:] / 1e6 if result.timed else np.full(len(frames), np.nan)
    if result.failed_at is not None:  # PROTOCOL.md "Failures": held answers, every part lost
        lost[result.failed_at - 1 :] = True
        step_ms[result.failed_at - 1 :] = np.nan  # not run: no time
    return pd.DataFrame(
        {
            "dataset": store.attrs["dataset"],
            "category": meta.category,
            "instance": meta.instance_id,
            "video": video_id,
            "method": method,
            "privileged": privileged,
            "frame": np.repeat(frames, n_parts),
            "part": np.tile(np.arange(n_parts), n_frames),
            "part_name": np.tile(np.array(meta.parts, dtype=object), n_frames),
            "rot_err_deg": rot.ravel(),
            "trans_err_m": trans.ravel(),
            "iou_3d_pct": iou.ravel(),
            "iou_aabb_legacy_pct": iou_legacy.ravel(),
            "joint_err": joint_err[0].ravel(),
            "joint_type": np.tile(np.array(joint_type[0], dtype=object), n_frames),
            "joint2_err": joint_err[1].ravel(),
            "joint2_type": np.tile(np.array(joint_type[1], dtype=object), n_frames),
            "step_ms": np.repeat(step_ms, n_parts),
            "lost": lost.ravel(),
        }
    )
