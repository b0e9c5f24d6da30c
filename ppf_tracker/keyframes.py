"""Keyframe policies: none (chain every frame), fixed interval, and the paper's dynamic rule.

The dynamic rule (the paper's Sec. 3.1): the energy

    E = (D_C + D_H) / |P|

between the posed part model ``P_hat`` (built from the part's keyframe observations, moved by
the current estimate) and the observed points ``P`` assigned to the part. The paper leaves the
distances' exact form open; here ``D_C`` is the chamfer distance from every observed point to
its nearest posed model point, **summed** (metres), ``D_H`` the largest of those distances (the
directed Hausdorff distance, metres) and ``|P|`` the number of observed points, so ``E`` is in
metres: the mean distance of the observation from the posed model, plus a small outlier term.
When ``E < phi`` (the paper's ``phi = 0.01``, 1 cm) the frame is consistent with the model and
becomes the part's new keyframe.

Why directed (observed to model) and not symmetric: the symmetric sum also counts model points
that this view does not see, so ``E`` grows with the model's size and with every change of view;
on PM-Videos laptops it never fell below 1 cm, and no keyframe was ever taken (measured on a
100-frame validation video).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class KeyframeConfig:
    """When a frame becomes a part's keyframe.

    Attributes:
        mode: ``none`` (every frame: the previous estimate is always the reference),
            ``fixed`` (every ``interval`` tracked frames) or ``dynamic`` (energy below ``phi``).
        interval: frames between keyframes in ``fixed`` mode.
        phi_m: the dynamic threshold on the energy, metres.
    """

    mode: Literal["none", "fixed", "dynamic"] = "dynamic"
    interval: int = 15
    phi_m: float = 0.01


def keyframe_energy(
    predicted: np.ndarray, observed: np.ndarray, tree: cKDTree | None = None
) -> float:
    """``(D_C + D_H) / |P|`` in metres, for (M, 3) predicted and (N, 3) observed points.

    ``tree``: a k-d tree of ``predicted`` when one exists (the distances are rigid-invariant, so
    the tracker passes its model's tree and the observation moved into the part frame).
    Returns ``inf`` when either cloud is empty.
    """
    if len(predicted) == 0 or len(observed) == 0:
        return float("inf")
    dist, _ = (cKDTree(predicted) if tree is None else tree).query(observed)
    return float(dist.sum() + dist.max()) / len(observed)


def is_new_keyframe(cfg: KeyframeConfig, frames_since_keyframe: int, energy: float) -> bool:
    """The policy's decision for one part at one frame (``frames_since_keyframe`` >= 1)."""
    if cfg.mode == "none":
        return True
    if cfg.mode == "fixed":
        return frames_since_keyframe >= cfg.interval
    return energy < cfg.phi_m
