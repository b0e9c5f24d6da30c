"""The train/test split of a category's instances, fixed before any video is made.

The split depends only on the category and the instance ids, not on a store's seed, so that a
model trained on one store's train split never sees a test instance of another store.
"""

from __future__ import annotations

import zlib

import numpy as np

TEST_FRACTION = 0.2


def split_instances(
    category: str, instance_ids: list[str], test_fraction: float = TEST_FRACTION
) -> dict[str, list[str]]:
    """Split ids into ``{"train": [...], "test": [...]}``, each sorted, deterministically.

    Args:
        category: seeds the permutation (crc32 of the name).
        instance_ids: every instance of the category.
        test_fraction: share of instances in the test split; the test split always has at least
            one instance and, from two instances on, the train split too. A single instance is
            a test instance: a store of one model is for evaluating a trained method.
    """
    ids = sorted(instance_ids)
    rng = np.random.default_rng(zlib.crc32(f"split:{category}".encode()))
    order = rng.permutation(len(ids))
    n_test = int(round(test_fraction * len(ids)))
    n_test = min(max(n_test, 1), max(len(ids) - 1, 1)) if ids else 0
    test = sorted(ids[i] for i in order[:n_test])
    train = sorted(ids[i] for i in order[n_test:])
    return {"train": train, "test": test}
