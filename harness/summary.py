"""summary.csv: method x dataset x category x part aggregates of per_frame rows (RESULTS.md)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from datasets.video_meta import VideoMeta
from metrics import ACCURACY_THRESHOLDS, accuracy, drift_slope_per_100, timing_summary

SUMMARY_COLUMNS = [
    "method", "privileged", "dataset", "category", "part", "part_name", "n_videos", "n_failed",
    "n_frames", "rot_err_deg", "trans_err_m", "iou_3d_pct", "acc_5deg5cm", "acc_10deg10cm",
    "joint_err", "joint_unit", "joint2_err", "joint2_unit", "last_rot_err_deg",
    "last_trans_err_m", "drift_rot_deg_per_100", "drift_trans_m_per_100", "lost_share",
    "lost_any_share", "median_frames_to_loss", "median_ms", "p95_ms",
]  # fmt: skip

_JOINT_UNIT = {"revolute": "deg", "prismatic": "m", "": ""}


def _per_video(rows: pd.DataFrame) -> pd.DataFrame:
    """Per (video, part): last-frame errors, drift slopes, loss."""
    out = []
    for (video, part), g in rows.groupby(["video", "part"], sort=False):
        g = g.sort_values("frame")
        frames = g["frame"].to_numpy()
        lost = g["lost"].to_numpy()
        out.append(
            {
                "video": video,
                "part": part,
                "last_rot": g["rot_err_deg"].iloc[-1],
                "last_trans": g["trans_err_m"].iloc[-1],
                "slope_rot": drift_slope_per_100(g["rot_err_deg"].to_numpy(), frames),
                "slope_trans": drift_slope_per_100(g["trans_err_m"].to_numpy(), frames),
                "lost": bool(lost.any()),
                # scored frames up to and including the first lost one (the frame index at
                # stride 1, fewer at a larger --frame-stride)
                "frames_to_loss": float(np.argmax(lost) + 1) if lost.any() else np.nan,
            }
        )
    return pd.DataFrame(out)


def _joint_cells(rows: pd.DataFrame, which: str) -> dict:
    """``joint{which}_err`` and ``joint{which}_unit`` of one (category, part) cell: the mean
    error and its unit, NaN and ``mixed`` where the category's instances have joints of different
    types at this part (their errors have different units), NaN and empty without a joint.
    Results written before slider+ parts have no ``joint2_type`` column."""
    column = f"joint{which}_type"
    types = set(rows[column].dropna()) - {""} if column in rows else set()
    if len(types) > 1:
        return {f"joint{which}_err": np.nan, f"joint{which}_unit": "mixed"}
    jtype = types.pop() if types else ""
    err = rows[f"joint{which}_err"].mean() if jtype else np.nan
    return {f"joint{which}_err": err, f"joint{which}_unit": _JOINT_UNIT[jtype]}


def summarise(
    per_frame: pd.DataFrame,
    failures: pd.DataFrame,
    video_meta: dict[str, VideoMeta],
    methods: list[str],
    privileged: dict[str, bool],
    dataset: str,
) -> pd.DataFrame:
    """One row per method x dataset x category x part, in method order then table order.

    Args:
        per_frame: the rows of every successful video.
        failures: method, video, reason of every failed video.
        video_meta: video id -> its metadata (category, parts), for failed-only cells.
        methods: method order.
        privileged: method -> whether it declares privileged inputs (also for a method that
            failed on every video, which has no per-frame rows to say so).
        dataset: the store's dataset name.
    """
    rows = []
    categories = sorted({m.category for m in video_meta.values()})
    for method in methods:
        mine = per_frame[per_frame["method"] == method] if len(per_frame) else per_frame
        failed = failures[failures["method"] == method]["video"].tolist() if len(failures) else []
        for category in categories:
            cat_videos = [v for v, m in video_meta.items() if m.category == category]
            n_failed = sum(v in cat_videos for v in failed)
            # instances of a category may differ in part count (1-3 drawers): the longest list
            parts = max((video_meta[v].parts for v in cat_videos), key=len)
            cell = mine[mine["category"] == category] if len(mine) else mine
            per_video = _per_video(cell) if len(cell) else pd.DataFrame()
            lost_any = per_video.groupby("video")["lost"].any().mean() if len(per_video) else np.nan
            step_ms = cell.drop_duplicates(["video", "frame"])["step_ms"] if len(cell) else []
            step_ms = np.asarray(step_ms, float)
            step_ms = step_ms[np.isfinite(step_ms)]  # frames after a failure were not run
            # per_frame keeps ms; the durations were integer ns, so this round trip is exact
            timing = timing_summary(np.rint(step_ms * 1e6).astype(np.int64))
            for k, part_name in enumerate(parts):
                g = cell[cell["part"] == k] if len(cell) else cell
                pv = per_video[per_video["part"] == k] if len(per_video) else per_video
                row = {
                    "method": method,
                    "privileged": privileged[method],
                    "dataset": dataset,
                    "category": category,
                    "part": k,
                    "part_name": part_name,
                    "n_videos": len(cat_videos),
                    "n_failed": n_failed,
                    "n_frames": len(g),
                }
                if len(g):
                    row.update(
                        rot_err_deg=g["rot_err_deg"].mean(),
                        trans_err_m=g["trans_err_m"].mean(),
                        iou_3d_pct=g["iou_3d_pct"].mean(),
                        acc_5deg5cm=accuracy(
                            g["rot_err_deg"], g["trans_err_m"], *ACCURACY_THRESHOLDS["5deg5cm"]
                        ),
                        acc_10deg10cm=accuracy(
                            g["rot_err_deg"], g["trans_err_m"], *ACCURACY_THRESHOLDS["10deg10cm"]
                        ),
                        **_joint_cells(g, ""),
                        **_joint_cells(g, "2"),
                        last_rot_err_deg=pv["last_rot"].mean(),
                        last_trans_err_m=pv["last_trans"].mean(),
                        drift_rot_deg_per_100=pv["slope_rot"].mean(),
                        drift_trans_m_per_100=pv["slope_trans"].mean(),
                        lost_share=pv["lost"].mean(),
                        lost_any_share=lost_any,
                        median_frames_to_loss=pv["frames_to_loss"].median(),
                        median_ms=timing["median_ms"],
                        p95_ms=timing["p95_ms"],
                    )
                rows.append(row)
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)
