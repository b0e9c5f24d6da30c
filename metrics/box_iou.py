"""3D IoU of posed part boxes (PROTOCOL.md "Scoring": 3D IoU), in percent.

A part box is centred at its part frame's origin, with side lengths ``extents`` (metres) along the
part frame's axes, and placed in the camera by its ``camera_from_part`` pose (4, 4).

- :func:`obb_iou`: the exact volume IoU of two oriented boxes, by intersecting their 12
  half-spaces (scipy's Qhull). The reference implementation; about 2 ms per pair.
- :func:`obb_iou_batch`: the same number for N pairs, fast: disjoint pairs (separating axis test),
  identical boxes and boxes whose relative rotation is a signed permutation are answered in closed
  form; every other pair goes through a vectorised exact clipping (``metrics._box_clip``).
- :func:`aabb_iou_legacy`: the NOCS-style *legacy* variant, the IoU of the two boxes'
  camera-frame axis-aligned bounding boxes. Only for comparison with NOCS-style code.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

from metrics import _box_clip

PERMUTATION_ATOL = 1e-12
"""``R_a^T R_b`` within this (elementwise) of a signed permutation counts as axis-aligned."""

SAT_RTOL = 1e-12
"""Boxes whose overlap along a separating axis is at most this (relative to the larger box's
largest half-extent) are disjoint: their intersection has no volume to speak of."""

EMPTY_RTOL = 1e-12
"""Half-space path: an intersection whose inscribed ball has a radius at most this (relative to
the larger box's largest half-extent) is empty or flat, IoU 0."""


def _check_pairs(pose_a, extents_a, pose_b, extents_b):
    pose_a = np.asarray(pose_a, dtype=np.float64)
    pose_b = np.asarray(pose_b, dtype=np.float64)
    extents_a = np.asarray(extents_a, dtype=np.float64)
    extents_b = np.asarray(extents_b, dtype=np.float64)
    if pose_a.shape[-2:] != (4, 4) or pose_b.shape[-2:] != (4, 4):
        raise ValueError(f"poses must have shape (..., 4, 4), got {pose_a.shape}, {pose_b.shape}")
    if extents_a.shape[-1:] != (3,) or extents_b.shape[-1:] != (3,):
        raise ValueError(
            f"extents must have shape (..., 3), got {extents_a.shape}, {extents_b.shape}"
        )
    for ext in (extents_a, extents_b):
        if not (np.all(np.isfinite(ext)) and np.all(ext > 0)):
            raise ValueError("extents must be finite and positive")
    return pose_a, extents_a, pose_b, extents_b


def _relative(pose_a: np.ndarray, pose_b: np.ndarray):
    """B's rotation and centre in A's frame: ``R_a^T R_b`` and ``R_a^T (t_b - t_a)``."""
    rot_a_t = np.swapaxes(pose_a[..., :3, :3], -1, -2)
    rot = rot_a_t @ pose_b[..., :3, :3]
    t = np.einsum("...ij,...j->...i", rot_a_t, pose_b[..., :3, 3] - pose_a[..., :3, 3])
    return rot, t


def _iou_percent(inter: np.ndarray, vol_a: np.ndarray, vol_b: np.ndarray) -> np.ndarray:
    inter = np.clip(inter, 0.0, np.minimum(vol_a, vol_b))
    return 100.0 * inter / (vol_a + vol_b - inter)


def _halfspace_volume(rot: np.ndarray, t: np.ndarray, half_a: np.ndarray, half_b: np.ndarray):
    """Intersection volume of one pair (in A's frame) by Qhull half-space intersection.

    Args:
        rot: (3, 3) B's rotation in A's frame.
        t: (3,) B's centre in A's frame, metres.
        half_a, half_b: (3,) half side lengths, metres.

    Returns:
        float, m^3.
    """
    eye = np.eye(3)
    normals = np.concatenate([eye, -eye, rot.T, -rot.T])  # rows: outward unit normals
    offsets = np.concatenate([half_a, half_a, half_b + rot.T @ t, half_b - rot.T @ t])
    scale = max(half_a.max(), half_b.max())
    # Chebyshev centre: max r s.t. n_i . x + r <= c_i (unit normals), 0 <= r <= scale.
    res = linprog(
        c=[0.0, 0.0, 0.0, -1.0],
        A_ub=np.hstack([normals, np.ones((12, 1))]),
        b_ub=offsets,
        bounds=[(None, None)] * 3 + [(0.0, scale)],
        method="highs",
    )
    if res.status != 0 or res.x[3] <= EMPTY_RTOL * scale:
        return 0.0
    try:
        hs = HalfspaceIntersection(np.hstack([normals, -offsets[:, None]]), res.x[:3])
        return float(ConvexHull(hs.intersections).volume)
    except QhullError:  # pragma: no cover - a sliver thin enough to defeat Qhull
        return 0.0


def obb_iou(
    pose_a: ArrayLike, extents_a: ArrayLike, pose_b: ArrayLike, extents_b: ArrayLike
) -> float:
    """Exact volume IoU of two posed oriented boxes (reference implementation).

    The intersection of the boxes' 12 half-spaces is computed with
    ``scipy.spatial.HalfspaceIntersection``, from an interior point found by a linear program (the
    centre of the largest inscribed ball, ``scipy.optimize.linprog``); its volume is that of the
    convex hull of the vertices. When the largest inscribed ball has a radius of at most
    ``EMPTY_RTOL`` times the boxes' size, the intersection is empty or flat and the IoU is 0.
    Computed in box A's frame, float64.

    Args:
        pose_a: (4, 4) ``camera_from_part`` of box A (metres).
        extents_a: (3,) side lengths of box A along its part axes, metres, positive.
        pose_b: (4, 4) pose of box B.
        extents_b: (3,) side lengths of box B.

    Returns:
        IoU in percent, in [0, 100].
    """
    pose_a, extents_a, pose_b, extents_b = _check_pairs(pose_a, extents_a, pose_b, extents_b)
    if pose_a.shape != (4, 4) or pose_b.shape != (4, 4):
        raise ValueError("obb_iou takes one pair; use obb_iou_batch for many")
    rot, t = _relative(pose_a, pose_b)
    inter = _halfspace_volume(rot, t, extents_a / 2.0, extents_b / 2.0)
    return float(_iou_percent(np.float64(inter), extents_a.prod(), extents_b.prod()))


# The 9 edge-edge axes A_i x B_j, with the cyclic successors of i and j.
_I = np.repeat(np.arange(3), 3)
_J = np.tile(np.arange(3), 3)
_I1, _I2, _J1, _J2 = (_I + 1) % 3, (_I + 2) % 3, (_J + 1) % 3, (_J + 2) % 3


def _separated(rot: np.ndarray, t: np.ndarray, half_a: np.ndarray, half_b: np.ndarray):
    """Separating axis test over the 15 candidate axes, in A's frame.

    The axes are A's 3 face normals, B's 3 and the 9 cross products ``A_i x B_j`` (of length
    ``sqrt(1 - R_ij^2)``). Conservative: True only where some axis leaves an overlap of at most
    ``SAT_RTOL`` times the boxes' size (disjoint or only touching boxes, whose intersection has
    no volume to speak of); cross axes of nearly parallel edges (length below 1e-6) are skipped,
    which can only send a pair to the exact path.

    Args:
        rot: (N, 3, 3) B's rotation in A's frame; t: (N, 3) B's centre in A's frame;
        half_a, half_b: (N, 3) half side lengths.

    Returns:
        (N,) bool.
    """
    abs_r = np.abs(rot)
    tol = SAT_RTOL * np.maximum(half_a.max(axis=1), half_b.max(axis=1))
    # Face axes of A, then of B (unit length).
    overlap_a = half_a + np.einsum("nij,nj->ni", abs_r, half_b) - np.abs(t)
    t_in_b = np.einsum("nij,ni->nj", rot, t)
    overlap_b = np.einsum("nij,ni->nj", abs_r, half_a) + half_b - np.abs(t_in_b)
    sep = (overlap_a <= tol[:, None]).any(axis=1) | (overlap_b <= tol[:, None]).any(axis=1)
    # Edge-edge axes, overlaps divided by the axis length.
    r_a = half_a[:, _I1] * abs_r[:, _I2, _J] + half_a[:, _I2] * abs_r[:, _I1, _J]
    r_b = half_b[:, _J1] * abs_r[:, _I, _J2] + half_b[:, _J2] * abs_r[:, _I, _J1]
    dist = np.abs(t[:, _I2] * rot[:, _I1, _J] - t[:, _I1] * rot[:, _I2, _J])
    length = np.sqrt(np.clip(1.0 - rot[:, _I, _J] ** 2, 0.0, None))
    usable = length > 1e-6
    overlap = (r_a + r_b - dist) / np.where(usable, length, 1.0)
    return sep | (usable & (overlap <= tol[:, None])).any(axis=1)


def _signed_permutation(rot: np.ndarray):
    """Which relative rotations are signed permutations (within ``PERMUTATION_ATOL``).

    Returns:
        ``(mask (N,) bool, perm (N, 3, 3))`` with ``perm`` the rounded matrices.
    """
    perm = np.rint(rot)
    close = np.all(np.abs(rot - perm) <= PERMUTATION_ATOL, axis=(1, 2))
    unit = np.all(np.abs(perm).sum(axis=1) == 1, axis=1) & np.all(
        np.abs(perm).sum(axis=2) == 1, axis=1
    )
    return close & unit, perm


def _aligned_volume(perm: np.ndarray, t: np.ndarray, half_a: np.ndarray, half_b: np.ndarray):
    """Intersection volume when B is axis-aligned in A's frame (a box), (N,) m^3."""
    half_b_in_a = np.einsum("nij,nj->ni", np.abs(perm), half_b)
    lo = np.maximum(-half_a, t - half_b_in_a)
    hi = np.minimum(half_a, t + half_b_in_a)
    return np.prod(np.clip(hi - lo, 0.0, None), axis=1)


def obb_iou_batch(
    poses_a: ArrayLike,
    extents_a: ArrayLike,
    poses_b: ArrayLike,
    extents_b: ArrayLike,
    chunk: int = 1024,
) -> np.ndarray:
    """Exact volume IoU of N pairs of posed oriented boxes, vectorised.

    The same quantity as :func:`obb_iou`, by the cheapest exact route for each pair:

    1. separating axis theorem (15 axes): disjoint (or only touching) boxes get 0;
    2. identical poses and extents get 100;
    3. a relative rotation ``R_a^T R_b`` within ``PERMUTATION_ATOL`` of a signed permutation makes
       the intersection a box, computed directly;
    4. every other pair: exact polytope clipping vectorised over pairs (``metrics._box_clip``:
       each face clipped by the other box's planes, volume by the divergence theorem), in chunks
       of ``chunk`` pairs. A pair it declines, a face and a plane of the other box within
       ``1e-6`` rad of parallel and crossing inside the face (ill-conditioned for clipping; none
       of 100,000 realistic pairs), goes to :func:`obb_iou`'s half-space intersection.

    Checked against exact rational arithmetic (tests): within 1e-12 percentage points on
    realistic pairs and within 1e-8 on the worst near-degenerate ones. About 50,000 pairs per
    second on one CPU core, against about 500 for the half-space path alone.

    Args:
        poses_a: (N, 4, 4) ``camera_from_part`` of boxes A, metres.
        extents_a: (N, 3) side lengths of boxes A, metres, positive.
        poses_b: (N, 4, 4) poses of boxes B.
        extents_b: (N, 3) side lengths of boxes B.
        chunk: pairs per vectorised clipping batch (1024 keeps the working set in cache).

    Returns:
        (N,) float64 IoU in percent, in [0, 100].
    """
    poses_a, extents_a, poses_b, extents_b = _check_pairs(poses_a, extents_a, poses_b, extents_b)
    if poses_a.ndim != 3 or poses_b.shape != poses_a.shape:
        raise ValueError(
            f"poses must both have shape (N, 4, 4), got {poses_a.shape}, {poses_b.shape}"
        )
    n = poses_a.shape[0]
    if extents_a.shape != (n, 3) or extents_b.shape != (n, 3):
        raise ValueError(
            f"extents must both have shape ({n}, 3), got {extents_a.shape}, {extents_b.shape}"
        )
    half_a, half_b = extents_a / 2.0, extents_b / 2.0
    vol_a, vol_b = extents_a.prod(axis=1), extents_b.prod(axis=1)
    rot, t = _relative(poses_a, poses_b)
    inter = np.zeros(n)
    done = _separated(rot, t, half_a, half_b)
    identical = (
        ~done & np.all(poses_a == poses_b, axis=(1, 2)) & np.all(extents_a == extents_b, axis=1)
    )
    inter[identical] = vol_a[identical]
    done |= identical
    aligned, perm = _signed_permutation(rot)
    aligned &= ~done
    inter[aligned] = _aligned_volume(perm[aligned], t[aligned], half_a[aligned], half_b[aligned])
    done |= aligned
    rest = np.flatnonzero(~done)
    for start in range(0, rest.size, chunk):
        idx = rest[start : start + chunk]
        vol, ok = _box_clip.intersection_volume(rot[idx], t[idx], half_a[idx], half_b[idx])
        inter[idx] = vol
        for i in idx[~ok]:
            inter[i] = _halfspace_volume(rot[i], t[i], half_a[i], half_b[i])
    iou = _iou_percent(inter, vol_a, vol_b)
    iou[identical] = 100.0
    return iou


def _corners(pose: np.ndarray, extents: np.ndarray) -> np.ndarray:
    """(..., 8, 3) camera-frame corners of posed boxes."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    local = signs * (extents[..., None, :] / 2.0)  # (..., 8, 3)
    return local @ np.swapaxes(pose[..., :3, :3], -1, -2) + pose[..., None, :3, 3]


def aabb_iou_legacy(
    pose_a: ArrayLike, extents_a: ArrayLike, pose_b: ArrayLike, extents_b: ArrayLike
) -> np.ndarray:
    """LEGACY, NOCS-style 3D IoU: the IoU of the boxes' camera-frame axis-aligned bounding boxes.

    Each posed box's 8 corners are put in the camera frame and their per-axis min and max taken;
    the IoU of those two axis-aligned boxes is returned. This is *not* the protocol's 3D IoU (see
    :func:`obb_iou`): it depends on the camera's orientation and overstates the volumes of rotated
    boxes. It exists only for comparison with NOCS-style evaluation code, and every table that
    shows it labels it as the legacy variant.

    Args:
        pose_a: (..., 4, 4) ``camera_from_part`` of boxes A, metres.
        extents_a: (..., 3) side lengths of boxes A, metres.
        pose_b: (..., 4, 4) poses of boxes B (broadcastable against A).
        extents_b: (..., 3) side lengths of boxes B.

    Returns:
        (...,) float64 legacy IoU in percent, in [0, 100].
    """
    pose_a, extents_a, pose_b, extents_b = _check_pairs(pose_a, extents_a, pose_b, extents_b)
    ca, cb = _corners(pose_a, extents_a), _corners(pose_b, extents_b)
    lo_a, hi_a = ca.min(axis=-2), ca.max(axis=-2)
    lo_b, hi_b = cb.min(axis=-2), cb.max(axis=-2)
    inter = np.prod(np.clip(np.minimum(hi_a, hi_b) - np.maximum(lo_a, lo_b), 0.0, None), axis=-1)
    vol_a = np.prod(hi_a - lo_a, axis=-1)
    vol_b = np.prod(hi_b - lo_b, axis=-1)
    return 100.0 * inter / (vol_a + vol_b - inter)


__all__ = ["aabb_iou_legacy", "obb_iou", "obb_iou_batch"]
