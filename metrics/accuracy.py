"""Pose accuracy (PROTOCOL.md "Scoring": accuracy): the share of frames within thresholds."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

ACCURACY_THRESHOLDS: dict[str, tuple[float, float]] = {
    "5deg5cm": (5.0, 0.05),
    "10deg10cm": (10.0, 0.10),
}
"""The protocol's accuracy thresholds: name -> (rotation degrees, translation metres)."""


def _errors(rot_deg: ArrayLike, trans_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    rot = np.asarray(rot_deg, dtype=np.float64).reshape(-1)
    trans = np.asarray(trans_m, dtype=np.float64).reshape(-1)
    if rot.shape != trans.shape:
        raise ValueError(f"rot_deg and trans_m differ in size: {rot.size} and {trans.size}")
    return rot, trans


def accuracy(
    rot_deg: ArrayLike, trans_m: ArrayLike, rot_thresh_deg: float, trans_thresh_m: float
) -> float:
    """Share of entries with rotation < ``rot_thresh_deg`` AND translation < ``trans_thresh_m``.

    Both comparisons are strict, as in the protocol ("rotation < 5 deg and translation < 5 cm").
    A NaN error counts as a miss.

    Args:
        rot_deg: (...,) rotation errors, degrees (e.g. all scored frames of one part).
        trans_m: (...,) translation errors, metres, the same size.
        rot_thresh_deg: rotation threshold, degrees.
        trans_thresh_m: translation threshold, metres.

    Returns:
        The share in [0, 1]; NaN for no entries.
    """
    rot, trans = _errors(rot_deg, trans_m)
    if rot.size == 0:
        return float("nan")
    return float(np.count_nonzero((rot < rot_thresh_deg) & (trans < trans_thresh_m)) / rot.size)


def accuracy_at_thresholds(
    rot_deg: ArrayLike,
    trans_m: ArrayLike,
    thresholds: Mapping[str, tuple[float, float]] = ACCURACY_THRESHOLDS,
) -> dict[str, float]:
    """:func:`accuracy` at each named threshold pair (by default 5deg5cm and 10deg10cm).

    Args:
        rot_deg: (...,) rotation errors, degrees.
        trans_m: (...,) translation errors, metres.
        thresholds: name -> (rotation degrees, translation metres).

    Returns:
        name -> share in [0, 1].
    """
    return {name: accuracy(rot_deg, trans_m, r, t) for name, (r, t) in thresholds.items()}


def accuracy_curve(rot_deg: ArrayLike, trans_m: ArrayLike, thresholds: ArrayLike) -> np.ndarray:
    """Accuracy at many threshold pairs, for accuracy-vs-threshold plots.

    Args:
        rot_deg: (N,) rotation errors, degrees.
        trans_m: (N,) translation errors, metres.
        thresholds: (M, 2) pairs ``(rotation degrees, translation metres)``; for a rotation-only
            curve pass ``inf`` as the translation threshold, and vice versa.

    Returns:
        (M,) float64 shares in [0, 1] (NaN where N = 0).
    """
    rot, trans = _errors(rot_deg, trans_m)
    th = np.asarray(thresholds, dtype=np.float64)
    if th.ndim != 2 or th.shape[1] != 2:
        raise ValueError(f"thresholds must have shape (M, 2), got {th.shape}")
    if rot.size == 0:
        return np.full(th.shape[0], np.nan)
    hits = (rot[None, :] < th[:, 0, None]) & (trans[None, :] < th[:, 1, None])
    return np.count_nonzero(hits, axis=1) / rot.size


__all__ = ["ACCURACY_THRESHOLDS", "accuracy", "accuracy_at_thresholds", "accuracy_curve"]
