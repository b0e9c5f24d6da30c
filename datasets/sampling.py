"""From a rendered frame to the observation a tracker gets: the object's cropped point cloud."""

from __future__ import annotations

import numpy as np

from datasets.camera import Intrinsics, backproject


def sample_object_points(
    depth: np.ndarray,
    part_id: np.ndarray,
    n_parts: int,
    n_points: int,
    intr: Intrinsics,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Back-project the object's pixels and sample a fixed number of them.

    The object's pixels are those with a part id in [0, n_parts) and a depth. With at least
    ``n_points`` such pixels they are sampled without replacement, otherwise every pixel is kept
    and the rest drawn with replacement.

    Args:
        depth: (H, W) float32 metres.
        part_id: (H, W) int, -1 background, n_parts the support.
        n_parts: K.
        n_points: N.
        intr: the camera.
        rng: the video's generator.

    Returns:
        points (N, 3) float32 metres in the camera frame, and labels (N,) uint8 part indices
        (ground truth: for scoring and training only).

    Raises:
        ValueError: when no pixel of the object is visible.
    """
    pixels = np.argwhere((part_id >= 0) & (part_id < n_parts) & (depth > 0))
    if len(pixels) == 0:
        raise ValueError("the object is not visible in this frame")
    if len(pixels) >= n_points:
        chosen = rng.choice(len(pixels), size=n_points, replace=False)
    else:
        extra = rng.choice(len(pixels), size=n_points - len(pixels), replace=True)
        chosen = np.concatenate([np.arange(len(pixels)), extra])
    pixels = pixels[chosen]
    labels = part_id[pixels[:, 0], pixels[:, 1]].astype(np.uint8)
    return backproject(depth, pixels, intr), labels
