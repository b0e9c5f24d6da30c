"""metrics.accuracy: the share of frames within (rotation, translation) thresholds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from metrics import ACCURACY_THRESHOLDS, accuracy, accuracy_at_thresholds, accuracy_curve


def test_protocol_thresholds():
    assert ACCURACY_THRESHOLDS == {"5deg5cm": (5.0, 0.05), "10deg10cm": (10.0, 0.10)}


def test_both_conditions_and_strict_comparisons():
    rot = np.array([1.0, 4.9, 6.0, 2.0, 5.0, 1.0])
    trans = np.array([0.01, 0.049, 0.01, 0.2, 0.01, 0.05])
    # Only the first two pass 5deg5cm: 6 deg fails, 0.2 m fails, exactly 5 deg / 5 cm fail.
    assert accuracy(rot, trans, 5.0, 0.05) == pytest.approx(2 / 6)
    assert accuracy(rot, trans, 10.0, 0.10) == pytest.approx(5 / 6)
    assert accuracy_at_thresholds(rot, trans) == {
        "5deg5cm": pytest.approx(2 / 6),
        "10deg10cm": pytest.approx(5 / 6),
    }


def test_shapes_nan_and_empty():
    rot = np.zeros((4, 3))
    trans = np.zeros((4, 3))
    trans[0, 0] = np.nan  # a NaN error is a miss
    assert accuracy(rot, trans, 5.0, 0.05) == pytest.approx(11 / 12)
    assert math.isnan(accuracy([], [], 5.0, 0.05))
    with pytest.raises(ValueError):
        accuracy([1.0, 2.0], [0.1], 5.0, 0.05)


def test_curve_matches_pointwise_accuracy_and_is_monotone():
    rng = np.random.default_rng(0)
    rot = np.abs(rng.normal(size=500)) * 5
    trans = np.abs(rng.normal(size=500)) * 0.05
    degrees = np.linspace(0.0, 20.0, 41)
    th = np.stack([degrees, degrees / 100.0], axis=1)  # 1 deg with 1 cm, ...
    curve = accuracy_curve(rot, trans, th)
    assert curve.shape == (41,)
    assert curve[0] == 0.0 and np.all(np.diff(curve) >= 0)
    np.testing.assert_allclose(curve, [accuracy(rot, trans, r, t) for r, t in th])
    rot_only = accuracy_curve(rot, trans, np.stack([degrees, np.full(41, np.inf)], axis=1))
    np.testing.assert_allclose(rot_only, [np.mean(rot < d) for d in degrees])
    with pytest.raises(ValueError):
        accuracy_curve(rot, trans, degrees)
    assert np.all(np.isnan(accuracy_curve([], [], th)))
