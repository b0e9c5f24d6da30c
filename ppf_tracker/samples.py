"""One training frame with its ground truth, in a category's global part order."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Sample:
    """One training frame.

    Attributes:
        points: (N, 3) float32, metres, camera frame.
        labels: (N,) int64 global part index of every point (>= K: no part).
        poses: (K, 4, 4) float64 camera_from_part (NaN for parts the instance lacks).
        extents: (K, 3) float64 metres (NaN likewise).
    """

    points: np.ndarray
    labels: np.ndarray
    poses: np.ndarray
    extents: np.ndarray
