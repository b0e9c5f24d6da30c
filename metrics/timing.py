"""Speed (PROTOCOL.md "Scoring": speed): summaries of per-``step`` wall-clock times."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def timing_summary(ns: ArrayLike) -> dict[str, float | int]:
    """Median, 95th percentile and mean of per-step durations, in milliseconds.

    Args:
        ns: (N,) int64 durations of ``step`` calls, nanoseconds (monotonic clock).

    Returns:
        ``{"median_ms", "p95_ms", "mean_ms", "n"}``; the percentile is numpy's default
        (linear interpolation between order statistics). The three figures are NaN when N = 0.
    """
    arr = np.asarray(ns).reshape(-1)
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"durations must be integer nanoseconds, got dtype {arr.dtype}")
    if arr.size == 0:
        return {"median_ms": float("nan"), "p95_ms": float("nan"), "mean_ms": float("nan"), "n": 0}
    ms = arr.astype(np.float64) / 1e6
    return {
        "median_ms": float(np.median(ms)),
        "p95_ms": float(np.percentile(ms, 95)),
        "mean_ms": float(ms.mean()),
        "n": int(arr.size),
    }


__all__ = ["timing_summary"]
