"""Per-frame pose errors of PROTOCOL.md "Scoring": rotation (degrees) and translation (metres).

Poses are (4, 4) ``camera_from_part`` matrices with column vectors; every computation is done in
float64 whatever the input dtype.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

SymmetryOrder = int | Literal["continuous"]


def _rotation_angle_rad(r: np.ndarray) -> np.ndarray:
    """Geodesic angle of rotation matrices, atan2 form, in [0, pi].

    Args:
        r: (..., 3, 3) float64 rotation matrices.

    Returns:
        (...,) float64 radians: ``atan2(||vee(R - R^T)|| / 2, (tr R - 1) / 2)``.
    """
    vee = np.stack(
        [
            r[..., 2, 1] - r[..., 1, 2],
            r[..., 0, 2] - r[..., 2, 0],
            r[..., 1, 0] - r[..., 0, 1],
        ],
        axis=-1,
    )
    sin = 0.5 * np.linalg.norm(vee, axis=-1)
    cos = 0.5 * (r[..., 0, 0] + r[..., 1, 1] + r[..., 2, 2] - 1.0)
    return np.arctan2(sin, cos)


def _check_rotations(r_pred: np.ndarray, r_gt: np.ndarray) -> None:
    if r_pred.shape[-2:] != (3, 3) or r_gt.shape[-2:] != (3, 3):
        raise ValueError(
            f"rotations must have shape (..., 3, 3), got {r_pred.shape} and {r_gt.shape}"
        )


def rotation_error_deg(
    r_pred: ArrayLike,
    r_gt: ArrayLike,
    symmetry_axis: ArrayLike | None = None,
    symmetry_order: SymmetryOrder | None = None,
) -> np.ndarray:
    """Geodesic rotation error, never folded.

    The angle of ``R = R_pred^T R_gt``, computed in float64 as
    ``atan2(||vee(R - R^T)|| / 2, (tr R - 1) / 2)``. Unlike ``arccos((tr R - 1) / 2)`` this form
    is accurate for tiny angles (where the cosine is within rounding of 1) and near 180 degrees,
    and an error of 180 degrees is reported as 180 (no folding to [0, 90]).

    A part may declare a symmetry axis: then, and only then, the error is the minimum over its
    symmetry group ``{R_gt S}`` (``S`` rotations about the axis, in the part frame). With
    ``symmetry_order="continuous"`` that minimum is the angle between the axis carried by the
    predicted and by the true rotation. None of the paper's categories (laptop, eyeglasses,
    dishwasher, scissors, drawer, ...) declares a symmetry axis, so the leaderboards call this
    without one.

    Args:
        r_pred: (..., 3, 3) predicted rotations (camera_from_part), any float dtype.
        r_gt: (..., 3, 3) ground-truth rotations, broadcastable against ``r_pred``.
        symmetry_axis: optional (3,) unit vector in the part frame. ``None`` (default): no
            symmetry.
        symmetry_order: with ``symmetry_axis``: an int n >= 1 (the part is unchanged by
            rotations of 360/n degrees about the axis) or ``"continuous"``.

    Returns:
        (...,) float64 degrees in [0, 180].

    Raises:
        ValueError: on bad shapes, a non-unit axis, or an axis without an order (or vice versa).
    """
    r_pred = np.asarray(r_pred, dtype=np.float64)
    r_gt = np.asarray(r_gt, dtype=np.float64)
    _check_rotations(r_pred, r_gt)
    rel = np.swapaxes(r_pred, -1, -2) @ r_gt
    if symmetry_axis is None:
        if symmetry_order is not None:
            raise ValueError("symmetry_order given without symmetry_axis")
        return np.degrees(_rotation_angle_rad(rel))
    axis = np.asarray(symmetry_axis, dtype=np.float64)
    if axis.shape != (3,) or abs(np.linalg.norm(axis) - 1.0) > 1e-6:
        raise ValueError(f"symmetry_axis must be a unit 3-vector, got {symmetry_axis!r}")
    if symmetry_order == "continuous":
        # min over phi of angle(R Rot(axis, phi)) = angle between axis and R axis.
        moved = rel @ axis
        sin = np.linalg.norm(np.cross(axis, moved), axis=-1)
        cos = moved @ axis
        return np.degrees(np.arctan2(sin, cos))
    if isinstance(symmetry_order, bool) or not isinstance(symmetry_order, int | np.integer):
        raise ValueError(
            f"symmetry_order must be an int >= 1 or 'continuous', got {symmetry_order!r}"
        )
    if symmetry_order < 1:
        raise ValueError(f"symmetry_order must be >= 1, got {symmetry_order}")
    angles = 2.0 * np.pi * np.arange(symmetry_order) / symmetry_order
    group = Rotation.from_rotvec(angles[:, None] * axis[None, :]).as_matrix()  # (n, 3, 3)
    candidates = rel[..., None, :, :] @ group  # (..., n, 3, 3)
    return np.degrees(_rotation_angle_rad(candidates).min(axis=-1))


def translation_error_m(t_pred: ArrayLike, t_gt: ArrayLike) -> np.ndarray:
    """Euclidean distance between predicted and true part-frame origins.

    Args:
        t_pred: (..., 3) predicted translations, metres (camera frame).
        t_gt: (..., 3) true translations, metres, broadcastable against ``t_pred``.

    Returns:
        (...,) float64 metres, ``||t_pred - t_gt||_2``.
    """
    t_pred = np.asarray(t_pred, dtype=np.float64)
    t_gt = np.asarray(t_gt, dtype=np.float64)
    if t_pred.shape[-1:] != (3,) or t_gt.shape[-1:] != (3,):
        raise ValueError(
            f"translations must have shape (..., 3), got {t_pred.shape} and {t_gt.shape}"
        )
    return np.linalg.norm(t_pred - t_gt, axis=-1)


def pose_errors(
    pred: ArrayLike,
    gt: ArrayLike,
    symmetry_axis: ArrayLike | None = None,
    symmetry_order: SymmetryOrder | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation errors of (4, 4) poses.

    Args:
        pred: (..., 4, 4) predicted ``camera_from_part`` poses, metres.
        gt: (..., 4, 4) true poses, broadcastable against ``pred``.
        symmetry_axis, symmetry_order: as in :func:`rotation_error_deg`.

    Returns:
        ``(rot_deg, trans_m)``: two (...,) float64 arrays, degrees and metres.
    """
    pred = np.asarray(pred, dtype=np.float64)
    gt = np.asarray(gt, dtype=np.float64)
    if pred.shape[-2:] != (4, 4) or gt.shape[-2:] != (4, 4):
        raise ValueError(f"poses must have shape (..., 4, 4), got {pred.shape} and {gt.shape}")
    rot = rotation_error_deg(pred[..., :3, :3], gt[..., :3, :3], symmetry_axis, symmetry_order)
    trans = translation_error_m(pred[..., :3, 3], gt[..., :3, 3])
    return rot, trans


__all__ = ["pose_errors", "rotation_error_deg", "translation_error_m"]
