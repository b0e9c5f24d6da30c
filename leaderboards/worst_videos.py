"""Which videos to record: the worst videos of a results folder, and the methods worth it.

Pure functions of ``per_frame.parquet`` rows (docs/RESULTS.md) and of the methods table
(``trackers/methods.py:METHODS``); :mod:`leaderboards.recordings` writes the recordings.
"""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from trackers.methods import METHODS, MethodSpec

INSPECT_GROUP = "inspect"
"""The methods-table group whose methods ``ppfbench reproduce`` records."""


def inspected_methods(
    methods: Sequence[MethodSpec] = METHODS, group: str = INSPECT_GROUP
) -> tuple[str, ...]:
    """The methods a user is likely to inspect (the table's ``inspect`` group), in table order:
    PPF-Tracker first.

    Args:
        methods: the methods table's rows.
        group: the group the methods must be in.
    """
    return tuple(spec.name for spec in methods if group in spec.groups)


def select_worst(
    per_frame: pd.DataFrame, k: int, method: str | None = None
) -> list[tuple[str, str]]:
    """The (method, video) pairs of the ``k`` worst videos by mean rotation error.

    The mean is over every scored frame and part of the video. Each video appears once, with
    the method that did worst on it (two methods with one configuration, such as
    ``ppf-tracker`` and ``ppf-tracker/kf-dynamic``, would otherwise fill two places). Ties (and
    NaN means, which come last) are broken by method, then video name, so the answer is
    deterministic.

    Args:
        per_frame: a results folder's ``per_frame.parquet``.
        k: how many pairs; fewer when fewer exist.
        method: only this method's videos (``None``: all methods together).
    """
    if k <= 0 or per_frame.empty:
        return []
    rows = per_frame if method is None else per_frame[per_frame["method"] == method]
    means = rows.groupby(["method", "video"], sort=True)["rot_err_deg"].mean().reset_index()
    means["_nan"] = means["rot_err_deg"].isna()
    means["_neg"] = -means["rot_err_deg"].fillna(0.0)
    means = means.sort_values(["_nan", "_neg", "method", "video"], kind="mergesort")
    means = means.drop_duplicates("video", keep="first")
    return [(str(m), str(v)) for m, v in zip(means["method"], means["video"], strict=True)][:k]


def worst_of_each(per_frame: pd.DataFrame, methods: Sequence[str], k: int) -> list[tuple[str, str]]:
    """The ``k`` worst videos of each of ``methods`` (:func:`select_worst` per method), method
    by method in the order given; a method without scored videos adds none.

    Args:
        per_frame: a results folder's ``per_frame.parquet``.
        methods: the methods, e.g. :func:`inspected_methods`.
        k: videos per method.
    """
    return [pair for method in methods for pair in select_worst(per_frame, k, method)]
