"""metrics: pure functions that score tracked part poses (PROTOCOL.md "Scoring").

Imports nothing of ours but `geometry`; numpy and scipy underneath.
"""

from metrics.accuracy import (
    ACCURACY_THRESHOLDS,
    accuracy,
    accuracy_at_thresholds,
    accuracy_curve,
)
from metrics.box_iou import aabb_iou_legacy, obb_iou, obb_iou_batch
from metrics.drift import (
    LOST_ROTATION_DEG,
    LOST_TRANSLATION_M,
    drift_slope_per_100,
    last_frame_error,
    lost_frame,
)
from metrics.joint_errors import joint_state_error
from metrics.pose_errors import pose_errors, rotation_error_deg, translation_error_m
from metrics.timing import timing_summary

__all__ = [
    "ACCURACY_THRESHOLDS",
    "LOST_ROTATION_DEG",
    "LOST_TRANSLATION_M",
    "aabb_iou_legacy",
    "accuracy",
    "accuracy_at_thresholds",
    "accuracy_curve",
    "drift_slope_per_100",
    "joint_state_error",
    "last_frame_error",
    "lost_frame",
    "obb_iou",
    "obb_iou_batch",
    "pose_errors",
    "rotation_error_deg",
    "timing_summary",
    "translation_error_m",
]
