"""The ranges a procedural family's shape parameters are drawn from."""

from __future__ import annotations

import numpy as np

Range = tuple[float, float]
"""A closed interval ``(low, high)`` a value is drawn uniformly from (metres unless named)."""


def uniform(rng: np.random.Generator, bounds: Range) -> float:
    """One draw ``rng.uniform(low, high)``, as a Python float (JSON-plain)."""
    return float(rng.uniform(*bounds))
