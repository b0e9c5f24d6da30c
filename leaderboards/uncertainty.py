"""How far a mean over category-parts could move with other test videos: bootstrap intervals.

A dataset's test split holds 10-20 videos per category, so a difference of a few tenths of a
degree between two rows of the means table can be the draw of videos rather than the methods.
This module resamples the videos: each bootstrap draw takes, in every category, as many videos
as it has, uniformly with replacement, and recomputes the mean over category-parts exactly as
:func:`leaderboards.means.method_means` computes it from summary.csv (each category-part's mean
over its frames, then the plain mean over category-parts). The same draws serve every method of
the dataset, so the difference between two methods is resampled in pairs (the same videos for
both): the interval of a difference is much narrower than the two intervals side by side
suggest, because the hard videos are hard for every method.

Percentile intervals (2.5 and 97.5 per cent of the draws), from a fixed seed: the tables are the
same on every run. They describe the spread over videos of this benchmark's generator, not over
everything a method could meet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

DRAWS = 2000
"""Bootstrap draws per dataset."""

SEED = 0
"""The draws' seed (the tables do not change from run to run)."""

ERRORS = {"rot_err_deg": 1.0, "trans_err_m": 100.0}
"""The resampled errors and the factor to the table's unit (degrees; metres to centimetres)."""


@dataclass(frozen=True)
class VideoCells:
    """One dataset's per-frame errors summed per (method, category-part, video).

    Attributes:
        methods: (M,) method names, in the order of the per-frame rows.
        cells: (C,) (category, part) pairs, sorted.
        videos: per category, its video ids (sorted); a cell's videos are its category's.
        sums: per error name, per category, (M, P, V) sums over each video's frames of that
            category's P parts (in ``cells`` order), V its videos.
        frames: per error name, per category, (M, P, V) the number of frames with that error
            (a NaN error counts in neither, as the summary's means skip it).
    """

    methods: tuple[str, ...]
    cells: tuple[tuple[str, int], ...]
    videos: dict[str, tuple[str, ...]]
    sums: dict[str, dict[str, np.ndarray]]
    frames: dict[str, dict[str, np.ndarray]]


def video_cells(per_frame: pd.DataFrame) -> VideoCells:
    """Sum one dataset's per-frame rows (docs/RESULTS.md per_frame.parquet) per method,
    category-part and video."""
    methods = tuple(dict.fromkeys(per_frame["method"]))
    keys = ["method", "category", "part", "video"]
    grouped = per_frame.groupby(keys, sort=False)
    totals = grouped[list(ERRORS)].sum()
    counts = grouped[list(ERRORS)].count()
    cells, videos = [], {}
    sums: dict[str, dict[str, np.ndarray]] = {name: {} for name in ERRORS}
    frames: dict[str, dict[str, np.ndarray]] = {name: {} for name in ERRORS}
    for category, rows in per_frame.groupby("category", sort=True):
        parts = sorted(rows["part"].unique())
        ids = tuple(sorted(rows["video"].unique()))
        cells += [(category, int(p)) for p in parts]
        videos[category] = ids
        full = pd.MultiIndex.from_product([methods, [category], parts, ids], names=keys)
        shape = (len(methods), len(parts), len(ids))
        for name in ERRORS:
            sums[name][category] = (
                totals[name].reindex(full, fill_value=0.0).to_numpy(float).reshape(shape)
            )
            frames[name][category] = (
                counts[name].reindex(full, fill_value=0).to_numpy(float).reshape(shape)
            )
    return VideoCells(methods, tuple(cells), videos, sums, frames)


def _draw_weights(cells: VideoCells, draws: int, seed: int) -> dict[str, np.ndarray]:
    """Per category, (draws + 1, V) how often each video is taken; row 0 takes each once (the
    measured figure), the others are the bootstrap draws."""
    rng = np.random.default_rng(seed)
    out = {}
    for category, ids in cells.videos.items():
        n = len(ids)
        picks = rng.integers(0, n, size=(draws, n))
        counts = np.zeros((draws + 1, n))
        counts[0] = 1.0
        np.add.at(counts, (np.arange(1, draws + 1)[:, None], picks), 1.0)
        out[category] = counts
    return out


def resampled_means(
    cells: VideoCells, draws: int = DRAWS, seed: int = SEED
) -> dict[str, np.ndarray]:
    """Per error name, (draws + 1, M) the mean over category-parts of each draw (row 0: the
    videos as measured), in the table's unit.

    A category-part a method has no frame of in a draw (every drawn video failed) is left out of
    that method's mean in that draw, as a cell without rows is in :func:`method_means`.
    """
    weights = _draw_weights(cells, draws, seed)
    out = {}
    for name, factor in ERRORS.items():
        per_cell = []
        for category, counts in weights.items():
            total = np.einsum("dv,mpv->dmp", counts, cells.sums[name][category])
            n = np.einsum("dv,mpv->dmp", counts, cells.frames[name][category])
            with np.errstate(invalid="ignore", divide="ignore"):
                per_cell.append(total / n)
        stacked = np.concatenate(per_cell, axis=2)  # (draws + 1, M, C)
        out[name] = factor * np.nanmean(stacked, axis=2)
    return out


def interval(values: np.ndarray) -> tuple[float, float]:
    """The 2.5 and 97.5 percentiles of bootstrap draws (NaN draws left out)."""
    low, high = np.nanpercentile(values, [2.5, 97.5])
    return float(low), float(high)


def mean_intervals(
    per_frame: pd.DataFrame, reference: str | None, draws: int = DRAWS, seed: int = SEED
) -> pd.DataFrame:
    """One dataset's bootstrap intervals, per method.

    Args:
        per_frame: the dataset's per-frame rows (one store: the same videos for every method).
        reference: the method the paired differences are taken from (None or absent: none).

    Returns:
        One row per method: ``method``, then per error name (``rot_err_deg``,
        ``trans_err_m``; the latter in centimetres) its measured mean, ``_low`` and ``_high``
        (the interval), and ``_diff``, ``_diff_low``, ``_diff_high``: the method's mean less
        the reference's, measured and its paired interval (NaN without a reference).
    """
    cells = video_cells(per_frame)
    means = resampled_means(cells, draws, seed)
    ref = cells.methods.index(reference) if reference in cells.methods else None
    rows = []
    for m, method in enumerate(cells.methods):
        row: dict[str, object] = {"method": method}
        for name, draws_of in means.items():
            row[name] = float(draws_of[0, m])
            row[f"{name}_low"], row[f"{name}_high"] = interval(draws_of[1:, m])
            if ref is None:
                row[f"{name}_diff"] = row[f"{name}_diff_low"] = row[f"{name}_diff_high"] = np.nan
            else:
                diff = draws_of[:, m] - draws_of[:, ref]
                row[f"{name}_diff"] = float(diff[0])
                row[f"{name}_diff_low"], row[f"{name}_diff_high"] = interval(diff[1:])
        rows.append(row)
    return pd.DataFrame(rows)
