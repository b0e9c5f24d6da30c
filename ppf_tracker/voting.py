"""Voting a part's pose from its pairs' predicted distributions, in small windows.

Centre: every pair's centre lies on a circle around its line (``mu``, ``nu``); the circles are
sampled and accumulated in a voxel grid of a small window around a reference centre (the
previous estimate in the keyframe's quasi-canonical frame), then the peak is refined by
Gauss-Newton on the circles' distances to it.

Orientation: the up axis ``e1`` is voted on a Fibonacci spherical cap around the reference up
axis (each candidate scores ``sum_p w_p P_p(alpha = d_p . e1)``), coarse to fine; then the
right axis ``e2`` on the circle perpendicular to ``e1``, with the ``beta`` distribution and the
sign bit. Keeping the vote inside the window also resolves the symmetries of box-like parts
(measured in an early study: only the small window resolves a lid's 180-degree symmetry).

All inputs are numpy: pair points ``(P, 3)`` metres, distributions ``(P, bins)`` summing to 1,
pair weights ``(P,)``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ppf_tracker.targets import BinSpec, bin_position


@dataclass(frozen=True)
class VoteConfig:
    """Voting windows and resolutions.

    Attributes:
        centre_window_m: half-width of the cubic centre window, metres.
        voxel_m: centre grid cell, metres.
        circle_samples: points per pair circle.
        refine_tolerance_m: circles farther than this from the peak are ignored in refinement.
        rotation_window_deg: half-angle of the orientation window around the reference axes.
        up_candidates: Fibonacci cap points of the first, coarse up-axis vote.
    """

    centre_window_m: float = 0.06
    voxel_m: float = 0.004
    circle_samples: int = 36
    refine_tolerance_m: float = 0.015
    rotation_window_deg: float = 25.0
    up_candidates: int = 300


_BLOCK = 64
"""Up-axis candidates scored at a time (see ``vote_orientation``)."""


def fibonacci_cap(n: int, half_angle: float, axis: np.ndarray) -> np.ndarray:
    """(n, 3) nearly uniform unit vectors within ``half_angle`` (radians) of the unit ``axis``."""
    return _cap_about_z(n, half_angle) @ _frame_with_z(axis).T


@functools.lru_cache(maxsize=64)
def _cap_about_z(n: int, half_angle: float) -> np.ndarray:
    """:func:`fibonacci_cap` about the z axis, read-only: every vote asks for the same few caps
    (the coarse window, then the same shrinking refinement steps)."""
    i = np.arange(n) + 0.5
    z = 1 - i / n * (1 - np.cos(half_angle))
    phi = i * np.pi * (3 - np.sqrt(5))
    r = np.sqrt(np.maximum(0, 1 - z**2))
    cap = np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)
    cap.flags.writeable = False
    return cap


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of (..., 3) arrays, the same arithmetic without its axis handling (which
    took a tenth of a vote's time on 256 pairs)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], -1)


def _frame_with_z(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit ``axis``."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = _cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, _cross(z, x), z], 1)


def _mode_subbin(prob: np.ndarray, low: float, high: float, half: int = 2) -> tuple:
    """Per row: the mode refined by a parabola through the log-probabilities of its
    neighbours (exact for a Gaussian), and the probability mass within ``half`` bins of it."""
    n = prob.shape[1]
    mode = prob.argmax(1)
    rows = np.arange(len(prob))
    # the log of just the three bins used (of the whole array it was most of the time)
    near = np.stack([np.maximum(mode - 1, 0), mode, np.minimum(mode + 1, n - 1)], 1)
    left, centre, right = np.log(np.maximum(prob[rows[:, None], near], 1e-12)).T
    curvature = left - 2 * centre + right
    shift = np.where(
        curvature < -1e-9, 0.5 * (left - right) / np.where(curvature < -1e-9, curvature, -1.0), 0.0
    )
    pos = mode + 0.5 + np.clip(shift, -0.5, 0.5)
    offs = np.clip(mode[:, None] + np.arange(-half, half + 1)[None], 0, n - 1)
    mass = np.take_along_axis(prob, offs, 1).sum(1)
    return low + pos * (high - low) / n, mass


def _interp(prob: np.ndarray, values: np.ndarray, low: float, high: float) -> np.ndarray:
    """Linear interpolation of each row's distribution at (P, M) values -> (P, M).

    ``values`` is overwritten (every caller passes a fresh product): the bin positions and the
    two-point blend are computed in place, since on the (256, 300) arrays of an up-axis vote the
    temporaries cost more than the arithmetic.
    """
    n = prob.shape[1]
    pos = bin_position(values, low, high, n, out=values)
    pos -= 0.5
    np.clip(pos, 0, n - 1 - 1e-9, out=pos)
    lo = pos.astype(np.int64)
    frac = np.subtract(pos, lo, out=pos)
    # flat indices of each row's bin (lo <= n - 2, so lo + 1 is always in the row)
    lo += (np.arange(len(prob)) * n).reshape((-1,) + (1,) * (lo.ndim - 1))
    flat = np.ascontiguousarray(prob).ravel()
    below = flat.take(lo)
    lo += 1
    above = flat.take(lo)
    below *= 1 - frac
    above *= frac
    below += above
    return below


def vote_centre(
    p_i: np.ndarray,
    p_j: np.ndarray,
    mu_prob: np.ndarray,
    nu_prob: np.ndarray,
    weights: np.ndarray,
    spec: BinSpec,
    reference: np.ndarray,
    cfg: VoteConfig,
) -> np.ndarray:
    """The part centre (3,) metres, voted within ``cfg.centre_window_m`` of ``reference``."""
    rng = spec.ranges()
    mu, mu_mass = _mode_subbin(mu_prob, *rng["mu"][:2])
    nu, nu_mass = _mode_subbin(nu_prob, *rng["nu"][:2])
    d = p_j - p_i
    length = np.linalg.norm(d, axis=1, keepdims=True)
    d /= np.maximum(length, 1e-12)
    # two coincident points (a cloud with fewer pixels than points repeats some) have no line,
    # so no circle: such a pair gets no weight
    w = np.where(length[:, 0] > 1e-12, weights * mu_mass * nu_mass, 0.0)
    helper = np.where(np.abs(d[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    a = _cross(d, helper)
    a /= np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-12)
    b = _cross(d, a)
    theta = np.linspace(0, 2 * np.pi, cfg.circle_samples, endpoint=False)
    foot = p_i + mu[:, None] * d
    # foot + nu (cos a + sin b) per pair and angle, (P, samples, 3), in place
    votes = np.cos(theta)[None, :, None] * a[:, None]
    votes += np.sin(theta)[None, :, None] * b[:, None]
    votes *= nu[:, None, None]
    votes += foot[:, None]
    votes = votes.reshape(-1, 3)
    vw = np.repeat(w, cfg.circle_samples)
    n_cells = int(np.ceil(2 * cfg.centre_window_m / cfg.voxel_m))
    grid = votes - reference  # the cell coordinates, in place: (v - ref + half width) / voxel
    grid += cfg.centre_window_m
    grid /= cfg.voxel_m
    cell = np.floor(grid, out=grid).astype(np.int64)
    # 0 <= cell < n_cells for all three axes, in one comparison: a negative cell read as
    # unsigned is larger than any count
    ok = cell.view(np.uint64) < n_cells
    inside = ok[:, 0] & ok[:, 1] & ok[:, 2]
    if not inside.any() or vw[inside].sum() <= 0:
        return np.asarray(reference, dtype=np.float64).copy()
    kept = cell[inside]
    flat = (kept[:, 0] * n_cells + kept[:, 1]) * n_cells + kept[:, 2]
    acc = np.bincount(flat, weights=vw[inside], minlength=n_cells**3)
    peak = np.array(np.unravel_index(int(acc.argmax()), (n_cells,) * 3))
    centre = reference - cfg.centre_window_m + (peak + 0.5) * cfg.voxel_m
    # Refine by Gauss-Newton on each circle's distance to the centre: an axial residual (along
    # the pair's line) and a radial one (distance from the line minus nu). Circles farther than
    # the tolerance are ignored; the tolerance shrinks as the estimate settles.
    tol_m = cfg.refine_tolerance_m
    for tol in (2 * tol_m, tol_m, tol_m, tol_m / 2, tol_m / 2, tol_m / 2):
        rel = centre - foot
        axial = np.sum(rel * d, 1)
        perp = rel - axial[:, None] * d
        dist = np.linalg.norm(perp, axis=1)
        radial_dir = perp / np.maximum(dist, 1e-12)[:, None]
        radial = dist - nu
        near = np.hypot(axial, radial) < tol
        if w[near].sum() <= 0:
            break
        wn = w[near]
        jac = np.stack([d[near], radial_dir[near]], 1)  # (n, 2, 3)
        res = np.stack([axial[near], radial[near]], 1)  # (n, 2)
        h = np.einsum("nri,nrj->ij", wn[:, None, None] * jac, jac) + 1e-6 * wn.sum() * np.eye(3)
        g = np.einsum("n,nri,nr->i", wn, jac, res)
        centre = centre - np.linalg.solve(h, g)
    return np.clip(centre, reference - cfg.centre_window_m, reference + cfg.centre_window_m)


def vote_orientation(
    d: np.ndarray,
    alpha_prob: np.ndarray,
    beta_prob: np.ndarray,
    sign_prob: np.ndarray,
    weights: np.ndarray,
    reference: np.ndarray,
    cfg: VoteConfig,
) -> np.ndarray:
    """The part rotation (3, 3), voted within ``cfg.rotation_window_deg`` of ``reference``.

    Args:
        d: (P, 3) unit pair directions.
        alpha_prob, beta_prob: (P, bins) distributions of ``e1 . d`` and ``e2 . d``.
        sign_prob: (P,) probability that ``(e1 x d) . e2 > 0``.
        weights: (P,) pair weights.
        reference: (3, 3) the reference rotation (columns: x = right, y, z = up).
    """
    window = np.deg2rad(cfg.rotation_window_deg)

    def up_score(cands: np.ndarray) -> np.ndarray:
        # in blocks of candidates whose (P, block) temporaries stay in the core's cache: the
        # coarse vote's 300 at once made arrays of 600 KB, which took 3.5 times as long per
        # candidate as half as many pairs did
        return np.concatenate(
            [
                weights @ _interp(alpha_prob, d @ cands[i : i + _BLOCK].T, -1.0, 1.0)
                for i in range(0, len(cands), _BLOCK)
            ]
        )

    cands = fibonacci_cap(cfg.up_candidates, window, reference[:, 2])
    spacing = window * np.sqrt(4.0 / cfg.up_candidates)
    up = cands[int(up_score(cands).argmax())]
    for _ in range(3):
        cands = np.vstack([up, fibonacci_cap(60, 1.5 * spacing, up)])
        up = cands[int(up_score(cands).argmax())]
        spacing /= 3
    up /= np.linalg.norm(up)

    r0 = reference[:, 0] - (reference[:, 0] @ up) * up
    r0 /= np.linalg.norm(r0)
    s0 = _cross(up, r0)

    def right_candidates(phi: np.ndarray) -> np.ndarray:
        return np.cos(phi)[:, None] * r0 + np.sin(phi)[:, None] * s0

    up_x_d = _cross(up, d)

    def right_score(cands: np.ndarray) -> np.ndarray:
        p_beta = _interp(beta_prob, d @ cands.T, -1.0, 1.0)
        positive = (up_x_d @ cands.T) > 0
        p_sign = np.where(positive, sign_prob[:, None], 1 - sign_prob[:, None])
        return weights @ (p_beta * p_sign)

    step = np.deg2rad(1.0)
    phi = np.arange(-window, window + step / 2, step)
    best = phi[int(right_score(right_candidates(phi)).argmax())]
    for _ in range(2):
        phi = best + np.linspace(-step, step, 11)
        best = phi[int(right_score(right_candidates(phi)).argmax())]
        step /= 5
    right = right_candidates(np.array([best]))[0]
    return np.stack([right, _cross(up, right), up], 1)


def vote_pose(
    p_i: np.ndarray,
    p_j: np.ndarray,
    probs: dict[str, np.ndarray],
    sign_prob: np.ndarray,
    weights: np.ndarray,
    spec: BinSpec,
    reference: np.ndarray,
    cfg: VoteConfig,
) -> np.ndarray:
    """A part's (4, 4) pose from its pairs: the centre and the orientation, each voted in its
    window around the (4, 4) ``reference``; ``probs`` holds the (P, bins) distributions of
    ``mu``, ``nu``, ``alpha`` and ``beta``."""
    centre = vote_centre(p_i, p_j, probs["mu"], probs["nu"], weights, spec, reference[:3, 3], cfg)
    d = p_j - p_i
    d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    rotation = vote_orientation(
        d, probs["alpha"], probs["beta"], sign_prob, weights, reference[:3, :3], cfg
    )
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, centre
    return pose
