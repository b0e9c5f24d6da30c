"""Assigning observed points to parts without ground truth: by posed boxes, by posed models,
and (PPF-Tracker) by the mask head combined with a geometric prior."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def box_distance(points: np.ndarray, poses: np.ndarray, extents: np.ndarray) -> np.ndarray:
    """Distance of every point to every posed box (0 inside).

    Args:
        points: (N, 3) metres, camera frame.
        poses: (K, 4, 4) camera_from_part.
        extents: (K, 3) metres, box side lengths along the part axes.

    Returns:
        (N, K) float64 metres.
    """
    rot, trans = poses[:, :3, :3], poses[:, :3, 3]
    local = np.einsum("kji,knj->kni", rot, points[None, :, :] - trans[:, None, :])  # R^T (p - t)
    outside = np.maximum(np.abs(local) - extents[:, None, :] / 2, 0.0)
    return np.linalg.norm(outside, axis=-1).T


def assign_by_boxes(points: np.ndarray, poses: np.ndarray, extents: np.ndarray) -> np.ndarray:
    """(N,) int part index of the nearest posed box of every point (ties: the lower index)."""
    return np.argmin(box_distance(points, poses, extents), axis=1)


def assign_by_models(points: np.ndarray, models: list[np.ndarray], poses: np.ndarray) -> np.ndarray:
    """(N,) int part index of the nearest point of any posed part model.

    Args:
        points: (N, 3) camera frame.
        models: K arrays (M_k, 3) in the part frames (a model may be empty).
        poses: (K, 4, 4) camera_from_part.
    """
    if not any(len(m) for m in models):
        raise ValueError("no part model has any point")
    posed, owner = [], []
    for k, model in enumerate(models):
        if len(model):
            posed.append(model @ poses[k, :3, :3].T + poses[k, :3, 3])
            owner.append(np.full(len(model), k))
    _, nearest = cKDTree(np.concatenate(posed)).query(points)
    return np.concatenate(owner)[nearest]


def assign_points(
    mask_logits: np.ndarray, model_distance: np.ndarray, sigma_m: float, max_distance_m: float
) -> np.ndarray:
    """Combine the network's part-membership logits with a geometric prior.

    The score of part k for a point is ``log sigmoid(logit_k) - min(d_k, d_max)^2 / (2 sigma^2)``
    where ``d_k`` is the point's distance to part k's posed model (or box): the geometry decides
    where the parts are apart, the mask head decides near the joints, where they touch.

    Args:
        mask_logits: (N, K) the mask head's logits.
        model_distance: (N, K) metres.
        sigma_m: the geometric prior's scale, metres.
        max_distance_m: distances are clipped here, so a far point is left to the mask head.

    Returns:
        (N,) int64 part index per point.
    """
    log_p = -np.logaddexp(0.0, -mask_logits)
    d = np.minimum(model_distance, max_distance_m)
    return np.argmax(log_p - d**2 / (2 * sigma_m**2), axis=1)
