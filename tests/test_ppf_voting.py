"""Voting with exact (ground-truth) targets recovers a known pose; the window bounds the vote."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ppf_tracker.lie import so3_exp, so3_log
from ppf_tracker.targets import BinSpec, pair_targets, soft_bins
from ppf_tracker.voting import VoteConfig, fibonacci_cap, vote_centre, vote_orientation


def _exact_votes(seed: int, spec: BinSpec):
    rng = np.random.default_rng(seed)
    box = rng.uniform(-1, 1, (600, 3)) * [0.15, 0.1, 0.02]
    rot = Rotation.random(random_state=seed).as_matrix()
    centre = rng.normal(0, 0.1, 3) + [0, 0, 0.8]
    pts = box @ rot.T + centre
    idx = rng.integers(0, len(pts), (500, 2))
    idx = idx[idx[:, 0] != idx[:, 1]]
    p_i, p_j = pts[idx[:, 0]], pts[idx[:, 1]]
    tg = pair_targets(p_i, p_j, centre, rot[:, 2], rot[:, 0])
    probs = {k: soft_bins(tg[k], *r, spec.smoothing_bins) for k, r in spec.ranges().items()}
    return rng, p_i, p_j, rot, centre, probs, tg["sign"]


def test_exact_targets_recover_the_pose_within_half_a_degree_and_2mm() -> None:
    spec = BinSpec(radius_m=0.3)
    cfg = VoteConfig()
    for seed in range(6):
        rng, p_i, p_j, rot, centre, probs, sign = _exact_votes(seed, spec)
        weights = np.ones(len(p_i))
        ref_rot = so3_exp(rng.normal(size=3) / np.sqrt(3) * np.deg2rad(10)) @ rot
        ref_centre = centre + rng.normal(0, 0.015, 3)
        c = vote_centre(p_i, p_j, probs["mu"], probs["nu"], weights, spec, ref_centre, cfg)
        d = (p_j - p_i) / np.linalg.norm(p_j - p_i, axis=1, keepdims=True)
        r = vote_orientation(d, probs["alpha"], probs["beta"], sign, weights, ref_rot, cfg)
        assert np.rad2deg(np.linalg.norm(so3_log(r.T @ rot))) < 0.5
        assert np.linalg.norm(c - centre) < 0.002
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-9)


def test_the_vote_stays_inside_its_window() -> None:
    spec = BinSpec(radius_m=0.3)
    cfg = VoteConfig(rotation_window_deg=10.0, centre_window_m=0.03)
    rng, p_i, p_j, rot, centre, probs, sign = _exact_votes(0, spec)
    weights = np.ones(len(p_i))
    far_rot = so3_exp(np.array([0, 0.7, 0.0])) @ rot  # 40 degrees away
    d = (p_j - p_i) / np.linalg.norm(p_j - p_i, axis=1, keepdims=True)
    r = vote_orientation(d, probs["alpha"], probs["beta"], sign, weights, far_rot, cfg)
    up_angle = np.rad2deg(np.arccos(np.clip(r[:, 2] @ far_rot[:, 2], -1, 1)))
    assert up_angle <= 10.0 + 3.0  # the window plus the fine steps (at most 2.5 deg) past its edge
    far_centre = centre + [0.2, 0, 0]
    c = vote_centre(p_i, p_j, probs["mu"], probs["nu"], weights, spec, far_centre, cfg)
    assert np.all(np.abs(c - far_centre) <= 0.03 + 1e-9)


def test_fibonacci_cap_covers_the_cap_only() -> None:
    axis = np.array([0.0, 1.0, 0.0])
    pts = fibonacci_cap(500, np.deg2rad(20), axis)
    np.testing.assert_allclose(np.linalg.norm(pts, axis=1), 1, atol=1e-12)
    angles = np.rad2deg(np.arccos(np.clip(pts @ axis, -1, 1)))
    assert angles.max() <= 20 + 1e-9 and angles.max() > 19


def test_a_pair_of_coincident_points_casts_no_centre_vote() -> None:
    """A cloud with fewer pixels than points repeats some: a pair of one point twice has no
    line, so no circle; it must neither produce NaNs nor move the vote."""
    import warnings

    spec = BinSpec(radius_m=0.3)
    cfg = VoteConfig()
    rng, p_i, p_j, rot, centre, probs, _ = _exact_votes(1, spec)
    ref_centre = centre + rng.normal(0, 0.015, 3)
    weights = np.ones(len(p_i))
    clean = vote_centre(p_i, p_j, probs["mu"], probs["nu"], weights, spec, ref_centre, cfg)
    twice = p_i.copy()
    twice[:20] = p_j[:20]  # 20 pairs of one point with itself, their bins kept
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = vote_centre(twice, p_j, probs["mu"], probs["nu"], weights, spec, ref_centre, cfg)
    drop = vote_centre(
        p_i[20:], p_j[20:], probs["mu"][20:], probs["nu"][20:], weights[20:], spec, ref_centre, cfg
    )
    np.testing.assert_allclose(got, drop, atol=1e-12)
    assert np.linalg.norm(got - centre) < 0.002 and np.linalg.norm(clean - centre) < 0.002


def test_the_distribution_interpolation_matches_numpy_interp_and_keeps_the_distributions() -> None:
    """``_interp`` (done in place on its values) against ``np.interp`` of each row over the bin
    centres, clamped to the first and last bins' values beyond them."""
    from ppf_tracker.voting import _interp

    rng = np.random.default_rng(3)
    prob = rng.dirichlet(np.ones(48), 20)
    values = rng.uniform(-1.0, 1.0, (20, 300))
    values[:, :3] = [-1.0, 1.0, 0.0]  # the ends and the middle
    kept = prob.copy()
    got = _interp(prob, values.copy(), -1.0, 1.0)
    centres = -1.0 + (np.arange(48) + 0.5) * 2.0 / 48
    want = np.stack([np.interp(v, centres, p) for v, p in zip(values, prob, strict=True)])
    # beyond the last centre the position is clipped 1e-9 bins short of it: 1e-9 of a bin step
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(prob, kept)


def test_the_sub_bin_mode_is_exact_for_a_sampled_gaussian() -> None:
    from ppf_tracker.voting import _mode_subbin

    centres = (np.arange(40) + 0.5) / 40  # bins of [0, 1)
    modes = np.array([0.3012, 0.5, 0.7777])
    prob = np.exp(-0.5 * ((centres[None] - modes[:, None]) / 0.05) ** 2)
    prob /= prob.sum(1, keepdims=True)
    got, mass = _mode_subbin(prob, 0.0, 1.0)
    np.testing.assert_allclose(got, modes, atol=1e-9)
    assert np.all((mass > 0.5) & (mass <= 1.0))
