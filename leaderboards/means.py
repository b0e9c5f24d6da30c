"""Means over category-parts: one line per method and dataset, the figures README "Results"
quotes.

Per dataset and method: the mean over every (category, part) of the per-part mean rotation and
translation errors (each category-part weighs the same, as the paper's tables average), the
mean 5deg5cm accuracy, the share of videos with a part lost (over all videos of the dataset),
failed videos, and the median per-frame time over categories. The paper's PPF-Tracker row of
the dataset's table is averaged the same way over the category-parts it reports. Given the
per-frame rows, each mean has its bootstrap interval over the test videos beside it, and the
paired difference from PPF-Tracker's (:mod:`leaderboards.uncertainty`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from leaderboards.formatting import DAGGER, format_difference, format_interval
from leaderboards.uncertainty import DRAWS, mean_intervals

REFERENCE = "ppf-tracker"
"""The method every other row's difference is taken from."""

PAPER_TABLES = {"pm_videos": "table1", "reart_videos": "table3", "robotarm_videos": "table4"}
"""The paper's table of each dataset (leaderboards/reported_tables.csv)."""

MEAN_COLUMNS = [
    "dataset", "method", "privileged", "rot_err_deg", "trans_err_cm", "acc_5deg5cm_pct",
    "lost_any_share", "n_failed", "n_videos", "median_ms",
]  # fmt: skip


def method_means(summary: pd.DataFrame) -> pd.DataFrame:
    """Means over category-parts of a combined summary (docs/RESULTS.md summary.csv rows).

    Returns:
        One row per (dataset, method) in the summary's order, columns :data:`MEAN_COLUMNS`
        (translation in centimetres, accuracy in percent, the lost share in [0, 1]).
    """
    rows = []
    for (dataset, method), g in summary.groupby(["dataset", "method"], sort=False):
        per_category = g.groupby("category", sort=False)
        videos = per_category["n_videos"].first()
        lost = (per_category["lost_any_share"].first() * videos).sum() / videos.sum()
        rows.append(
            {
                "dataset": dataset,
                "method": method,
                "privileged": bool(g["privileged"].any()),
                "rot_err_deg": g["rot_err_deg"].mean(),
                "trans_err_cm": 100 * g["trans_err_m"].mean(),
                "acc_5deg5cm_pct": 100 * g["acc_5deg5cm"].mean(),
                "lost_any_share": lost,
                "n_failed": int(per_category["n_failed"].first().sum()),
                "n_videos": int(videos.sum()),
                "median_ms": float(np.median(per_category["median_ms"].first())),
            }
        )
    return pd.DataFrame(rows, columns=MEAN_COLUMNS)


def reported_means(reported: pd.DataFrame, method: str = "PPF-Tracker") -> dict[str, dict]:
    """Per dataset: the paper's ``method`` row averaged over the category-parts it reports
    (rotation in degrees, translation in centimetres, NaN where it reports none)."""
    out = {}
    for dataset, table in PAPER_TABLES.items():
        rows = reported[
            (reported["table"] == table)
            & (reported["method"] == method)
            & (reported["variant"] == "")
        ]
        if len(rows):
            out[dataset] = {
                "rot_err_deg": rows["rot_err_deg"].mean(),
                "trans_err_cm": 100 * rows["trans_err_m"].mean(),
            }
    return out


def _cell(value: float, digits: int) -> str:
    return "–" if pd.isna(value) else f"{value:.{digits}f}"


def means_markdown(
    summary: pd.DataFrame, reported: pd.DataFrame, per_frame: pd.DataFrame | None = None
) -> str:
    """The means table of every dataset of ``summary`` as Markdown; with ``per_frame`` (the
    same results' per-frame rows, one store per dataset) every mean gets its bootstrap interval
    and its paired difference from :data:`REFERENCE`."""
    means = method_means(summary)
    paper = reported_means(reported)
    spread = per_frame is not None and len(per_frame) > 0
    lines = [
        "# Means over category-parts",
        "",
        "Each (category, part) weighs the same; lost: the share of videos in which a part is "
        "lost (docs/PROTOCOL.md); time: the median over categories of the median ms per frame. "
        f'{DAGGER} marks a privileged method (docs/PROTOCOL.md, "Privileged inputs"). The '
        "paper's row averages its PPF-Tracker row over the category-parts it reports, on its "
        "own data.",
    ]
    if spread:
        lines += [
            "",
            f"In brackets: the 95% interval of a mean over {DRAWS} bootstrap draws of the test "
            "videos (each category's videos drawn with replacement); Δ: the row's mean less "
            f"{REFERENCE}'s, with its interval over the same draws, paired by video (an "
            "interval that holds 0 is a difference these videos cannot tell from chance; "
            "leaderboards/uncertainty.py).",
        ]
    for dataset, g in means.groupby("dataset", sort=False):
        head = "| method | rotation (deg) | translation (cm) | 5deg5cm (%) | lost | failed "
        rule = "|---|---:|---:|---:|---:|---:|---:|"
        intervals = None
        if spread:
            rows = per_frame[per_frame["dataset"] == dataset]
            if len(rows):
                intervals = mean_intervals(rows, REFERENCE).set_index("method")
                head += "| Δ rotation (deg) | Δ translation (cm) "
                rule += "---:|---:|"
        lines += ["", f"## {dataset}", "", head + "| ms/frame |", rule]
        for r in g.itertuples():
            name = f"{r.method}{DAGGER}" if r.privileged else r.method
            rot, trans, extra = _cell(r.rot_err_deg, 2), _cell(r.trans_err_cm, 2), ""
            if intervals is not None:
                i = intervals.loc[r.method] if r.method in intervals.index else None
                if i is not None:
                    rot = format_interval(r.rot_err_deg, i.rot_err_deg_low, i.rot_err_deg_high, 2)
                    trans = format_interval(
                        r.trans_err_cm, i.trans_err_m_low, i.trans_err_m_high, 2
                    )
                diffs = [
                    "–"
                    if i is None or r.method == REFERENCE
                    else format_difference(
                        i[f"{e}_diff"], i[f"{e}_diff_low"], i[f"{e}_diff_high"], 2
                    )
                    for e in ("rot_err_deg", "trans_err_m")
                ]
                extra = f" {diffs[0]} | {diffs[1]} |"
            lines.append(
                f"| {name} | {rot} | {trans} | {_cell(r.acc_5deg5cm_pct, 1)} | "
                f"{_cell(r.lost_any_share, 2)} | {r.n_failed}/{r.n_videos} |{extra} "
                f"{_cell(r.median_ms, 0)} |"
            )
        if dataset in paper:
            p = paper[dataset]
            dashes = " – | – |" if intervals is not None else ""
            lines.append(
                f"| PPF-Tracker, reported (paper) | {_cell(p['rot_err_deg'], 2)} | "
                f"{_cell(p['trans_err_cm'], 2)} | – | – | – |{dashes} – |"
            )
    return "\n".join(lines) + "\n"
