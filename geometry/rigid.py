"""Rigid transforms: the one place where 4x4 poses are built, inverted and applied (scipy
underneath).

Poses are float64 (4, 4) matrices with column vectors: ``p_a = a_from_b @ p_b``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def make_pose(
    rotation: np.ndarray | None = None, translation: np.ndarray | None = None
) -> np.ndarray:
    """(4, 4) float64 pose from a (3, 3) rotation and a (3,) translation (metres)."""
    pose = np.eye(4)
    if rotation is not None:
        pose[:3, :3] = rotation
    if translation is not None:
        pose[:3, 3] = translation
    return pose


def from_urdf_origin(xyz, rpy) -> np.ndarray:
    """The pose of a URDF ``<origin xyz rpy>``: fixed-axis roll, pitch, yaw (Rz Ry Rx)."""
    return make_pose(Rotation.from_euler("xyz", rpy).as_matrix(), np.asarray(xyz, float))


def invert(pose: np.ndarray) -> np.ndarray:
    """Inverse of one (4, 4) or a stack (..., 4, 4) of rigid transforms."""
    rot_t = np.swapaxes(pose[..., :3, :3], -1, -2)
    out = np.zeros_like(pose, dtype=np.float64)
    out[..., :3, :3] = rot_t
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rot_t, pose[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def apply(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``pose`` (4, 4) applied to points (N, 3); returns (N, 3) in the pose's dtype promotion."""
    return points @ pose[:3, :3].T + pose[:3, 3]


def orthonormalise(rotation: np.ndarray) -> np.ndarray:
    """The nearest rotation matrix (float64) to a near-rotation, e.g. a float32 one; (3, 3), or
    (N, 3, 3) for N of them."""
    return Rotation.from_matrix(np.asarray(rotation, np.float64)).as_matrix()
