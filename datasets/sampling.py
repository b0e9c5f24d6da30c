"""From a rendered frame to the observation a tracker gets: the object's cropped point cloud."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from geometry.camera import Intrinsics, backproject

NOT_OBJECT = 255
"""Label of a cropped point that is not on the object (support, clutter)."""


def sample_object_points(
    depth: np.ndarray,
    part_id: np.ndarray,
    n_parts: int,
    n_points: int,
    intr: Intrinsics,
    rng: np.random.Generator,
    crop_margin_px: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Back-project the object's pixels and sample a fixed number of them.

    The object's pixels are those with a part id in [0, n_parts) and a depth. With
    ``crop_margin_px`` > 0 the crop is the object's mask grown by that many pixels, so it also
    holds some support and clutter pixels, as a real crop from an instance mask does; their
    label is :data:`NOT_OBJECT`. With at least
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
        (NOT_OBJECT for a support or clutter point)
        (ground truth: for scoring and training only).

    Raises:
        ValueError: when no pixel of the object is visible.
    """
    on_object = (part_id >= 0) & (part_id < n_parts)
    if not (on_object & (depth > 0)).any():
        raise ValueError("the object is not visible in this frame")
    crop = grown_mask(on_object, crop_margin_px) if crop_margin_px > 0 else on_object
    pixels = np.argwhere(crop & (depth > 0))
    if len(pixels) >= n_points:
        chosen = rng.choice(len(pixels), size=n_points, replace=False)
    else:
        extra = rng.choice(len(pixels), size=n_points - len(pixels), replace=True)
        chosen = np.concatenate([np.arange(len(pixels)), extra])
    pixels = pixels[chosen]
    ids = part_id[pixels[:, 0], pixels[:, 1]]
    labels = np.where((ids >= 0) & (ids < n_parts), ids, NOT_OBJECT).astype(np.uint8)
    return backproject(depth, pixels, intr), labels


def grown_mask(mask: np.ndarray, margin_px: int) -> np.ndarray:
    """(H, W) bool: ``mask`` grown by ``margin_px`` steps of 4-connected dilation (scipy's
    ``binary_dilation`` with that many iterations), computed in the mask's bounding box widened
    by the margin only: nothing outside it can be reached, so the result is the same as over
    the whole image at a fraction of the cost (an object covers a small part of the frame).
    ``margin_px`` must be at least 1 (scipy reads fewer iterations as "until nothing changes")."""
    if margin_px < 1:
        raise ValueError(f"margin_px must be at least 1, got {margin_px}")
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    out = np.zeros_like(mask, dtype=bool)
    if not len(rows):
        return out
    r0, r1 = max(rows[0] - margin_px, 0), min(rows[-1] + margin_px + 1, mask.shape[0])
    c0, c1 = max(cols[0] - margin_px, 0), min(cols[-1] + margin_px + 1, mask.shape[1])
    out[r0:r1, c0:c1] = ndimage.binary_dilation(mask[r0:r1, c0:c1], iterations=margin_px)
    return out


CANONICAL_POINTS = 1024
"""Surface points per part of ``gt/canonical_points``."""


def surface_points(
    vertices: np.ndarray, faces: np.ndarray, n: int, rng: np.random.Generator
) -> np.ndarray:
    """``n`` points drawn uniformly over a triangle mesh's surface (area-weighted triangles,
    uniform barycentric coordinates).

    Args:
        vertices: (V, 3) float64 metres. faces: (F, 3) int.
        n: how many points.
        rng: the draws' generator.

    Returns:
        (n, 3) float64, in the vertices' frame.
    """
    tri = vertices[faces]  # (F, 3, 3)
    area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    if not area.sum() > 0:
        return np.repeat(vertices.mean(axis=0, keepdims=True), n, axis=0)
    pick = rng.choice(len(faces), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    a, b, c = tri[pick, 0], tri[pick, 1], tri[pick, 2]
    return a + u[:, None] * (b - a) + v[:, None] * (c - a)
