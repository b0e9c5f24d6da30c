"""Trajectories: within limits, smooth, sweeping, and the camera where the issue says."""

from __future__ import annotations

import numpy as np

from datasets.trajectory import (
    TrajectoryConfig,
    camera_trajectory,
    joint_trajectory,
    object_placement,
    smooth_knots,
)


def test_smooth_knots_passes_through_the_knots_with_zero_end_velocity():
    path = smooth_knots(np.array([[0.0], [1.0], [0.0]]), 101)
    assert path[0, 0] == 0.0 and path[50, 0] == 1.0 and path[100, 0] == 0.0
    assert abs(path[1, 0] - path[0, 0]) < 1e-4  # eases in


def test_joints_stay_in_limits_sweep_and_reverse():
    limits = np.array([[0.0, 2.0], [-0.5, 0.5], [0.0, 0.3]])
    cfg = TrajectoryConfig()
    for seed in range(20):
        q = joint_trajectory(limits, 100, cfg, np.random.default_rng(seed))
        assert q.shape == (100, 3)
        assert (q >= limits[:, 0] - 1e-12).all() and (q <= limits[:, 1] + 1e-12).all()
        span = limits[:, 1] - limits[:, 0]
        assert ((q.max(0) - q.min(0)) >= cfg.joint_min_sweep * span - 1e-9).all()
        velocity = np.diff(q, axis=0)
        assert (np.sign(velocity[np.abs(velocity) > 1e-6]) != 0).any()
        reversals = (np.diff(np.sign(velocity), axis=0) != 0).sum(0)
        assert (reversals >= 1).all()  # opens and closes
        # smooth: the largest step is a few times the mean step, never a jump
        assert np.abs(np.diff(velocity, axis=0)).max() < 0.01 * span.max()


def test_camera_elevation_distance_and_orbit():
    cfg = TrajectoryConfig()
    for seed in range(20):
        rng = np.random.default_rng(seed)
        place = object_placement(cfg, rng)
        centre = place[:3, 3] + [0, 0, 0.1]
        poses = camera_trajectory(place, centre, 0.2, np.deg2rad(23), 60, cfg, rng)
        offsets = poses[:, :3, 3] - centre
        dist = np.linalg.norm(offsets, axis=1)
        elevation = np.rad2deg(np.arcsin(offsets[:, 2] / dist))
        assert (elevation > 20 - 3).all() and (elevation < 60 + 3).all()
        azimuth = np.unwrap(np.arctan2(offsets[:, 1], offsets[:, 0]))
        assert 15 < np.rad2deg(abs(azimuth[-1] - azimuth[0])) < 65  # 20-60 plus aim jitter
        # the optical axis points at the object (within the aim jitter)
        to_centre = -offsets / dist[:, None]
        cos = np.einsum("ti,ti->t", poses[:, :3, 2], to_centre)
        assert (cos > np.cos(np.deg2rad(5))).all()
