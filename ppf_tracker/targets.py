"""The SE(3)-invariant voting targets of a point pair, and their bins.

For a pair ``(p_i, p_j)`` of points of one part, ``d = (p_j - p_i) / ||p_j - p_i||``, the part's
centre ``o`` (its frame's origin), up axis ``e1`` (the part frame's z axis) and right axis ``e2``
(its x axis), all in one frame (camera or quasi-canonical: the targets do not depend on which):

- ``mu = (o - p_i) . d``: where along the pair's line the centre projects, metres;
- ``nu = ||(o - p_i) - mu d||``: the centre's distance from that line, metres (the centre lies on
  a circle of radius ``nu`` around the line);
- ``alpha = e1 . d`` and ``beta = e2 . d``: cosines of the pair direction to the up and right
  axes (the paper's Eq. 6);
- ``sign = [(e1 x d) . e2 > 0]``: given ``e1`` and ``beta`` two right axes are possible (mirror
  images in the plane of ``e1`` and ``d``); the sign bit picks one;
- ``gamma = log(extents / mean_extents)``: the part's size relative to the category mean.

The network predicts ``mu``, ``nu``, ``alpha``, ``beta`` as distributions over bins; the training
targets are Gaussian-smoothed one-hot bins (KL divergence loss).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BinSpec:
    """Bins of the voting targets.

    Attributes:
        radius_m: the largest centre distance modelled (metres); ``mu`` in [-r, r], ``nu`` in
            [0, r]. Set per category from the training data.
        mu_bins, nu_bins: bins of ``mu`` and ``nu``.
        cos_bins: bins of ``alpha`` and ``beta`` over [-1, 1].
        smoothing_bins: standard deviation of the Gaussian target smoothing, in bins.
    """

    radius_m: float
    mu_bins: int = 48
    nu_bins: int = 24
    cos_bins: int = 48
    smoothing_bins: float = 1.0

    @property
    def n_outputs(self) -> int:
        """Logits per pair and part: mu, nu, alpha, beta bins, one sign logit, three gammas."""
        return self.mu_bins + self.nu_bins + 2 * self.cos_bins + 1 + 3

    def ranges(self) -> dict[str, tuple[float, float, int]]:
        """``name -> (low, high, n_bins)`` for the four binned targets."""
        r = self.radius_m
        return {
            "mu": (-r, r, self.mu_bins),
            "nu": (0.0, r, self.nu_bins),
            "alpha": (-1.0, 1.0, self.cos_bins),
            "beta": (-1.0, 1.0, self.cos_bins),
        }


def pair_targets(
    p_i: np.ndarray, p_j: np.ndarray, centre: np.ndarray, up: np.ndarray, right: np.ndarray
) -> dict[str, np.ndarray]:
    """Exact voting targets of pairs.

    Args:
        p_i, p_j: (P, 3) metres, the pair's points.
        centre, up, right: (P, 3) or (3,), the part's origin (metres) and unit axes, same frame.

    Returns:
        ``mu``, ``nu`` (P,) metres; ``alpha``, ``beta`` (P,) cosines; ``sign`` (P,) float 0/1.
    """
    d = p_j - p_i
    d = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-12)
    rel = centre - p_i
    mu = np.sum(rel * d, -1)
    nu = np.linalg.norm(rel - mu[:, None] * d, axis=-1)
    up = np.broadcast_to(up, d.shape)
    right = np.broadcast_to(right, d.shape)
    return {
        "mu": mu,
        "nu": nu,
        "alpha": np.sum(up * d, -1),
        "beta": np.sum(right * d, -1),
        "sign": (np.sum(np.cross(up, d) * right, -1) > 0).astype(np.float32),
    }


def bin_position(
    values: np.ndarray, low: float, high: float, n_bins: int, out: np.ndarray | None = None
) -> np.ndarray:
    """Continuous bin coordinate of values: bin b covers [b, b + 1), centre at b + 0.5.

    ``out``: a float array of the values' shape to write into (it may be ``values`` itself:
    the voting's large arrays are converted in place); the same arithmetic either way."""
    if out is None:
        return (np.asarray(values) - low) / (high - low) * n_bins
    np.subtract(values, low, out=out)
    out /= high - low
    out *= n_bins
    return out


def bin_values(low: float, high: float, n_bins: int) -> np.ndarray:
    """(n_bins,) the value at each bin's centre."""
    return low + (np.arange(n_bins) + 0.5) * (high - low) / n_bins


def soft_bins(values: np.ndarray, low: float, high: float, n_bins: int, sigma: float) -> np.ndarray:
    """Gaussian-smoothed one-hot targets: (P,) values -> (P, n_bins) float32 rows summing to 1."""
    pos = np.clip(bin_position(values, low, high, n_bins), 0, n_bins - 1e-6)
    centres = np.arange(n_bins) + 0.5
    w = np.exp(-0.5 * ((centres[None, :] - pos[:, None]) / sigma) ** 2)
    return (w / w.sum(1, keepdims=True)).astype(np.float32)


def split_outputs(logits, bins: BinSpec) -> dict:
    """Split (P, n_outputs) pair logits (numpy or torch) into named slices.

    Returns ``mu``, ``nu``, ``alpha``, ``beta`` (bin logits), ``sign`` (P,) logit and
    ``gamma`` (P, 3) (log extents relative to the category mean, not a logit).
    """
    sizes = [bins.mu_bins, bins.nu_bins, bins.cos_bins, bins.cos_bins, 1, 3]
    names = ["mu", "nu", "alpha", "beta", "sign", "gamma"]
    out, start = {}, 0
    for name, size in zip(names, sizes, strict=True):
        out[name] = logits[:, start : start + size]
        start += size
    out["sign"] = out["sign"][:, 0]
    return out
