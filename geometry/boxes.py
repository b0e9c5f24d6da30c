"""Observed points against posed parts without ground truth: distances to posed boxes, and the
nearest posed box or part model of every point (used by icp and PPF-Tracker alike)."""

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
    # R^T (p - t), summed over j in einsum's order ("kji,knj->kni" gives the same bits) but
    # without einsum's generic loop, three times slower on (8, 3072, 3)
    rel = points[None, :, :] - trans[:, None, :]
    local = rel[..., 0:1] * rot[:, None, 0, :]
    local += rel[..., 1:2] * rot[:, None, 1, :]
    local += rel[..., 2:3] * rot[:, None, 2, :]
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
