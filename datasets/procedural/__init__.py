"""Procedural PartNet-Mobility-style object families, one module per category.

``make_object(category, instance_id)`` builds instance ``instance_id`` of a category as an
:class:`~datasets.spec.ObjectSpec`. Every instance is drawn from its own generator, seeded by the
category name's CRC-32 and the instance id, so an object never depends on which other objects were
made before it, on the process, or on Python's hash randomisation (see
:class:`~datasets.procedural.registry.Registry`).

The ``scissors`` and ``drawer`` families are shared with ReArt-Videos
(:mod:`datasets.procedural.reart`), each object set drawing from its own ranges.
"""

from __future__ import annotations

from datasets.procedural import dishwasher, drawer, eyeglasses, laptop, scissors
from datasets.procedural.registry import Maker, Registry

CATEGORIES: dict[str, Maker] = {
    "laptop": laptop.make,
    "eyeglasses": eyeglasses.make,
    "dishwasher": dishwasher.make,
    "scissors": scissors.make_pm,
    "drawer": drawer.make_pm,
}
"""Category name -> ``make(rng, instance_id)``."""

REGISTRY = Registry(namespace="", categories=CATEGORIES, n_instances=50)
"""PM-Videos' families, seeded by ``crc32(category)``."""

N_INSTANCES = REGISTRY.n_instances
"""Instances per category (ids 0 .. N_INSTANCES - 1)."""

instance_rng = REGISTRY.instance_rng
make_object = REGISTRY.make_object
