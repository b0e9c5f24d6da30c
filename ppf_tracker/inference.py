"""Running the network on one cloud: per-point features, then per-pair voting distributions.

The same two calls serve tracking and validation, so both read the network's outputs the same
way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ppf_tracker.inputs import CloudInputs, PairInputs
from ppf_tracker.network import PPFNet
from ppf_tracker.targets import BinSpec, split_outputs


@dataclass(frozen=True, eq=False)
class PairDistributions:
    """The pair head's outputs as numpy float64.

    Attributes:
        probs: ``mu``, ``nu``, ``alpha``, ``beta`` -> (P, bins) distributions summing to 1.
        sign: (P,) probability of the right axis's sign bit.
        gamma: (P, 3) log extents relative to the category mean.
        weights: (P,) the pairs' weights.
    """

    probs: dict[str, np.ndarray]
    sign: np.ndarray
    gamma: np.ndarray
    weights: np.ndarray


def encode_cloud(net: PPFNet, cloud: CloudInputs) -> tuple[torch.Tensor, np.ndarray]:
    """Per-point features (S, F) and mask logits (S, K) of one cloud (inference mode: no
    autograd bookkeeping)."""
    with torch.inference_mode():
        feat, mask = net.encode(
            torch.from_numpy(cloud.points)[None],
            torch.from_numpy(cloud.normals)[None],
            torch.from_numpy(cloud.neighbours)[None],
        )
    return feat[0], mask[0].numpy()


def pair_distributions(
    net: PPFNet, bins: BinSpec, feat: torch.Tensor, pairs: PairInputs, net_parts: np.ndarray
) -> PairDistributions:
    """The voting distributions of every pair; ``net_parts[pairs.part]`` picks each pair's
    output group (the checkpoint's part index)."""
    i, j = torch.from_numpy(pairs.index[:, 0]), torch.from_numpy(pairs.index[:, 1])
    with torch.inference_mode():
        logits = net.pairs(feat[i], feat[j], pairs.ppf, torch.from_numpy(net_parts[pairs.part]))
    out = split_outputs(logits, bins)
    return PairDistributions(
        probs={
            k: torch.softmax(out[k], -1).numpy().astype(np.float64)
            for k in ("mu", "nu", "alpha", "beta")
        },
        sign=torch.sigmoid(out["sign"]).numpy().astype(np.float64),
        gamma=out["gamma"].numpy().astype(np.float64),
        weights=pairs.weights.numpy().astype(np.float64),
    )
