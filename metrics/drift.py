"""Drift and lost tracks (PROTOCOL.md "Scoring": drift, lost tracks), per part and video.

Inputs are the per-frame error curves of the *scored* frames (frame 0 is never scored), with
their frame indices where the function needs them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

LOST_ROTATION_DEG = 30.0
"""A part is lost from the first scored frame whose rotation error exceeds this (degrees)..."""
LOST_TRANSLATION_M = 0.2
"""...or whose translation error exceeds this (metres)."""


def last_frame_error(errors: ArrayLike) -> float:
    """The error at the last scored frame.

    Args:
        errors: (T,) per-frame errors (any unit), in frame order.

    Returns:
        ``errors[-1]`` as a float.

    Raises:
        ValueError: if there are no frames.
    """
    e = np.asarray(errors, dtype=np.float64).reshape(-1)
    if e.size == 0:
        raise ValueError("no scored frames")
    return float(e[-1])


def drift_slope_per_100(errors: ArrayLike, frames: ArrayLike) -> float:
    """Least-squares slope of error against frame index, per 100 frames.

    The slope of the ordinary least-squares line ``error ~ a + b frame``, times 100: the error
    gained over 100 frames (same unit as ``errors``).

    Args:
        errors: (T,) per-frame errors.
        frames: (T,) int frame indices of those errors.

    Returns:
        ``100 b``; NaN when fewer than two distinct frames are given.
    """
    e = np.asarray(errors, dtype=np.float64).reshape(-1)
    f = np.asarray(frames, dtype=np.float64).reshape(-1)
    if e.shape != f.shape:
        raise ValueError(f"errors and frames differ in size: {e.size} and {f.size}")
    if e.size < 2:
        return float("nan")
    fc = f - f.mean()
    denom = float(fc @ fc)
    if denom == 0.0:
        return float("nan")
    return float(100.0 * (fc @ (e - e.mean())) / denom)


def lost_frame(
    rot_deg: ArrayLike,
    trans_m: ArrayLike,
    rot_limit: float = LOST_ROTATION_DEG,
    trans_limit: float = LOST_TRANSLATION_M,
    *,
    frames: ArrayLike | None = None,
) -> int | None:
    """Where a part is lost, or None if it never is.

    Lost from the first scored frame whose rotation error exceeds ``rot_limit`` or whose
    translation error exceeds ``trans_limit`` (strictly; NaN errors never trigger). Later frames
    stay in every mean; this only dates the loss.

    Args:
        rot_deg: (T,) rotation errors of the scored frames, degrees, in frame order.
        trans_m: (T,) translation errors, metres.
        rot_limit: degrees (default 30).
        trans_limit: metres (default 0.2).
        frames: optional (T,) int frame indices of the entries.

    Returns:
        With ``frames``: the frame index ``frames[i]`` of the first lost entry ``i``. Without:
        the position ``i`` itself (0-based, into the given arrays), e.g. for ``lost[i:] = True``.
        None if no entry is lost.
    """
    rot = np.asarray(rot_deg, dtype=np.float64).reshape(-1)
    trans = np.asarray(trans_m, dtype=np.float64).reshape(-1)
    if rot.shape != trans.shape:
        raise ValueError(f"rot_deg and trans_m differ in size: {rot.size} and {trans.size}")
    hits = np.flatnonzero((rot > rot_limit) | (trans > trans_limit))
    if frames is None:
        return int(hits[0]) if hits.size else None
    idx = np.asarray(frames).reshape(-1)
    if idx.shape != rot.shape:
        raise ValueError(f"frames has {idx.size} entries for {rot.size} errors")
    return int(idx[hits[0]]) if hits.size else None


__all__ = [
    "LOST_ROTATION_DEG",
    "LOST_TRANSLATION_M",
    "drift_slope_per_100",
    "last_frame_error",
    "lost_frame",
]
