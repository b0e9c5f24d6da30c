"""Turning one frame's cloud into network inputs, the same way in training and in tracking."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ppf_tracker.features import estimate_normals, pair_weights, point_pair_features, sample_pairs
from ppf_tracker.network import NetConfig, neighbour_indices


@dataclass(frozen=True, eq=False)
class CloudInputs:
    """A subsampled cloud with normals and neighbourhoods.

    Attributes:
        index: (S,) int64 indices of the kept points in the original cloud.
        points: (S, 3) float32 metres.
        normals: (S, 3) float32 unit, oriented towards the camera.
        neighbours: (S, k) int64 (``network.neighbour_indices``).
    """

    index: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    neighbours: np.ndarray


def cloud_inputs(
    points: np.ndarray,
    n_points: int,
    rng: np.random.Generator,
    net_config: NetConfig,
) -> CloudInputs:
    """Subsample (N, 3) camera-frame points to ``n_points`` and build the encoder's inputs.

    The normals are estimated at the kept points only, in the neighbourhoods of the full cloud
    (denser than the subsample's); training and tracking both take them from here.
    """
    points = np.asarray(points, np.float32)
    n = len(points)
    index = np.sort(rng.choice(n, n_points, replace=n < n_points))
    sub = points[index]
    normals = estimate_normals(points, at=index)
    return CloudInputs(index, sub, normals, neighbour_indices(sub, net_config))


@dataclass(frozen=True, eq=False)
class PairInputs:
    """Sampled point pairs of all parts of one cloud.

    Attributes:
        index: (P, 2) int64 indices into the cloud's subsampled points.
        part: (P,) int64 the part each pair belongs to (both points assigned to it).
        ppf: (P, 4) float32 tensor, the pair's PPF.
        weights: (P,) float32 tensor, the paper's pair weights.
    """

    index: np.ndarray
    part: np.ndarray
    ppf: torch.Tensor
    weights: torch.Tensor


def pair_inputs(
    cloud: CloudInputs,
    labels: np.ndarray,
    n_parts: int,
    n_pairs: int,
    min_points: int,
    rng: np.random.Generator,
) -> PairInputs:
    """``n_pairs`` pairs per part among the points ``labels`` assigns to it.

    Args:
        labels: (S,) int part index per subsampled point (a value >= ``n_parts``: no part).
        min_points: a part with fewer points gets no pairs.
    """
    index, part = [], []
    for k in range(n_parts):
        members = np.flatnonzero(labels == k)
        if len(members) >= max(min_points, 2):
            index.append(sample_pairs(members, n_pairs, rng))
            part.append(np.full(n_pairs, k, np.int64))
    if not index:
        empty = torch.zeros((0, 4))
        return PairInputs(np.zeros((0, 2), np.int64), np.zeros(0, np.int64), empty, empty[:, 0])
    index, part = np.concatenate(index), np.concatenate(part)
    p = torch.from_numpy(cloud.points)
    n = torch.from_numpy(cloud.normals)
    i, j = torch.from_numpy(index[:, 0]), torch.from_numpy(index[:, 1])
    return PairInputs(
        index, part, point_pair_features(p[i], n[i], p[j], n[j]), pair_weights(n[i], n[j])
    )
