"""Throughput of the per-frame metrics on realistic tracking errors (for ``make bench``).

Not a test: timings depend on the machine. :func:`bench_metrics` draws ``n`` frame-parts whose
predictions are off by a few degrees and a few centimetres (the protocol's initial perturbation:
rotation about a uniformly random axis by ``|N(0, 1)| x 3`` degrees, translation along a random
direction by ``N(0, 1) x 0.02`` m, extents scaled by ``1 + 0.05 N(0, 1)`` clipped to [0.8, 1.2]),
on boxes with sides of 5-50 cm, and times each metric on all of them at once.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.spatial.transform import Rotation

from metrics.box_iou import aabb_iou_legacy, obb_iou_batch
from metrics.pose_errors import rotation_error_deg, translation_error_m


def realistic_frame_parts(n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``n`` (ground truth, prediction) pairs of part poses and extents.

    Args:
        n: number of frame-parts.
        rng: the generator every draw comes from.

    Returns:
        ``{"gt_poses", "pred_poses"}`` (n, 4, 4) float64 and ``{"gt_extents", "pred_extents"}``
        (n, 3) float64 metres.
    """
    gt = np.zeros((n, 4, 4))
    gt[:, 3, 3] = 1.0
    gt[:, :3, :3] = Rotation.random(n, rng=rng).as_matrix()
    gt[:, :3, 3] = rng.uniform([-0.3, -0.3, 0.5], [0.3, 0.3, 1.5], size=(n, 3))
    extents = rng.uniform(0.05, 0.5, size=(n, 3))

    def unit(k: int) -> np.ndarray:
        v = rng.normal(size=(k, 3))
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    angle = np.radians(np.abs(rng.normal(size=n)) * 3.0)
    delta = Rotation.from_rotvec(unit(n) * angle[:, None]).as_matrix()
    pred = gt.copy()
    pred[:, :3, :3] = gt[:, :3, :3] @ delta
    pred[:, :3, 3] += unit(n) * (rng.normal(size=n) * 0.02)[:, None]
    factor = np.clip(1.0 + 0.05 * rng.normal(size=n), 0.8, 1.2)
    return {
        "gt_poses": gt,
        "pred_poses": pred,
        "gt_extents": extents,
        "pred_extents": extents * factor[:, None],
    }


def bench_metrics(n: int = 100_000, seed: int = 0) -> dict:
    """Time the per-frame metrics on ``n`` realistic frame-parts.

    Args:
        n: number of frame-parts.
        seed: seed of the generator the frame-parts are drawn from.

    Returns:
        A JSON-serialisable dict: ``n``; for each of ``rotation_error_deg``,
        ``translation_error_m``, ``obb_iou_batch`` and ``aabb_iou_legacy`` a dict with
        ``seconds`` (wall clock, ``time.perf_counter``) and ``frame_parts_per_second``; and
        ``total_seconds`` of the first three (the protocol's metrics).
    """
    data = realistic_frame_parts(n, np.random.default_rng(seed))
    pred, gt = data["pred_poses"], data["gt_poses"]
    jobs = {
        "rotation_error_deg": lambda: rotation_error_deg(pred[:, :3, :3], gt[:, :3, :3]),
        "translation_error_m": lambda: translation_error_m(pred[:, :3, 3], gt[:, :3, 3]),
        "obb_iou_batch": lambda: obb_iou_batch(pred, data["pred_extents"], gt, data["gt_extents"]),
        "aabb_iou_legacy": lambda: aabb_iou_legacy(
            pred, data["pred_extents"], gt, data["gt_extents"]
        ),
    }
    result: dict = {"n": n, "seed": seed}
    for name, job in jobs.items():
        start = time.perf_counter()
        job()
        seconds = time.perf_counter() - start
        result[name] = {"seconds": seconds, "frame_parts_per_second": n / seconds}
    result["total_seconds"] = sum(
        result[k]["seconds"] for k in ("rotation_error_deg", "translation_error_m", "obb_iou_batch")
    )
    return result


__all__ = ["bench_metrics", "realistic_frame_parts"]
