"""What a ReArt sequence's frames show: depth, the part id image, back-projected part points
and the sampled point clouds, in the store's units."""

from __future__ import annotations

import math

import numpy as np
from PIL import Image

from datasets.reart_errors import fail
from datasets.reart_frames import Frame
from datasets.reart_sequence import Sequence
from datasets.sampling import sample_object_points
from datasets.store import DEPTH_UNIT_M
from geometry.camera import backproject
from geometry.rigid import apply, invert


def fill_polygon(poly: np.ndarray, height: int, width: int) -> np.ndarray:
    """Even-odd fill of one polygon at pixel centres, OpenCV pixel coordinates.

    Args:
        poly: (V, 2) float64 [x, y] vertices, pixels (x = column, y = row; the centre of pixel
            (column u, row v) is at (u, v)).
        height, width: the image size, pixels.

    Returns:
        (height, width) bool mask of the pixels whose centre is inside.
    """
    mask = np.zeros((height, width), dtype=bool)
    x0, y0 = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    v_lo, v_hi = max(0, math.ceil(y0.min())), min(height - 1, math.floor(y0.max()))
    cols = np.arange(width, dtype=np.float64)
    for v in range(v_lo, v_hi + 1):
        crosses = (y0 <= v) != (y1 <= v)
        if not crosses.any():
            continue
        a, b, c, d = x0[crosses], y0[crosses], x1[crosses], y1[crosses]
        xs = np.sort(a + (v - b) * (c - a) / (d - b))
        mask[v] = np.searchsorted(xs, cols, side="right") % 2 == 1
    return mask


def read_depth(frame: Frame) -> tuple[np.ndarray, int]:
    """One frame's depth PNG in store units.

    Returns:
        (H, W) uint16 depth in units of ``DEPTH_UNIT_M`` (0 = no depth), and the number of
        pixels beyond the store's range (stored as 0).
    """
    try:
        with Image.open(frame.depth_path) as img:
            raw = np.asarray(img).astype(np.float64)
    except (OSError, ValueError) as exc:
        fail(f"{frame.path}: depth_path {frame.depth_path} cannot be decoded ({exc})")
    units = np.round(raw * (frame.depth_scale / DEPTH_UNIT_M))
    beyond = units > np.iinfo(np.uint16).max
    units[beyond | (units < 0)] = 0
    return units.astype(np.uint16), int(beyond.sum())


def depth_and_part_images(seq: Sequence) -> tuple[np.ndarray, np.ndarray, int]:
    """Every frame's depth and part id image.

    Returns:
        (T, H, W) uint16 depth in store units; (T, H, W) int8 part index per pixel (-1: not the
        object; a link listed later in a frame wins where polygons overlap); the number of
        depth pixels beyond the store's range (stored as 0).
    """
    intr = seq.frames[0].intrinsics
    T, H, W = len(seq.frames), intr.height, intr.width
    depth = np.zeros((T, H, W), np.uint16)
    part_image = np.full((T, H, W), -1, np.int8)
    beyond = 0
    for t, frame in enumerate(seq.frames):
        depth[t], n_beyond = read_depth(frame)
        beyond += n_beyond
        for link in frame.links:  # a later link wins where polygons overlap
            region = np.zeros((H, W), dtype=bool)
            for poly in link.polygons:
                region |= fill_polygon(poly, H, W)
            part_image[t][region] = seq.part_of_link[link.name]
    return depth, part_image, beyond


def observed_part_bounds(
    seq: Sequence,
    depth: np.ndarray,
    part_image: np.ndarray,
    links: np.ndarray,
    rest: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned box of every part's observed points over all frames, canonical frame.

    Args:
        seq: the sequence.
        depth: (T, H, W) uint16 depth in store units.
        part_image: (T, H, W) int8 part index per pixel, -1 off the object.
        links: (T, K, 4, 4) float64 camera_from_link of every part's root link, metres.
        rest: (K, 4, 4) float64 object_from_link at rest (frame 0), metres.

    Returns:
        (K, 3) lower and (K, 3) upper corners, float64, metres, canonical (object) frame.
    """
    intr = seq.frames[0].intrinsics
    K = len(seq.part_roots)
    lo, hi = np.full((K, 3), np.inf), np.full((K, 3), -np.inf)
    for t in range(len(seq.frames)):
        depth_m = _metres(depth[t])
        for k in range(K):
            pixels = np.argwhere((part_image[t] == k) & (depth[t] > 0))
            if len(pixels):
                cam = backproject(depth_m, pixels, intr).astype(np.float64)
                canonical = apply(rest[k] @ invert(links[t, k]), cam)
                lo[k] = np.minimum(lo[k], canonical.min(axis=0))
                hi[k] = np.maximum(hi[k], canonical.max(axis=0))
    for k, name in enumerate(seq.part_roots):
        if not np.isfinite(lo[k]).all():
            fail(f"{seq.directory}: part {name!r} has no pixel with depth in any frame")
    return lo, hi


def sample_points(
    seq: Sequence,
    depth: np.ndarray,
    part_image: np.ndarray,
    n_points: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Every frame's point cloud, sampled from the object's pixels with depth.

    Args:
        seq: the sequence.
        depth: (T, H, W) uint16 depth in store units.
        part_image: (T, H, W) int8 part index per pixel, -1 off the object.
        n_points: points per frame.
        rng: draws the samples.

    Returns:
        points: (T, N, 3) float32, metres, camera frame; labels: (T, N) uint8 part indices.
    """
    intr = seq.frames[0].intrinsics
    T, K = len(seq.frames), len(seq.part_roots)
    points = np.empty((T, n_points, 3), np.float32)
    labels = np.empty((T, n_points), np.uint8)
    for t, frame in enumerate(seq.frames):
        try:
            points[t], labels[t] = sample_object_points(
                _metres(depth[t]), part_image[t], K, n_points, intr, rng
            )
        except ValueError as exc:
            fail(f"{frame.path}: no pixel of the object's polygons has a depth ({exc})")
    return points, labels


def _metres(depth: np.ndarray) -> np.ndarray:
    """(H, W) float32 metres of (H, W) uint16 depth in store units."""
    return depth.astype(np.float32) * np.float32(DEPTH_UNIT_M)
