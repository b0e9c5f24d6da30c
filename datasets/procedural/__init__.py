"""Procedural PartNet-Mobility-style object families, one module per category.

``make_object(category, instance_id)`` builds instance ``instance_id`` of a category as an
:class:`~datasets.spec.ObjectSpec`. Every instance is drawn from its own generator, seeded by the
category name's CRC-32 and the instance id, so an object never depends on which other objects were
made before it, on the process, or on Python's hash randomisation.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np

from datasets.procedural import dishwasher, drawer, eyeglasses, laptop, scissors
from datasets.spec import ObjectSpec

CATEGORIES: dict[str, Callable[[np.random.Generator, int], ObjectSpec]] = {
    "laptop": laptop.make,
    "eyeglasses": eyeglasses.make,
    "dishwasher": dishwasher.make,
    "scissors": scissors.make,
    "drawer": drawer.make,
}
"""Category name -> ``make(rng, instance_id)``."""

N_INSTANCES = 50
"""Instances per category (ids 0 .. N_INSTANCES - 1)."""


def instance_rng(category: str, instance_id: int) -> np.random.Generator:
    """The generator instance ``instance_id`` of ``category`` is drawn from.

    Seeded by ``SeedSequence([crc32(category), instance_id])``: stable across processes and
    platforms, and independent between instances.
    """
    seed = np.random.SeedSequence([zlib.crc32(category.encode()), int(instance_id)])
    return np.random.default_rng(seed)


def make_object(category: str, instance_id: int) -> ObjectSpec:
    """Build one procedural object.

    Args:
        category: one of :data:`CATEGORIES` (``"laptop"``, ``"eyeglasses"``, ``"dishwasher"``,
            ``"scissors"``, ``"drawer"``).
        instance_id: a non-negative integer; ids 0 .. ``N_INSTANCES - 1`` are the benchmark's.

    Returns:
        The object at its rest state, in its category's canonical frame.

    Raises:
        ValueError: if the category is unknown or the id is negative.
    """
    if category not in CATEGORIES:
        known = ", ".join(CATEGORIES)
        raise ValueError(f"unknown category {category!r}; known: {known}")
    if int(instance_id) < 0:
        raise ValueError(f"instance_id must be non-negative, got {instance_id}")
    return CATEGORIES[category](instance_rng(category, instance_id), int(instance_id))
