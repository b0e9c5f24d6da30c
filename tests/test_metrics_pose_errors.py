"""metrics.pose_errors: geodesic rotation error (atan2 form, never folded) and translation."""

from __future__ import annotations

import numpy as np
import pytest

from metrics import pose_errors, rotation_error_deg, translation_error_m


def _axis_angle(axis, angle: float) -> np.ndarray:
    """Rotation about a unit axis (Rodrigues, written out for an independent check)."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    return _axis_angle(rng.normal(size=3), rng.uniform(0, np.pi))


def test_identity_is_zero():
    assert rotation_error_deg(np.eye(3), np.eye(3)) == 0.0
    rng = np.random.default_rng(0)
    r = _random_rotation(rng)
    assert rotation_error_deg(r, r) == pytest.approx(0.0, abs=1e-6)


def test_known_angle_about_random_axes():
    rng = np.random.default_rng(1)
    for _ in range(20):
        base = _random_rotation(rng)
        delta = _axis_angle(rng.normal(size=3), np.radians(37.0))
        assert rotation_error_deg(base @ delta, base) == pytest.approx(37.0, rel=1e-12)
        assert rotation_error_deg(delta @ base, base) == pytest.approx(37.0, rel=1e-12)
        assert rotation_error_deg(base, base @ delta) == pytest.approx(37.0, rel=1e-12)


@pytest.mark.parametrize("deg", [90.0, 100.0, 135.0, 179.9, 180.0])
def test_large_angles_are_not_folded(deg):
    rng = np.random.default_rng(2)
    base = _random_rotation(rng)
    pred = base @ _axis_angle(rng.normal(size=3), np.radians(deg))
    assert rotation_error_deg(pred, base) == pytest.approx(deg, abs=1e-9)


def test_exact_half_turn_is_180():
    flip = np.diag([1.0, -1.0, -1.0])  # 180 degrees about x, exactly
    assert rotation_error_deg(flip, np.eye(3)) == 180.0


def test_tiny_angle_is_exact_where_acos_is_not():
    angle = 1e-7  # radians
    r = _axis_angle([1.0, 2.0, 3.0], angle)
    expected = np.degrees(angle)  # 5.7e-6 degrees
    got = rotation_error_deg(np.eye(3), r)
    assert abs(got / expected - 1.0) < 1e-12
    # The acos form loses everything in float32 (the cosine rounds to 1) and about 1 % in float64.
    r32 = r.astype(np.float32)
    cos32 = (np.trace(r32) - np.float32(1.0)) / np.float32(2.0)
    assert np.degrees(np.arccos(cos32)) == 0.0
    cos64 = (np.trace(r) - 1.0) / 2.0
    assert abs(np.degrees(np.arccos(cos64)) / expected - 1.0) > 1e-6
    # float32 inputs are promoted: still far better than acos on them.
    assert abs(rotation_error_deg(np.eye(3, dtype=np.float32), r32) / expected - 1.0) < 0.1


def test_batched_shapes_broadcast():
    rng = np.random.default_rng(3)
    gt = np.stack([[_random_rotation(rng) for _ in range(3)] for _ in range(5)])  # (5, 3, 3, 3)
    angles = rng.uniform(0, np.pi, size=(5, 3))
    axes = rng.normal(size=(5, 3, 3))
    pred = np.array(
        [[gt[t, k] @ _axis_angle(axes[t, k], angles[t, k]) for k in range(3)] for t in range(5)]
    )
    err = rotation_error_deg(pred, gt)
    assert err.shape == (5, 3)
    np.testing.assert_allclose(err, np.degrees(angles), rtol=1e-10, atol=1e-10)
    # One ground truth against many predictions.
    assert rotation_error_deg(pred[:, 0], gt[0, 0]).shape == (5,)


def test_continuous_symmetry_ignores_rotation_about_the_axis():
    rng = np.random.default_rng(4)
    axis = np.array([0.0, 0.0, 1.0])
    base = _random_rotation(rng)
    for phi in np.radians([1.0, 45.0, 123.0, 180.0]):
        pred = base @ _axis_angle(axis, phi)
        assert rotation_error_deg(pred, base, axis, "continuous") == pytest.approx(0.0, abs=1e-9)
        # Without the symmetry the same pose is wrong by phi.
        assert rotation_error_deg(pred, base) == pytest.approx(np.degrees(phi), abs=1e-9)
    # A tilt of the axis itself is not forgiven.
    tilted = base @ _axis_angle([1.0, 0.0, 0.0], np.radians(12.0)) @ _axis_angle(axis, 0.7)
    assert rotation_error_deg(tilted, base, axis, "continuous") == pytest.approx(12.0, rel=1e-9)


def test_discrete_symmetry_takes_the_group_minimum():
    rng = np.random.default_rng(5)
    axis = np.array([0.0, 1.0, 0.0])
    base = _random_rotation(rng)
    quarter = base @ _axis_angle(axis, np.pi / 2)
    assert rotation_error_deg(quarter, base, axis, 4) == pytest.approx(0.0, abs=1e-9)
    assert rotation_error_deg(quarter, base, axis, 2) == pytest.approx(90.0, abs=1e-9)
    off = base @ _axis_angle(axis, np.radians(95.0))
    assert rotation_error_deg(off, base, axis, 4) == pytest.approx(5.0, abs=1e-9)
    assert rotation_error_deg(off, base, axis, 1) == pytest.approx(95.0, abs=1e-9)


def test_symmetry_arguments_are_checked():
    with pytest.raises(ValueError):
        rotation_error_deg(np.eye(3), np.eye(3), symmetry_order=2)
    with pytest.raises(ValueError):
        rotation_error_deg(np.eye(3), np.eye(3), [0.0, 0.0, 2.0], 2)
    with pytest.raises(ValueError):
        rotation_error_deg(np.eye(3), np.eye(3), [0.0, 0.0, 1.0], 0)
    with pytest.raises(ValueError):
        rotation_error_deg(np.eye(3), np.eye(3), [0.0, 0.0, 1.0], "round")
    with pytest.raises(ValueError):
        rotation_error_deg(np.eye(4), np.eye(3))


def test_translation_error_is_euclidean():
    assert translation_error_m([3.0, 4.0, 0.0], [0.0, 0.0, 0.0]) == 5.0
    t = np.zeros((4, 2, 3))
    t[..., 2] = 0.01
    np.testing.assert_allclose(translation_error_m(t, np.zeros(3)), np.full((4, 2), 0.01))
    with pytest.raises(ValueError):
        translation_error_m([1.0, 2.0], [1.0, 2.0])


def test_pose_errors_split_rotation_and_translation():
    rng = np.random.default_rng(6)
    gt = np.tile(np.eye(4), (7, 1, 1))
    gt[:, :3, :3] = [_random_rotation(rng) for _ in range(7)]
    gt[:, :3, 3] = rng.normal(size=(7, 3))
    pred = gt.copy()
    pred[:, :3, :3] = gt[:, :3, :3] @ _axis_angle([0.0, 1.0, 1.0], np.radians(3.0))
    pred[:, :3, 3] += [0.0, 0.02, 0.0]
    rot, trans = pose_errors(pred, gt)
    np.testing.assert_allclose(rot, 3.0, rtol=1e-12)
    np.testing.assert_allclose(trans, 0.02, rtol=1e-12)
    with pytest.raises(ValueError):
        pose_errors(pred[:, :3], gt[:, :3])
