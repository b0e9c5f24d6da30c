"""The PPF network in plain torch: an SE(3)-invariant point encoder, a pair head, a mask head.

Everything the network sees is invariant under rigid motions of the cloud: the encoder's local
inputs are point-pair features between a point and its neighbours (PointNet++ style: three scales
of local neighbourhoods, the fine one and two dilated coarse ones, max-pooled, plus a global
max-pooled context), and the pair head's inputs
are the two points' features and the pair's own PPF. So the per-point features are computed once
per frame for all parts, and the quasi-canonicalisation does not change them (it decides the
voting windows; see ``voting.py``).

Shapes (B clouds of S points, P pairs, K parts, F feature channels):
- ``points``, ``normals``: (B, S, 3) float32, metres / unit;
- ``neighbours``: (B, S, k) int64 indices into the same cloud, nearest first;
- point features (B, S, F); mask logits (B, S, K);
- pair outputs: (P, n_outputs) logits for the pair's own part (``BinSpec.n_outputs``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ppf_tracker.features import point_pair_features


@dataclass(frozen=True)
class NetConfig:
    """Network sizes.

    Attributes:
        k_local: neighbours of the fine scale.
        k_context: neighbours of each coarse scale (taken from the ``k_context * dilation``
            nearest, every ``dilation``-th).
        dilation: stride of the first coarse neighbourhood; the second uses ``3 * dilation``.
        features: per-point feature channels F.
        hidden: width of the pair head.
    """

    k_local: int = 12
    k_context: int = 12
    dilation: int = 3
    features: int = 64
    hidden: int = 128


def _mlp(*sizes: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:], strict=True):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


def neighbour_indices(points: np.ndarray, cfg: NetConfig) -> np.ndarray:
    """(S, 3) points -> (S, k_local + 2 k_context) int64 indices: the fine neighbours, then
    the two dilated coarse scales."""
    k = cfg.k_context * cfg.dilation * 3
    # All pairwise squared distances, the k + 1 nearest of each row partitioned off and only
    # they sorted: a fifth of the points are wanted, and on 512 points this is 2.5 times
    # faster than a k-d tree query of 109 neighbours.
    p = np.asarray(points, np.float64)
    sq = np.einsum("ij,ij->i", p, p)
    d2 = sq[:, None] + sq[None] - 2 * p @ p.T
    np.fill_diagonal(d2, -1.0)  # the point itself first, even beside a duplicate
    kept = min(k + 1, len(p))
    near = np.argpartition(d2, kept - 1, 1)[:, :kept]
    near = np.take_along_axis(near, np.argsort(np.take_along_axis(d2, near, 1), 1), 1)
    idx = near[:, 1:]  # drop the point itself
    if idx.shape[1] < k:
        idx = np.concatenate([idx, np.repeat(idx[:, -1:], k - idx.shape[1], 1)], 1)
    mid = idx[:, : cfg.k_context * cfg.dilation : cfg.dilation]
    far = idx[:, :: cfg.dilation * 3]
    return np.concatenate([idx[:, : cfg.k_local], mid, far], 1).astype(np.int64)


def _gather(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """x (B, S, C), idx (B, S, k) -> (B, S, k, C): row ``idx`` of each cloud's points.

    One ``index_select`` on the flattened batch: four times faster on a CPU than
    ``torch.gather`` with an index expanded over the channels.
    """
    b, s, k = idx.shape
    rows = (idx + torch.arange(b, device=idx.device)[:, None, None] * x.shape[1]).reshape(-1)
    return x.reshape(-1, x.shape[-1]).index_select(0, rows).reshape(b, s, k, x.shape[-1])


def _max_pooled(mlp: nn.Sequential, x: torch.Tensor, dim: int) -> torch.Tensor:
    """``mlp(x).amax(dim)`` for an ``mlp`` ending in a ReLU, with that ReLU after the max: they
    commute (ReLU is monotonic), and the max leaves k times fewer values to clamp."""
    assert isinstance(mlp[-1], nn.ReLU)
    return torch.relu(mlp[:-1](x).amax(dim))


def _neighbour_rows(
    layer: nn.Linear, ppf: torch.Tensor, feat: torch.Tensor, idx: torch.Tensor
) -> torch.Tensor:
    """``layer(cat([ppf, gather(feat, idx)], -1))``: ppf (B, S, k, 4), feat (B, S, C),
    idx (B, S, k) -> (B, S, k, out).

    The layer is linear, so its weights are applied to the S point features before they are
    gathered into the S * k neighbour rows (k times fewer products; the same parameters, equal
    up to float rounding).
    """
    w_ppf, w_feat = layer.weight[:, : ppf.shape[-1]], layer.weight[:, ppf.shape[-1] :]
    rows = torch.addmm(layer.bias, ppf.reshape(-1, ppf.shape[-1]), w_ppf.T)
    return rows.reshape(*idx.shape, -1).add_(_gather(feat @ w_feat.T, idx))


class PPFNet(nn.Module):
    """Encoder, mask head and a per-part pair head (see the module docstring)."""

    def __init__(self, n_parts: int, n_outputs: int, scale_m: float, cfg: NetConfig) -> None:
        super().__init__()
        self.cfg, self.n_parts, self.n_outputs, self.scale_m = cfg, n_parts, n_outputs, scale_m
        f = cfg.features
        self.local = _mlp(4, 32, 48)
        self.context = _mlp(4 + 48, 64)
        self.far = _mlp(4 + 64, 64)
        self.glob = _mlp(48 + 64 + 64, 128)
        self.point = nn.Sequential(_mlp(48 + 64 + 64 + 128, 96), nn.Linear(96, f))
        self.mask = nn.Sequential(_mlp(f, 64), nn.Linear(64, n_parts))
        self.pair = _mlp(2 * f + 4, cfg.hidden, cfg.hidden)
        self.pair_out = nn.Parameter(torch.randn(n_parts, cfg.hidden, n_outputs) * 0.02)
        self.pair_bias = nn.Parameter(torch.zeros(n_parts, n_outputs))

    def _ppf_inputs(self, ppf: torch.Tensor) -> torch.Tensor:
        """Distances in units of the category scale, angles in units of pi."""
        scale = torch.tensor(
            [1.0 / self.scale_m, 1 / np.pi, 1 / np.pi, 1 / np.pi], device=ppf.device
        )
        return ppf * scale

    def encode(
        self, points: torch.Tensor, normals: torch.Tensor, neighbours: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-point features (B, S, F) and mask logits (B, S, K)."""
        k1, k2 = self.cfg.k_local, self.cfg.k_context
        fine, mid, far = (
            neighbours[..., :k1],
            neighbours[..., k1 : k1 + k2],
            neighbours[..., k1 + k2 :],
        )
        p, n = points[:, :, None], normals[:, :, None]

        def ppf(idx: torch.Tensor) -> torch.Tensor:
            pair = point_pair_features(p, n, _gather(points, idx), _gather(normals, idx))
            return self._ppf_inputs(pair)

        f1 = _max_pooled(self.local, ppf(fine), 2)
        f2 = _max_pooled(self.context[1:], _neighbour_rows(self.context[0], ppf(mid), f1, mid), 2)
        f3 = _max_pooled(self.far[1:], _neighbour_rows(self.far[0], ppf(far), f2, far), 2)
        local = torch.cat([f1, f2, f3], -1)
        g = _max_pooled(self.glob, local, 1)[:, None].expand(-1, local.shape[1], -1)
        feat = self.point(torch.cat([local, g], -1))
        return feat, self.mask(feat)

    def pairs(
        self,
        feat_i: torch.Tensor,
        feat_j: torch.Tensor,
        ppf: torch.Tensor,
        part: torch.Tensor,
    ) -> torch.Tensor:
        """Pair logits (P, n_outputs) from features (P, F) of both points, PPF (P, 4), part (P,)."""
        h = self.pair(torch.cat([feat_i, feat_j, self._ppf_inputs(ppf)], -1))
        out = torch.empty(h.shape[0], self.n_outputs, dtype=h.dtype, device=h.device)
        for k in torch.unique(part).tolist():
            sel = part == k
            out[sel] = h[sel] @ self.pair_out[k] + self.pair_bias[k]
        return out
