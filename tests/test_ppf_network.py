"""ppf_tracker.network's fast paths against the plain computations they replace."""

from __future__ import annotations

import numpy as np
import torch
from scipy.spatial import cKDTree
from torch import nn

from ppf_tracker.network import (
    NetConfig,
    _gather,
    _max_pooled,
    _neighbour_rows,
    neighbour_indices,
)


def test_neighbours_are_a_k_d_tree_s_nearest_at_the_three_scales() -> None:
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.2, 0.2, (512, 3)).astype(np.float32)  # no two at the same distance
    cfg = NetConfig()
    k = cfg.k_context * cfg.dilation * 3
    _, nearest = cKDTree(points).query(points, k=k + 1)
    nearest = nearest[:, 1:]  # the point itself first
    expected = np.concatenate(
        [
            nearest[:, : cfg.k_local],
            nearest[:, : cfg.k_context * cfg.dilation : cfg.dilation],
            nearest[:, :: cfg.dilation * 3],
        ],
        1,
    )
    np.testing.assert_array_equal(neighbour_indices(points, cfg), expected)


def test_a_duplicated_point_is_not_its_own_neighbour() -> None:
    rng = np.random.default_rng(1)
    points = rng.uniform(-0.2, 0.2, (200, 3)).astype(np.float32)
    points = np.concatenate([points, points[:50]])  # a cloud sampled with replacement
    idx = neighbour_indices(points, NetConfig())
    assert not np.any(idx == np.arange(len(points))[:, None])
    assert np.all(idx[:50, 0] == np.arange(200, 250))  # the copy is the nearest


def test_the_encoder_s_rewrites_equal_the_plain_layers() -> None:
    """The factored first layer, the ReLU after the max and the gather, against the plain
    ``mlp(cat([ppf, feat[idx]])).amax``."""
    torch.manual_seed(0)
    mlp = nn.Sequential(nn.Linear(4 + 48, 64), nn.ReLU(), nn.Linear(64, 32), nn.ReLU())
    ppf, feat = torch.rand(2, 100, 12, 4), torch.randn(2, 100, 48)
    idx = torch.randint(0, 100, (2, 100, 12))
    gathered = torch.stack([feat[b][idx[b]] for b in range(2)])  # (2, 100, 12, 48)
    torch.testing.assert_close(_gather(feat, idx), gathered, atol=0, rtol=0)
    expected = mlp(torch.cat([ppf, gathered], -1)).amax(2)
    rows = _neighbour_rows(mlp[0], ppf, feat, idx)
    torch.testing.assert_close(_max_pooled(mlp[1:], rows, 2), expected, atol=1e-5, rtol=1e-5)
