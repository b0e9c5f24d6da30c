"""Procedural small everyday objects for ReArt-Videos (ReArt-48 / AKB-48 style), one module each.

These are the semi-synthetic set's categories, at real scale (about 5-25 cm): a hinged ``box``,
a ``stapler``, a ``cutter`` (a box cutter with a sliding blade), small desk ``scissors`` and a
desktop ``drawer`` unit with one to three drawers. They follow the conventions of the
PM-Videos families in :mod:`datasets.procedural` (root link = canonical frame, z up, resting on
z = 0 at the rest state, every joint's zero the rest state, link names = part names = semantic
labels), and are written to disk by the same writer.

``make_object(category, instance_id)`` builds instance ``instance_id`` of a category as an
:class:`~datasets.spec.ObjectSpec`. Every instance is drawn from its own generator, seeded by the
CRC-32 of ``"reart:<category>"`` and the instance id, so ReArt scissors and drawers differ from the
PM-Videos ones of the same id, and an object never depends on which other objects were made
before it, on the process, or on Python's hash randomisation.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np

from datasets.procedural.reart import box, cutter, drawer, scissors, stapler
from datasets.spec import ObjectSpec

CATEGORIES: dict[str, Callable[[np.random.Generator, int], ObjectSpec]] = {
    "box": box.make,
    "stapler": stapler.make,
    "cutter": cutter.make,
    "scissors": scissors.make,
    "drawer": drawer.make,
}
"""Category name -> ``make(rng, instance_id)``."""

N_INSTANCES = 30
"""Instances per category (ids 0 .. N_INSTANCES - 1)."""


def instance_rng(category: str, instance_id: int) -> np.random.Generator:
    """The generator instance ``instance_id`` of ReArt ``category`` is drawn from.

    Seeded by ``SeedSequence([crc32("reart:" + category), instance_id])``: stable across
    processes and platforms, independent between instances, and distinct from the PM-Videos
    family of the same name.
    """
    key = zlib.crc32(f"reart:{category}".encode())
    return np.random.default_rng(np.random.SeedSequence([key, int(instance_id)]))


def make_object(category: str, instance_id: int) -> ObjectSpec:
    """Build one procedural ReArt object.

    Args:
        category: one of :data:`CATEGORIES` (``"box"``, ``"stapler"``, ``"cutter"``,
            ``"scissors"``, ``"drawer"``).
        instance_id: a non-negative integer; ids 0 .. ``N_INSTANCES - 1`` are the benchmark's.

    Returns:
        The object at its rest state, in its category's canonical frame; its ``category`` is the
        plain category name (e.g. ``"scissors"``).

    Raises:
        ValueError: if the category is unknown or the id is negative.
    """
    if category not in CATEGORIES:
        known = ", ".join(CATEGORIES)
        raise ValueError(f"unknown category {category!r}; known: {known}")
    if int(instance_id) < 0:
        raise ValueError(f"instance_id must be non-negative, got {instance_id}")
    return CATEGORIES[category](instance_rng(category, instance_id), int(instance_id))
