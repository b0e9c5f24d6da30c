"""Numbers as the text of a table cell: one function per kind of cell.

Every function is pure; a missing value (NaN, ``None``) is shown as :data:`DASH`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

DASH = "–"
"""A missing value."""
DAGGER = "†"
"""Marks a privileged method (one that uses ground-truth part labels)."""


def format_number(value: float | None, decimals: int | None) -> str:
    """One number as text; NaN -> "–"; ``decimals=None``: two significant digits (>= 100: none).

    Args:
        value: the number, in the unit it is shown in.
        decimals: digits after the point, or ``None`` for times (e.g. 0.00064, 3.1, 50, 1670).
    """
    if value is None or not np.isfinite(value):
        return DASH
    if decimals is not None:
        return f"{value:.{decimals}f}"
    if abs(value) >= 100:
        return f"{value:.0f}"
    return np.format_float_positional(value, precision=2, unique=False, fractional=False, trim="-")


def format_interval(value: float, low: float, high: float, decimals: int) -> str:
    """A mean and its interval, "3.41 (3.16–3.67)"; the mean alone without an interval."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return format_number(value, decimals)
    return f"{format_number(value, decimals)} ({low:.{decimals}f}–{high:.{decimals}f})"


def format_difference(value: float, low: float, high: float, decimals: int) -> str:
    """A signed difference and its interval, "+0.08 (-0.10, +0.27)"; "–" when missing."""
    if value is None or not np.isfinite(value):
        return DASH
    return f"{value:+.{decimals}f} ({low:+.{decimals}f}, {high:+.{decimals}f})"


def format_parts(values: Sequence[float], decimals: int | None) -> str:
    """Per-part values as one cell, "a, b" in part order; "–" when every value is missing."""
    if len(values) == 0 or all(not np.isfinite(v) for v in values):
        return DASH
    return ", ".join(format_number(float(v), decimals) for v in values)


def format_failed(n_failed: float, n_videos: float) -> str:
    """Failed videos as "n/N"; "–" when unknown."""
    if not (np.isfinite(n_failed) and np.isfinite(n_videos)):
        return DASH
    return f"{int(n_failed)}/{int(n_videos)}"


def format_sample(n_videos: float, n_frames: float) -> str:
    """A row's sample as "videos × scored frames per video", e.g. "4 × 99" or "3 × 98.7"
    (frames per video as a mean, to one decimal, when the videos differ); "–" when unknown.

    Args:
        n_videos: successful videos.
        n_frames: scored frames of one part over all of them.
    """
    if not (np.isfinite(n_videos) and np.isfinite(n_frames)):
        return DASH
    if n_videos <= 0:
        return "0 × 0"
    per_video = n_frames / n_videos
    shown = f"{per_video:.0f}" if float(per_video).is_integer() else f"{per_video:.1f}"
    return f"{int(n_videos)} × {shown}"
