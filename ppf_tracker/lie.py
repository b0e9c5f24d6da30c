"""SO(3) and SE(3) exponential and logarithm maps, wrapped once around scipy.

Conventions: a pose is a (4, 4) float64 homogeneous matrix ``T = [[R, t], [0, 1]]``; an se(3)
vector is ``xi = (omega, v)`` with ``omega`` (3,) the rotation vector (radians) and ``v`` (3,) the
translation part (metres), so that ``T = exp(hat(xi))`` (scipy's ``RigidTransform`` exponential
coordinates). Inverting and applying poses is :mod:`geometry.rigid`'s job.

A note on the paper's "sum of Lie-algebra increments": the paper writes the pose after several
keyframe segments as ``xi_t = sum_i dxi_i + xi_0``. That identity only holds when the increments
commute (for example, pure translations, or rotations about one axis); in general
``exp(a) exp(b) != exp(a + b)``. This package composes in the group instead,
``T_t = K_i @ exp(dxi)``, which is exact, and uses se(3) vectors where a vector space is needed
(the refinement's parameters, interpolation and regularisation).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import RigidTransform, Rotation

from geometry.rigid import invert


def skew(w: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) cross-product matrices ``[w]x`` with ``[w]x @ u == w x u``."""
    w = np.asarray(w, dtype=np.float64)
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -w[..., 2], w[..., 1]
    out[..., 1, 0], out[..., 1, 2] = w[..., 2], -w[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -w[..., 1], w[..., 0]
    return out


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) radians -> (3, 3) rotation matrix."""
    return Rotation.from_rotvec(np.asarray(w, dtype=np.float64)).as_matrix()


def so3_log(r: np.ndarray) -> np.ndarray:
    """(3, 3) or (K, 3, 3) rotation matrices -> rotation vectors (3,) or (K, 3), radians, angle
    in [0, pi]."""
    return Rotation.from_matrix(np.asarray(r, dtype=np.float64)).as_rotvec()


def se3_exp(xi: np.ndarray) -> np.ndarray:
    """se(3) vectors (6,) or (K, 6) = (omega, v) -> (4, 4) or (K, 4, 4) poses (a stack in one
    call: scipy's per-call cost is most of the refinement's own time on a few parts)."""
    return RigidTransform.from_exp_coords(np.asarray(xi, dtype=np.float64)).as_matrix()


def se3_log(t: np.ndarray) -> np.ndarray:
    """(4, 4) or (K, 4, 4) poses -> se(3) vectors (6,) or (K, 6) = (omega, v), the inverse of
    :func:`se3_exp`.

    The poses are taken as rigid (products of rigid transforms are, to float precision):
    scipy's orthonormalisation, an SVD per pose, was half of each call's time.
    """
    t = np.asarray(t, dtype=np.float64)
    return RigidTransform(t, normalize=False, copy=False).as_exp_coords()


def extrapolate_pose(before: np.ndarray, last: np.ndarray, fraction: float) -> np.ndarray:
    """(4, 4) ``last`` moved on by ``fraction`` of the motion from ``before`` to it, in its own
    frame: ``last @ exp(fraction * log(before^-1 @ last))`` (constant velocity at fraction 1)."""
    return last @ se3_exp(fraction * se3_log(invert(before) @ last))


def rotation_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle, degrees, between the rotations of two (4, 4) poses (or (3, 3) rotations)."""
    return float(np.degrees(np.linalg.norm(so3_log(a[:3, :3].T @ b[:3, :3]))))
