"""The registry of a procedural object set: its categories, how many instances each, and seeding.

Both object sets (PM-Videos in :mod:`datasets.procedural`, ReArt-Videos in
:mod:`datasets.procedural.reart`) expose ``CATEGORIES``, ``N_INSTANCES``, ``instance_rng`` and
``make_object`` from one :class:`Registry` each. Every instance is drawn from its own generator,
seeded by the CRC-32 of the registry's namespace plus the category name, and the instance id, so
an object never depends on which other objects were made before it, on the process, or on
Python's hash randomisation, and two sets' families of the same name draw different instances.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from datasets.spec import ObjectSpec

Maker = Callable[[np.random.Generator, int], ObjectSpec]
"""A family's builder, ``make(rng, instance_id) -> ObjectSpec``.

``rng`` is the generator every shape parameter is drawn from, ``instance_id`` the instance id
recorded in the spec. The object comes at its rest state, in its category's canonical frame (the
root link's; the family's module documents it), centred in x and y and standing on z = 0, its
shape parameters in the spec's ``params``.
"""


@dataclass(frozen=True)
class Registry:
    """One object set's families.

    Attributes:
        namespace: prefixed to the category name before hashing it into the seed (``""`` for
            PM-Videos, ``"reart:"`` for ReArt-Videos).
        categories: category name -> ``make(rng, instance_id)``, in the set's order.
        n_instances: instances per category (ids 0 .. n_instances - 1 are the benchmark's).
    """

    namespace: str
    categories: Mapping[str, Maker]
    n_instances: int

    def instance_rng(self, category: str, instance_id: int) -> np.random.Generator:
        """The generator instance ``instance_id`` of ``category`` is drawn from.

        Seeded by ``SeedSequence([crc32(namespace + category), instance_id])``: stable across
        processes and platforms, and independent between instances.
        """
        key = zlib.crc32(f"{self.namespace}{category}".encode())
        return np.random.default_rng(np.random.SeedSequence([key, int(instance_id)]))

    def make_object(self, category: str, instance_id: int) -> ObjectSpec:
        """Build one procedural object.

        Args:
            category: one of :attr:`categories`.
            instance_id: a non-negative integer; ids 0 .. ``n_instances - 1`` are the
                benchmark's.

        Returns:
            The object at its rest state, in its category's canonical frame; its ``category`` is
            the plain category name.

        Raises:
            ValueError: if the category is unknown or the id is negative.
        """
        if category not in self.categories:
            known = ", ".join(self.categories)
            raise ValueError(f"unknown category {category!r}; known: {known}")
        if int(instance_id) < 0:
            raise ValueError(f"instance_id must be non-negative, got {instance_id}")
        make = self.categories[category]
        return make(self.instance_rng(category, instance_id), int(instance_id))
