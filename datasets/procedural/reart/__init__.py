"""Procedural small everyday objects for ReArt-Videos (ReArt-48 / AKB-48 style), one module each.

These are the semi-synthetic set's categories, at real scale (about 5-25 cm): a hinged ``box``,
a ``stapler``, a ``cutter`` (a box cutter with a sliding blade), small desk ``scissors`` and a
desktop ``drawer`` unit with one to three drawers. They follow the conventions of the
PM-Videos families in :mod:`datasets.procedural` (root link = canonical frame, z up, resting on
z = 0 at the rest state, every joint's zero the rest state, link names = part names = semantic
labels), and are written to disk by the same writer. ``scissors`` and ``drawer`` are the
PM-Videos families (:mod:`datasets.procedural.scissors`, :mod:`datasets.procedural.drawer`)
drawn from ReArt-Videos' ranges.

``make_object(category, instance_id)`` builds instance ``instance_id`` of a category as an
:class:`~datasets.spec.ObjectSpec`. Every instance is drawn from its own generator, seeded by the
CRC-32 of ``"reart:<category>"`` and the instance id, so ReArt scissors and drawers differ from the
PM-Videos ones of the same id, and an object never depends on which other objects were made
before it, on the process, or on Python's hash randomisation. Its ``category`` is the plain
category name (e.g. ``"scissors"``).
"""

from __future__ import annotations

from datasets.procedural import drawer, scissors
from datasets.procedural.reart import box, cutter, stapler
from datasets.procedural.registry import Maker, Registry

CATEGORIES: dict[str, Maker] = {
    "box": box.make,
    "stapler": stapler.make,
    "cutter": cutter.make,
    "scissors": scissors.make_reart,
    "drawer": drawer.make_reart,
}
"""Category name -> ``make(rng, instance_id)``."""

REGISTRY = Registry(namespace="reart:", categories=CATEGORIES, n_instances=30)
"""ReArt-Videos' families, seeded by ``crc32("reart:" + category)``."""

N_INSTANCES = REGISTRY.n_instances
"""Instances per category (ids 0 .. N_INSTANCES - 1)."""

instance_rng = REGISTRY.instance_rng
make_object = REGISTRY.make_object
