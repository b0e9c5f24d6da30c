"""Joint state errors (PROTOCOL.md "Scoring": joint state error); the joint states themselves are
read from part poses by :func:`geometry.joints.joint_state_from_poses`."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from geometry.joints import JointType, check_joint_type


def joint_state_error(pred_state: ArrayLike, gt_state: ArrayLike, joint_type: JointType):
    """Joint state error: degrees for revolute joints, metres for prismatic ones.

    Args:
        pred_state: (...,) predicted states, radians or metres.
        gt_state: (...,) true states, broadcastable.
        joint_type: ``"revolute"`` or ``"prismatic"``.

    Returns:
        (...,) float64: revolute ``|pred - gt|`` wrapped to [0, 180] degrees (an angle and the
        same angle plus a full turn are the same state); prismatic ``|pred - gt|`` metres.
    """
    check_joint_type(joint_type)
    diff = np.asarray(pred_state, dtype=np.float64) - np.asarray(gt_state, dtype=np.float64)
    if joint_type == "prismatic":
        return np.abs(diff)
    wrapped = np.remainder(diff + np.pi, 2.0 * np.pi) - np.pi  # [-pi, pi)
    return np.degrees(np.abs(wrapped))


__all__ = ["joint_state_error"]
