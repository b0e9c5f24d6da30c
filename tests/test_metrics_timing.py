"""metrics.timing: per-step speed summaries, and the metrics benchmark's output (not timed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from metrics import timing_summary
from metrics.bench import bench_metrics


def test_timing_summary_in_milliseconds():
    ns = np.arange(1, 101, dtype=np.int64) * 1_000_000  # 1 ms ... 100 ms
    out = timing_summary(ns)
    assert out == {
        "median_ms": pytest.approx(50.5),
        "p95_ms": pytest.approx(95.05),
        "mean_ms": pytest.approx(50.5),
        "n": 100,
    }
    assert timing_summary(np.array([2_500_000], dtype=np.int64))["p95_ms"] == 2.5


def test_timing_summary_empty_and_bad_dtype():
    out = timing_summary(np.array([], dtype=np.int64))
    assert out["n"] == 0 and all(math.isnan(out[k]) for k in ("median_ms", "p95_ms", "mean_ms"))
    with pytest.raises(ValueError):
        timing_summary(np.array([1.5, 2.5]))


def test_bench_metrics_reports_every_metric():
    out = bench_metrics(n=500, seed=1)
    assert out["n"] == 500
    for name in ("rotation_error_deg", "translation_error_m", "obb_iou_batch", "aabb_iou_legacy"):
        assert out[name]["seconds"] > 0 and out[name]["frame_parts_per_second"] > 0
    assert out["total_seconds"] > 0
