"""Checksums of a video's arrays, one per frame: written with the video (its ``checksums``
attribute), verified wherever the arrays are read (the harness, ``ppfbench validate``).

A checksum is the 8-byte BLAKE2b digest of one frame's C-order bytes, as hex; an array without a
frame axis (``gt/object_pose``) has one. They catch data that changed after the store was
written (a truncated or edited chunk, answers written into ``gt/poses``), not a forger who
rewrites the checksums too: for that, keep the store read-only.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence

import numpy as np

ATTRIBUTE = "checksums"
"""The video attribute that holds them: ``{"obs/points": [hex per frame], ...}``."""

WHOLE = frozenset({"gt/object_pose", "gt/canonical_points"})
"""The arrays without a frame axis: one checksum each."""


def digest(frame: np.ndarray) -> str:
    """The checksum of one frame (any shape and dtype): hashed from the array's own buffer, the
    same bytes ``tobytes()`` would copy out first."""
    return hashlib.blake2b(np.ascontiguousarray(frame).data, digest_size=8).hexdigest()


def video_checksums(obs: Mapping[str, np.ndarray], gt: Mapping[str, np.ndarray]) -> dict:
    """Every array's checksums, as the ``checksums`` attribute holds them."""
    out = {}
    for group, arrays in (("obs", obs), ("gt", gt)):
        for name, data in arrays.items():
            key = f"{group}/{name}"
            out[key] = [digest(data)] if key in WHOLE else [digest(f) for f in data]
    return out


class ChecksumMismatch(ValueError):
    """Data that does not match its checksum; the message names the array and the frame."""


def verify(
    expected: Mapping[str, Sequence[str]],
    name: str,
    data: np.ndarray,
    frames: Sequence[int] | None = None,
) -> None:
    """Check the frames ``frames`` (default: all) of array ``name`` against ``expected``.

    Args:
        expected: a video's checksums (empty for a store written before they existed: nothing
            is checked then).
        name: e.g. ``"obs/points"``.
        data: the frames read, in the order of ``frames``; for an array without a frame axis,
            the whole array.
        frames: the frame indices ``data`` holds.

    Raises:
        ChecksumMismatch: in one sentence.
    """
    if name not in expected:
        return
    sums = expected[name]
    if name in WHOLE:
        if digest(data) != sums[0]:
            raise ChecksumMismatch(f"{name} does not match its checksum")
        return
    indices = range(len(data)) if frames is None else frames
    for frame, values in zip(indices, data, strict=True):
        if digest(values) != sums[int(frame)]:
            raise ChecksumMismatch(f"{name} frame {int(frame)} does not match its checksum")
