"""The columns of the leaderboard tables: what each shows, in which unit, with how many digits.

A :class:`Metric` names a value of a row (``key``, as in the tables' long form) and how its cell
is written. The long form keeps SI units (translation in metres); a column may show its values
scaled (translation in centimetres, as the plots and the recordings show it), and its header
says the unit shown. The tuples ``TABLE<n>_METRICS`` are the column lists of the paper's
Tables 1-4.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Metric:
    """One column of a table.

    Attributes:
        key: the value's name in the long form (``cells.metric``).
        header: the column header, with its unit.
        unit: the unit of ``cells.value`` for this metric.
        per_part: one value per part ("a, b") rather than one per method.
        decimals: digits after the point (of the shown value); ``None`` for two significant
            digits (times).
        scale: shown value = ``scale`` x the long form's value (100: metres shown in cm).
    """

    key: str
    header: str
    unit: str
    per_part: bool
    decimals: int | None
    scale: float = 1.0


ROT = Metric("rot_err_deg", "Rotation error (°)", "deg", True, 1)
ROT_2DP = Metric("rot_err_deg", "Rotation error (°)", "deg", True, 2)
TRANS = Metric("trans_err_m", "Translation error (cm)", "m", True, 1, scale=100.0)
"""Shown in centimetres; ``cells`` keep metres (``unit`` "m")."""
IOU = Metric("iou_3d_pct", "3D IoU (%)", "%", True, 1)
TIME_PAPER = Metric("time_ms_paper", "Time, paper (ms/frame, RTX 4090)", "ms", False, None)
TIME_HERE = Metric("time_ms_here", "Time, here (ms/frame, median, our machine)", "ms", False, None)
ACC = Metric("acc_5deg5cm_pct", "5°5cm accuracy (%)", "%", True, 1)
LOST = Metric("lost_any_pct", "Lost, any part (% of videos)", "%", False, 0)
FAILED = Metric("failed_videos", "Failed videos (n/N)", "videos", False, 0)
"""Shown as "n/N"; in ``cells`` as two rows, ``n_failed_videos`` and ``n_videos``."""
SAMPLE = Metric("sample", "Sample (videos × scored frames/video)", "", False, None)
"""What a measured row's means rest on: its successful videos x the scored frames of each
(frame 0 is not scored), shown as "4 × 99"; in ``cells`` as two rows, ``n_ok_videos`` (videos)
and ``n_scored_frames`` (frames per part, over all those videos)."""

TABLE1_METRICS = (ROT, TRANS, IOU, TIME_PAPER, TIME_HERE, ACC, LOST, FAILED, SAMPLE)
TABLE2_METRICS = (ROT, TRANS, ACC, LOST, FAILED, SAMPLE, TIME_HERE)
TABLE3_METRICS = (ROT, TRANS, ACC, LOST, FAILED, SAMPLE, TIME_HERE)
TABLE4_METRICS = (ROT_2DP, TRANS, ACC, LOST, FAILED, SAMPLE, TIME_HERE)
