"""Each honest method against a baseline (``icp``), category by category.

The head-to-head figures a tracker's acceptance is read from: per dataset, method and category
the mean over the category's parts of the per-part mean rotation and translation errors, the
baseline's beside them, and whether the method is below the baseline in each; a count per method
of the categories (and of the category-parts) below the baseline in both. Privileged methods are
left out: they are not ranked with honest ones (docs/PROTOCOL.md, "Privileged inputs").
"""

from __future__ import annotations

import pandas as pd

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


def versus_markdown(summary: pd.DataFrame, baseline: str = BASELINE) -> str:
    """:func:`versus_baseline` as Markdown: per dataset a count per method, then the
    categories."""
    table = versus_baseline(summary, baseline)
    lines = [
        f"# Honest methods against `{baseline}`",
        "",
        f"Per category, the mean over its parts of each part's mean error, beside `{baseline}`'s "
        "of the same run; 'below' is strictly lower. Lost: the share of videos in which a part "
        "is lost (docs/PROTOCOL.md). Privileged methods are not compared (docs/PROTOCOL.md, "
        '"Privileged inputs").',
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
            "| category-parts below in both |",
            "|---|---:|---:|---:|---:|",
        ]
        for method, g in d.groupby("method", sort=False):
            n = len(g)
            lines.append(
                f"| {method} | {int(g['below_rot'].sum())} of {n} | "
                f"{int(g['below_trans'].sum())} of {n} | "
                f"{int((g['below_rot'] & g['below_trans']).sum())} of {n} | "
                f"{int(g['parts_below_both'].sum())} of {int(g['n_parts'].sum())} |"
            )
        lines += [
            "",
            f"| method | category | rotation (deg) | {baseline} | translation (cm) | {baseline} "
            f"| lost | {baseline} lost |",
            "|---|---|---:|---:|---:|---:|---:|---:|",
        ]
        for r in d.itertuples():
            lines.append(
                f"| {r.method} | {r.category} | {r.rot_err_deg:.2f} ({_mark(r.below_rot)}) | "
                f"{r.base_rot_err_deg:.2f} | {r.trans_err_cm:.2f} ({_mark(r.below_trans)}) | "
                f"{r.base_trans_err_cm:.2f} | {r.lost_any_share:.2f} | "
                f"{r.base_lost_any_share:.2f} |"
            )
    return "\n".join(lines) + "\n"
