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


def test_robot_motion_respects_joint_and_velocity_limits():
    from datasets.trajectory import RobotMotionConfig, robot_trajectory

    limits = np.array([[-2.9, 2.9], [-1.76, 1.76], [-3.07, -0.07]])
    velocity = np.array([2.175, 2.175, np.nan])
    cfg = RobotMotionConfig()
    for seed in range(10):
        q = robot_trajectory(limits, velocity, 200, 15.0, cfg, np.random.default_rng(seed))
        assert q.shape == (200, 3)
        assert (q >= limits[:, 0]).all() and (q <= limits[:, 1]).all()
        speed = np.abs(np.diff(q, axis=0)) * 15.0
        vmax = np.where(np.isfinite(velocity), velocity, cfg.default_velocity)
        assert (speed <= cfg.velocity_share * vmax + 1e-9).all()
        assert (np.ptp(q, axis=0) > 0.2 * (limits[:, 1] - limits[:, 0])).any()  # it works


def test_tripod_camera_stays_put_up_to_its_wobble():
    from datasets.trajectory import tripod_camera_trajectory

    target = np.array([0.3, 0.0, 0.5])
    poses = tripod_camera_trajectory(
        target, (1.2, 2.0), (20, 40), (-60, 60), 0.002, 50, np.random.default_rng(0)
    )
    dist = np.linalg.norm(poses[:, :3, 3] - target, axis=1)
    assert (dist > 1.19).all() and (dist < 2.01).all()
    assert np.ptp(poses[:, :3, 3], axis=0).max() <= 0.004 + 1e-9
