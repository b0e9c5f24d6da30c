"""The rows of a table: the paper's (from reported_tables.csv) and ours (from summary.csv).

A :class:`Row` holds one method's values on one category (table 2: one setting), in the units
of the long form: degrees, metres, percent, milliseconds, counts of videos. Rows come in blocks,
never mixed: the paper's, the honest methods measured here, the privileged ones (by condition,
:mod:`leaderboards.conditions`: canonical, release, then ground-truth part labels).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from leaderboards.conditions import BLOCK_MEASURED as BLOCK_MEASURED
from leaderboards.conditions import BLOCK_PRIVILEGED as BLOCK_PRIVILEGED
from leaderboards.conditions import (
    PRIVILEGED_CONDITIONS,
    block_of,
    block_rank,
    condition_of,
)
from leaderboards.formatting import DAGGER

SOURCE_REPORTED = "reported (paper)"
SOURCE_MEASURED = "measured here"
BLOCK_REPORTED = "reported"


@dataclass(frozen=True)
class Row:
    """One row of a table, before formatting.

    Attributes:
        keys: the key columns (``Category``; table 2 also ``Study``, ``Setting``).
        block: :data:`BLOCK_REPORTED`, or a measured block
            (:func:`leaderboards.conditions.block_of`: :data:`BLOCK_MEASURED`,
            :data:`BLOCK_PRIVILEGED`, or that with the condition, "measured, privileged,
            canonical").
        method: the method's name (the paper's or ours).
        label: the ``Method`` cell (the paper's rows say so; privileged ones get a dagger).
        privileged: the method uses privileged inputs (ground-truth part labels, or the
            canonical or release condition's ground truth).
        values: metric key -> a list per part, or one number per method; counts of videos
            (``n_videos``, ``n_failed_videos``, ``n_ok_videos``) and of scored frames of one
            part over all successful videos (``n_scored_frames``).
        part_names: per part, our part's name ("" for the paper's rows).
        condition: a measured row's condition (``honest``, ``canonical``, ``release``;
            :mod:`leaderboards.conditions`); "" for the paper's rows.
    """

    keys: dict[str, str]
    block: str
    method: str
    label: str
    privileged: bool
    values: dict[str, list[float] | float]
    part_names: list[str]
    condition: str = ""


def first_finite(values: pd.Series) -> float:
    """The first finite value of ``values``, or NaN."""
    finite = values.astype(float).dropna()
    return float(finite.iloc[0]) if len(finite) else np.nan


def is_true(value: object) -> bool:
    """A summary.csv boolean (``True``, ``"True"``, ``"true"``) as a bool."""
    if isinstance(value, str):
        return value.strip().lower() == "true"
    return bool(value)


def reported_row(keys: dict[str, str], rows: pd.DataFrame, part_offset: int = 0) -> Row:
    """The paper's row of one method (and variant) from reported_tables.csv rows.

    Args:
        keys: the key columns.
        rows: its reported_tables.csv rows (one per part).
        part_offset: how many of our parts come before the paper's first (their per-part values
            are missing, "–"): the paper's part ``k`` is shown under our part ``k + part_offset``.
    """
    rows = rows.sort_values("part_index")
    method = str(rows["method"].iloc[0])
    pad = [np.nan] * part_offset
    return Row(
        keys=keys,
        block=BLOCK_REPORTED,
        method=method,
        label=f"{method} — {SOURCE_REPORTED}",
        privileged=False,
        values={
            "rot_err_deg": pad + rows["rot_err_deg"].tolist(),
            "trans_err_m": pad + rows["trans_err_m"].tolist(),
            "iou_3d_pct": pad + rows["iou_3d_pct"].tolist(),
            "time_ms_paper": first_finite(rows["time_s_per_frame"]) * 1000.0,
        },
        part_names=[""] * (part_offset + len(rows)),
    )


def measured_row(keys: dict[str, str], rows: pd.DataFrame) -> Row:
    """One method's row from its summary rows on one category (one row per part).

    Its condition comes from the methods table; a canonical or release row is privileged (a
    dagger) even if its summary rows were not marked so.
    """
    rows = rows.sort_values("part")
    method = str(rows["method"].iloc[0])
    condition = condition_of(method)
    privileged = is_true(rows["privileged"].iloc[0]) or condition in PRIVILEGED_CONDITIONS
    return Row(
        keys=keys,
        block=block_of(privileged, condition),
        method=method,
        label=f"{method}{DAGGER}" if privileged else method,
        privileged=privileged,
        values={
            "rot_err_deg": rows["rot_err_deg"].astype(float).tolist(),
            "trans_err_m": rows["trans_err_m"].astype(float).tolist(),
            "iou_3d_pct": rows["iou_3d_pct"].astype(float).tolist(),
            "acc_5deg5cm_pct": (rows["acc_5deg5cm"].astype(float) * 100.0).tolist(),
            "time_ms_here": first_finite(rows["median_ms"]),
            "lost_any_pct": first_finite(rows["lost_any_share"]) * 100.0,
            "n_failed_videos": first_finite(rows["n_failed"]),
            "n_videos": first_finite(rows["n_videos"]),
            "n_ok_videos": first_finite(rows["n_videos"]) - first_finite(rows["n_failed"]),
            "n_scored_frames": first_finite(rows["n_frames"]),
        },
        part_names=[str(n) if isinstance(n, str) else "" for n in rows["part_name"]],
        condition=condition,
    )


def measured_rows(keys: dict[str, str], summary: pd.DataFrame) -> list[Row]:
    """Every method of ``summary`` (one category), honest ones first, each in summary order."""
    rows = [measured_row(keys, g) for _, g in summary.groupby("method", sort=False) if len(g)]
    return honest_first(rows)


def honest_first(rows: list[Row]) -> list[Row]:
    """``rows`` grouped by block: the honest ones first, then the privileged ones by condition
    (:data:`leaderboards.conditions.BLOCK_ORDER`), each block kept in order."""
    return sorted(rows, key=lambda r: block_rank(r.block))
