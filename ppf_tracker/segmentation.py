"""PPF-Tracker's part assignment: the mask head's logits combined with a geometric prior (the
distances of :mod:`geometry.boxes`)."""

from __future__ import annotations

import numpy as np


def assign_points(
    mask_logits: np.ndarray,
    model_distance: np.ndarray,
    sigma_m: float,
    max_distance_m: float,
    outliers: bool = False,
) -> np.ndarray:
    """Combine the network's part-membership logits with a geometric prior.

    The score of part k for a point is ``log sigmoid(logit_k) - min(d_k, d_max)^2 / (2 sigma^2)``
    where ``d_k`` is the point's distance to part k's posed model (or box): the geometry decides
    where the parts are apart, the mask head decides near the joints, where they touch.

    With ``outliers`` a point may also be no part's (support or clutter in the crop: the mask
    head is trained to give such points a low probability for every part). That class scores
    ``log(1 - max_k sigmoid(logit_k)) - d_max^2 / (2 sigma^2)``: as far as a point can be from
    a part, and as likely as the mask head's most likely part is unlikely. So a point goes to
    no part only where the mask head gives every part under even odds and every part's model
    is at least as far from it as the mask makes up for; a point by a part's surface stays
    the part's.

    Args:
        mask_logits: (N, K) the mask head's logits.
        model_distance: (N, K) metres.
        sigma_m: the geometric prior's scale, metres.
        max_distance_m: distances are clipped here, so a far point is left to the mask head.
        outliers: allow the "no part" class (index K).

    Returns:
        (N,) int64 part index per point; K (no part) only with ``outliers``.
    """
    log_p = -np.logaddexp(0.0, -mask_logits)
    d = np.minimum(model_distance, max_distance_m)
    score = log_p - d**2 / (2 * sigma_m**2)
    if outliers:
        none = -np.logaddexp(0.0, mask_logits.max(axis=1)) - max_distance_m**2 / (2 * sigma_m**2)
        score = np.concatenate([score, none[:, None]], axis=1)
    return np.argmax(score, axis=1)
