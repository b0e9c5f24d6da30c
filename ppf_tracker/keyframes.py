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

Distances to the model's surface, not to its samples (``KeyframeConfig.distance``): the
tracker's model is its own observations, sampled as densely as the 512 points of the first
frame allow, so on a large part its points are 2-3 cm apart (a drawer cabinet) and an
observation lying exactly on its surface is still 1-3 cm from the nearest model point. Read
literally, the rule then took no keyframe after frame 0 on any drawer or dishwasher part, while
on eyeglasses (model points 1 mm apart) it took nearly every frame. So each observed point's
distance is taken less the spacing of the model point it meets (that point's distance to its
nearest other model point, clipped at 0): about the distance to the surface the samples stand
for. On a dense model (eyeglasses', 1 mm) that changes the energy by a millimetre. The canonical
control's part clouds (1024 points a part) are as sparse on large parts (drawer body 24 mm,
dishwasher 17-26 mm, median spacing on validation videos), so it applies to them as well.

At least a third of a second between a part's keyframes (``KeyframeConfig.min_interval_s``;
the paper states no minimum): with the surface distance the rule took nearly every frame on
PM-Videos, so each frame's small error became the next reference and the model grew with it, as
with no keyframes at all. Keeping a reference for at least 1/3 s (5 frames at 15 frames/s, 2 at
stride 4) keeps the energy test and lets the pose be voted against an older, settled reference
(the figures that chose it: docs/PPF_TRACKER.md). A time rather than a frame count, so that a
strided video keeps a reference for as long. The robot keeps the paper's rule.

Why directed (observed to model) and not symmetric: the symmetric sum also counts model points
that this view does not see, so ``E`` grows with the model's size and with every change of view;
on PM-Videos laptops it never fell below 1 cm, and no keyframe was ever taken (measured on a
100-frame validation video).
"""

from __future__ import annotations

import math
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
        min_interval_s: in ``dynamic`` mode, the least time from a part's keyframe to its next,
            seconds of the frames' timestamps (0: any frame may be one, the paper's rule; see
            the module docstring). Without timestamps there is no minimum.
        distance: ``surface`` (each distance less the spacing of the model point it meets, see
            the module docstring) or ``points`` (the distance to the nearest model point).
    """

    mode: Literal["none", "fixed", "dynamic"] = "dynamic"
    interval: int = 15
    phi_m: float = 0.01
    distance: Literal["surface", "points"] = "surface"
    min_interval_s: float = 1.0 / 3.0


def sample_spacing(points: np.ndarray, tree: cKDTree | None = None) -> np.ndarray:
    """(M,) each of the (M, 3) points' distance to its nearest other point, metres (0 for a
    single point). ``tree``: a k-d tree of ``points`` when one exists."""
    if len(points) < 2:
        return np.zeros(len(points))
    dist, _ = (cKDTree(points) if tree is None else tree).query(points, k=2)
    return dist[:, 1]


def grown_spacing(before: np.ndarray, points: np.ndarray, tree: cKDTree) -> np.ndarray:
    """:func:`sample_spacing` of a grown model, from the spacing of the model it grew from.

    Args:
        before: (B,) the spacing of the model before, whose B points are the first B of
            ``points`` (a fused model keeps its old points and appends the new ones).
        points: (M, 3) the grown model's points, M >= B; ``tree`` their k-d tree.

    Returns:
        (M,) the same values as ``sample_spacing(points)``: an old point's nearest other point
        is its old one or an added point; only the added points are searched in the whole
        model (4000 points of which 100 added: 2.45 ms against 3.25 searched whole, measured).
    """
    n = len(before)
    added = points[n:]
    if n < 2 or len(added) == 0:
        return sample_spacing(points, tree)
    nearest_added, _ = cKDTree(added).query(points[:n])
    return np.concatenate([np.minimum(before, nearest_added), tree.query(added, k=2)[0][:, 1]])


def keyframe_energy(
    predicted: np.ndarray,
    observed: np.ndarray,
    tree: cKDTree | None = None,
    spacing: np.ndarray | None = None,
) -> float:
    """``(D_C + D_H) / |P|`` in metres, for (M, 3) predicted and (N, 3) observed points.

    ``tree``: a k-d tree of ``predicted`` when one exists (the distances are rigid-invariant, so
    the tracker passes its model's tree and the observation moved into the part frame).
    ``spacing``: (M,) the predicted points' :func:`sample_spacing`; given, each distance is
    taken less the spacing of the predicted point it meets, clipped at 0 (the distance to the
    sampled surface; None: to the nearest sample). Returns ``inf`` when either cloud is empty.
    """
    if len(predicted) == 0 or len(observed) == 0:
        return float("inf")
    dist, nearest = (cKDTree(predicted) if tree is None else tree).query(observed)
    if spacing is not None:
        dist = np.maximum(dist - spacing[nearest], 0.0)
    return float(dist.sum() + dist.max()) / len(observed)


def needs_energy(cfg: KeyframeConfig, seconds_since_keyframe: float) -> bool:
    """Whether :func:`is_new_keyframe` reads the energy at this frame (only the dynamic rule
    does, and only once ``min_interval_s`` has passed; timestamps a frame period apart are
    compared with a microsecond's tolerance for their rounding)."""
    return cfg.mode == "dynamic" and seconds_since_keyframe >= cfg.min_interval_s - 1e-6


def is_new_keyframe(
    cfg: KeyframeConfig,
    frames_since_keyframe: int,
    energy: float,
    seconds_since_keyframe: float = math.inf,
) -> bool:
    """The policy's decision for one part at one frame (``frames_since_keyframe`` >= 1;
    ``seconds_since_keyframe``: the time since the part's keyframe, inf when not known)."""
    if cfg.mode == "none":
        return True
    if cfg.mode == "fixed":
        return frames_since_keyframe >= cfg.interval
    return needs_energy(cfg, seconds_since_keyframe) and energy < cfg.phi_m
