"""metrics.drift: last-frame error, drift slope and lost tracks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from metrics import (
    LOST_ROTATION_DEG,
    LOST_TRANSLATION_M,
    drift_slope_per_100,
    last_frame_error,
    lost_frame,
)


def test_last_frame_error():
    assert last_frame_error([0.1, 0.5, 0.3]) == 0.3
    with pytest.raises(ValueError):
        last_frame_error([])


def test_linear_error_curve_gives_its_slope():
    frames = np.arange(1, 100, 2)  # any scored frames, not necessarily contiguous
    errors = 0.37 * frames + 2.5  # 0.37 per frame
    assert drift_slope_per_100(errors, frames) == pytest.approx(37.0, rel=1e-12)
    assert drift_slope_per_100(-0.01 * frames, frames) == pytest.approx(-1.0, rel=1e-12)
    assert drift_slope_per_100(np.full(10, 3.0), np.arange(1, 11)) == pytest.approx(0.0, abs=1e-12)


def test_slope_is_least_squares():
    rng = np.random.default_rng(0)
    frames = np.arange(1, 60)
    errors = rng.normal(size=frames.size) + 0.05 * frames
    expected = 100.0 * np.polyfit(frames, errors, 1)[0]
    assert drift_slope_per_100(errors, frames) == pytest.approx(expected, rel=1e-10)


def test_slope_needs_two_frames():
    assert math.isnan(drift_slope_per_100([1.0], [1]))
    assert math.isnan(drift_slope_per_100([1.0, 2.0], [3, 3]))
    with pytest.raises(ValueError):
        drift_slope_per_100([1.0, 2.0], [1])


def test_lost_frame_limits_and_indices():
    assert (LOST_ROTATION_DEG, LOST_TRANSLATION_M) == (30.0, 0.2)
    rot = np.array([1.0, 2.0, 30.0, 31.0, 5.0])  # exactly 30 is not lost (exceeds is strict)
    trans = np.array([0.01, 0.02, 0.2, 0.01, 0.5])
    assert lost_frame(rot, trans) == 3  # position in the given arrays
    assert lost_frame(rot, trans, frames=[1, 2, 3, 4, 5]) == 4  # frame index
    assert lost_frame(rot, trans, frames=[10, 20, 30, 40, 50]) == 40
    trans_first = np.array([0.01, 0.21, 0.0, 0.0, 0.0])
    assert lost_frame(np.zeros(5), trans_first, frames=np.arange(1, 6)) == 2
    assert lost_frame(rot[:3], trans[:3]) is None
    assert lost_frame(rot, trans, rot_limit=1.5, trans_limit=1.0) == 1
    assert lost_frame([], []) is None
    with pytest.raises(ValueError):
        lost_frame(rot, trans, frames=[1, 2])
