"""SE(3) and its Lie algebra se(3): exponential and logarithm maps, composition.

Conventions: a pose is a (4, 4) float64 homogeneous matrix ``T = [[R, t], [0, 1]]``; an se(3)
vector is ``xi = (omega, v)`` with ``omega`` (3,) the rotation vector (radians) and ``v`` (3,) the
translation part (metres), so that ``T = exp(hat(xi))``.

A note on the paper's "sum of Lie-algebra increments": the paper writes the pose after several
keyframe segments as ``xi_t = sum_i dxi_i + xi_0``. That identity only holds when the increments
commute (for example, pure translations, or rotations about one axis); in general
``exp(a) exp(b) != exp(a + b)``. This package composes in the group instead,
``T_t = K_i @ exp(dxi)``, which is exact, and uses se(3) vectors where a vector space is needed
(the refinement's parameters, interpolation and regularisation).
"""

from __future__ import annotations

import numpy as np

_EPS = 1e-9


def skew(w: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) cross-product matrices ``[w]x`` with ``[w]x @ u == w x u``."""
    w = np.asarray(w, dtype=np.float64)
    out = np.zeros(w.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -w[..., 2], w[..., 1]
    out[..., 1, 0], out[..., 1, 2] = w[..., 2], -w[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -w[..., 1], w[..., 0]
    return out


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) radians -> (3, 3) rotation matrix (Rodrigues)."""
    w = np.asarray(w, dtype=np.float64)
    theta = float(np.linalg.norm(w))
    k = skew(w)
    if theta < 1e-6:
        return np.eye(3) + k + 0.5 * k @ k
    return np.eye(3) + np.sin(theta) / theta * k + (1 - np.cos(theta)) / theta**2 * k @ k


def so3_log(r: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix -> rotation vector (3,) radians, angle in [0, pi]."""
    r = np.asarray(r, dtype=np.float64)
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2
    s = np.linalg.norm(vee)
    c = (np.trace(r) - 1) / 2
    theta = np.arctan2(s, c)
    if theta < 1e-6:
        return vee
    if np.pi - theta < 1e-4:
        # Near pi the antisymmetric part vanishes: take the axis from the symmetric part.
        b = (r + np.eye(3)) / 2
        axis = b[np.argmax(np.diag(b))]
        axis = axis / np.linalg.norm(axis)
        if vee @ axis < 0:
            axis = -axis
        return axis * theta
    return vee * (theta / s)


def _left_jacobian(w: np.ndarray) -> np.ndarray:
    theta = float(np.linalg.norm(w))
    k = skew(w)
    if theta < 1e-6:
        return np.eye(3) + 0.5 * k + k @ k / 6
    return (
        np.eye(3) + (1 - np.cos(theta)) / theta**2 * k + (theta - np.sin(theta)) / theta**3 * k @ k
    )


def se3_exp(xi: np.ndarray) -> np.ndarray:
    """se(3) vector (6,) = (omega, v) -> (4, 4) pose."""
    xi = np.asarray(xi, dtype=np.float64)
    out = np.eye(4)
    out[:3, :3] = so3_exp(xi[:3])
    out[:3, 3] = _left_jacobian(xi[:3]) @ xi[3:]
    return out


def se3_log(t: np.ndarray) -> np.ndarray:
    """(4, 4) pose -> se(3) vector (6,) = (omega, v), the inverse of :func:`se3_exp`."""
    t = np.asarray(t, dtype=np.float64)
    w = so3_log(t[:3, :3])
    v = np.linalg.solve(_left_jacobian(w), t[:3, 3])
    return np.concatenate([w, v])


def inverse(t: np.ndarray) -> np.ndarray:
    """(..., 4, 4) poses -> their inverses (rigid, no general matrix inverse)."""
    t = np.asarray(t, dtype=np.float64)
    out = np.zeros_like(t)
    rt = np.swapaxes(t[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rt, t[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def transform(t: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a (4, 4) pose to (N, 3) points; returns (N, 3) float64."""
    return np.asarray(points, dtype=np.float64) @ t[:3, :3].T + t[:3, 3]


def orthonormalise(r: np.ndarray) -> np.ndarray:
    """Nearest rotation matrix (SVD) to a (3, 3) matrix, determinant +1."""
    u, _, vt = np.linalg.svd(r)
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt


def rotation_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle, degrees, between the rotations of two (4, 4) poses (or (3, 3) rotations)."""
    return float(np.degrees(np.linalg.norm(so3_log(a[:3, :3].T @ b[:3, :3]))))
