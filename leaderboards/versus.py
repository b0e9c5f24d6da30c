"""Each honest method against a baseline (``icp``), category by category.

The head-to-head figures a tracker's acceptance is read from: per dataset, method and category
the mean over the category's parts of the per-part mean rotation and translation errors, the
baseline's beside them, and whether the method is below the baseline in each; a count per method
of the categories (and of the category-parts) below the baseline in both. Privileged methods are
left out: they are not ranked with honest ones (docs/PROTOCOL.md, "Privileged inputs"). Given
the per-frame rows, each category's difference from the baseline gets its bootstrap interval
over the category's videos, paired by video (:mod:`leaderboards.uncertainty`), and the counts a
column of the categories below beyond chance in both.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from leaderboards.formatting import format_difference
from leaderboards.uncertainty import mean_intervals

BASELINE = "icp"
"""The baseline every honest method is compared with."""

VERSUS = "versus_icp.md"
"""The file :func:`leaderboards.build.write_leaderboards` writes the comparison to."""

VERSUS_COLUMNS = [
    "dataset", "method", "category", "n_parts", "rot_err_deg", "trans_err_cm",
    "base_rot_err_deg", "base_trans_err_cm", "below_rot", "below_trans", "parts_below_both",
    "lost_any_share", "base_lost_any_share",
]  # fmt: skip


def versus_baseline(summary: pd.DataFrame, baseline: str = BASELINE) -> pd.DataFrame:
    """Every honest method of ``summary`` (docs/RESULTS.md summary.csv rows) against
    ``baseline`` on the same dataset, per category.

    Returns:
        One row per (dataset, method, category) that the baseline also has, in the summary's
        order, columns :data:`VERSUS_COLUMNS`: errors are means over the category's parts
        (rotation in degrees, translation in centimetres); ``below_*`` whether the method's mean
        is strictly lower; ``parts_below_both`` the number of the category's parts whose
        rotation and translation are both strictly lower than the baseline's part.
    """
    rows = []
    for dataset, data in summary.groupby("dataset", sort=False):
        base = data[data["method"] == baseline].set_index(["category", "part"])
        if base.empty:
            continue
        honest = data[(data["method"] != baseline) & ~data["privileged"].astype(bool)]
        for (method, category), g in honest.groupby(["method", "category"], sort=False):
            if category not in base.index.get_level_values("category"):
                continue
            b = base.loc[category].reindex(g["part"])
            rot, trans = g["rot_err_deg"].mean(), 100 * g["trans_err_m"].mean()
            base_rot, base_trans = b["rot_err_deg"].mean(), 100 * b["trans_err_m"].mean()
            both = (g["rot_err_deg"].to_numpy() < b["rot_err_deg"].to_numpy()) & (
                g["trans_err_m"].to_numpy() < b["trans_err_m"].to_numpy()
            )
            rows.append(
                {
                    "dataset": dataset,
                    "method": method,
                    "category": category,
                    "n_parts": len(g),
                    "rot_err_deg": rot,
                    "trans_err_cm": trans,
                    "base_rot_err_deg": base_rot,
                    "base_trans_err_cm": base_trans,
                    "below_rot": bool(rot < base_rot),
                    "below_trans": bool(trans < base_trans),
                    "parts_below_both": int(both.sum()),
                    "lost_any_share": g["lost_any_share"].iloc[0],
                    "base_lost_any_share": b["lost_any_share"].iloc[0],
                }
            )
    return pd.DataFrame(rows, columns=VERSUS_COLUMNS)


def _mark(below: bool) -> str:
    return "below" if below else "**not below**"


def paired_differences(
    table: pd.DataFrame, per_frame: pd.DataFrame, baseline: str = BASELINE
) -> pd.DataFrame:
    """``table`` (:func:`versus_baseline`) with each row's difference from the baseline and its
    paired bootstrap interval over the category's videos: ``rot_diff``, ``rot_diff_low``,
    ``rot_diff_high`` (degrees) and the same for ``trans`` (centimetres); NaN where the
    per-frame rows lack the category."""
    out = table.copy()
    names = [f"{e}_diff{s}" for e in ("rot", "trans") for s in ("", "_low", "_high")]
    for name in names:
        out[name] = np.nan
    for (dataset, category), rows in table.groupby(["dataset", "category"], sort=False):
        frames = per_frame[(per_frame["dataset"] == dataset) & (per_frame["category"] == category)]
        if frames.empty or baseline not in set(frames["method"]):
            continue
        spread = mean_intervals(frames, baseline).set_index("method")
        for i, method in rows["method"].items():
            if method in spread.index:
                r = spread.loc[method]
                for e, col in (("rot", "rot_err_deg"), ("trans", "trans_err_m")):
                    for s in ("", "_low", "_high"):
                        out.loc[i, f"{e}_diff{s}"] = r[f"{col}_diff{s}"]
    return out


def versus_markdown(
    summary: pd.DataFrame, baseline: str = BASELINE, per_frame: pd.DataFrame | None = None
) -> str:
    """:func:`versus_baseline` as Markdown: per dataset a count per method, then the
    categories; with ``per_frame`` (one store per dataset) the paired intervals too."""
    table = versus_baseline(summary, baseline)
    spread = per_frame is not None and len(per_frame) > 0 and not table.empty
    if spread:
        table = paired_differences(table, per_frame, baseline)
    lines = [
        f"# Honest methods against `{baseline}`",
        "",
        f"Per category, the mean over its parts of each part's mean error, beside `{baseline}`'s "
        "of the same run; 'below' is strictly lower. Lost: the share of videos in which a part "
        "is lost (docs/PROTOCOL.md). Privileged methods are not compared (docs/PROTOCOL.md, "
        '"Privileged inputs").',
    ]
    if spread:
        lines += [
            "",
            f"Δ: the method's mean less `{baseline}`'s, with its 95% interval over bootstrap "
            "draws of the category's videos, paired by video (leaderboards/uncertainty.py); "
            "'beyond chance': both intervals lie below 0.",
        ]
    if table.empty:
        lines += ["", f"No dataset holds `{baseline}` and another honest method."]
        return "\n".join(lines) + "\n"
    for dataset, d in table.groupby("dataset", sort=False):
        lines += [
            "",
            f"## {dataset}",
            "",
            "| method | categories below in rotation | in translation | in both "
            + ("| in both, beyond chance " if spread else "")
            + "| category-parts below in both |",
            "|---|---:|---:|---:|" + ("---:|" if spread else "") + "---:|",
        ]
        for method, g in d.groupby("method", sort=False):
            n = len(g)
            chance = ""
            if spread:
                beyond = (g["rot_diff_high"] < 0) & (g["trans_diff_high"] < 0)
                chance = f" {int(beyond.sum())} of {n} |"
            lines.append(
                f"| {method} | {int(g['below_rot'].sum())} of {n} | "
                f"{int(g['below_trans'].sum())} of {n} | "
                f"{int((g['below_rot'] & g['below_trans']).sum())} of {n} |{chance} "
                f"{int(g['parts_below_both'].sum())} of {int(g['n_parts'].sum())} |"
            )
        lines += [
            "",
            f"| method | category | rotation (deg) | {baseline} | translation (cm) | {baseline} "
            + ("| Δ rotation | Δ translation " if spread else "")
            + f"| lost | {baseline} lost |",
            "|---|---|---:|---:|---:|---:|" + ("---:|---:|" if spread else "") + "---:|---:|",
        ]
        for r in d.itertuples():
            diffs = ""
            if spread:
                rot = format_difference(r.rot_diff, r.rot_diff_low, r.rot_diff_high, 2)
                trans = format_difference(r.trans_diff, r.trans_diff_low, r.trans_diff_high, 2)
                diffs = f" {rot} | {trans} |"
            lines.append(
                f"| {r.method} | {r.category} | {r.rot_err_deg:.2f} ({_mark(r.below_rot)}) | "
                f"{r.base_rot_err_deg:.2f} | {r.trans_err_cm:.2f} ({_mark(r.below_trans)}) | "
                f"{r.base_trans_err_cm:.2f} |{diffs} {r.lost_any_share:.2f} | "
                f"{r.base_lost_any_share:.2f} |"
            )
    return "\n".join(lines) + "\n"
