"""Checksums of a video's arrays, one per frame: written with the video (its ``checksums``
attribute), verified wherever the arrays are read (the harness, ``ppfbench validate``).

A checksum is a 64-bit digest of one frame's C-order bytes, as 16 hex digits; an array without a
frame axis (``gt/object_pose``) has one. They catch data that changed after the store was
written (a truncated or edited chunk, answers written into ``gt/poses``), not a forger who
rewrites the checksums too: for that, keep the store read-only.

The video's ``checksum_algorithm`` attribute names the digest (:data:`ALGORITHMS`): videos are
written with :data:`CURRENT`, the first 8 bytes of SHA-256; a video without the attribute was
written before it existed, with BLAKE2b at an 8-byte digest (:data:`LEGACY`), and is checked
with that. SHA-256 replaced BLAKE2b because every image of a frame is hashed once when a video
is written and again whenever it is read: on CPUs with SHA instructions (x86 since AMD Zen and
Intel Ice Lake, ARMv8) OpenSSL's SHA-256 is about three times faster than hashlib's BLAKE2b
(1.44 against 0.44 GB/s on a 2-core AMD EPYC, docs/CHANGES.md); without them the two are close.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence

import numpy as np

ATTRIBUTE = "checksums"
"""The video attribute that holds them: ``{"obs/points": [hex per frame], ...}``."""

ALGORITHM_ATTRIBUTE = "checksum_algorithm"
"""The video attribute that names their digest (absent: :data:`LEGACY`)."""

ALGORITHMS = ("sha256-64", "blake2b-64")
"""The digests a store may name: SHA-256 cut to its first 8 bytes, BLAKE2b with an 8-byte
digest (which is not a cut BLAKE2b-512: the digest size is a parameter of the hash)."""

CURRENT = "sha256-64"
"""The digest of every video written now."""

LEGACY = "blake2b-64"
"""The digest of videos written before :data:`ALGORITHM_ATTRIBUTE` existed."""

WHOLE = frozenset({"gt/object_pose", "gt/canonical_points"})
"""The arrays without a frame axis: one checksum each."""


def digest(frame: np.ndarray, algorithm: str = CURRENT) -> str:
    """The checksum of one frame (any shape and dtype), 16 hex digits: hashed from the array's
    own buffer, the same bytes ``tobytes()`` would copy out first.

    Raises:
        ValueError: an algorithm not in :data:`ALGORITHMS`.
    """
    data = np.ascontiguousarray(frame).data
    if algorithm == "sha256-64":
        return hashlib.sha256(data).digest()[:8].hex()
    if algorithm == "blake2b-64":
        return hashlib.blake2b(data, digest_size=8).hexdigest()
    raise ValueError(f"unknown checksum algorithm {algorithm!r}; known: {', '.join(ALGORITHMS)}")


def video_checksums(
    obs: Mapping[str, np.ndarray], gt: Mapping[str, np.ndarray], algorithm: str = CURRENT
) -> dict:
    """Every array's checksums, as the ``checksums`` attribute holds them."""
    out = {}
    for group, arrays in (("obs", obs), ("gt", gt)):
        for name, data in arrays.items():
            key = f"{group}/{name}"
            if key in WHOLE:
                out[key] = [digest(data, algorithm)]
            else:
                out[key] = [digest(f, algorithm) for f in data]
    return out


class ChecksumMismatch(ValueError):
    """Data that does not match its checksum; the message names the array and the frame."""


def verify(
    expected: Mapping[str, Sequence[str]],
    name: str,
    data: np.ndarray,
    frames: Sequence[int] | None = None,
    algorithm: str = CURRENT,
) -> None:
    """Check the frames ``frames`` (default: all) of array ``name`` against ``expected``.

    Args:
        expected: a video's checksums (empty for a store written before they existed: nothing
            is checked then).
        name: e.g. ``"obs/points"``.
        data: the frames read, in the order of ``frames``; for an array without a frame axis,
            the whole array.
        frames: the frame indices ``data`` holds.
        algorithm: the digest ``expected`` was made with (the video's ``checksum_algorithm``).

    Raises:
        ChecksumMismatch: in one sentence.
        ValueError: an algorithm not in :data:`ALGORITHMS`.
    """
    if name not in expected:
        return
    sums = expected[name]
    if name in WHOLE:
        if digest(data, algorithm) != sums[0]:
            raise ChecksumMismatch(f"{name} does not match its checksum")
        return
    indices = range(len(data)) if frames is None else frames
    for frame, values in zip(indices, data, strict=True):
        if digest(values, algorithm) != sums[int(frame)]:
            raise ChecksumMismatch(f"{name} frame {int(frame)} does not match its checksum")
