"""PPF-Tracker's part assignment: the mask head's logits combined with a geometric prior (the
distances of :mod:`geometry.boxes`)."""

from __future__ import annotations

import numpy as np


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
