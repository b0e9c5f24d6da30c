"""Leaderboard plots from per_frame.parquet (docs/RESULTS.md), one figure per dataset and kind.

- drift: median rotation and translation error against frame index, across videos and parts,
  with the inter-quartile band; one line per method;
- error distributions: box plots of the per-frame errors, one box per method;
- accuracy curves: the share of frame-parts with rotation < x deg and translation < x cm, for x
  from 0 to 20.

One panel per category; a dataset of one category (RobotArm-Videos) gets one panel per part.
Translation is in centimetres, as in the tables. How methods are drawn (and methods with
identical errors drawn once, named together) is :mod:`leaderboards.plot_styles`; figure size
and saving (never clipped) is :mod:`leaderboards.plot_layout`. PNGs at 100 dpi.
"""

from __future__ import annotations

from concurrent.futures import Executor
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from infra.jobs import run_jobs
from leaderboards.plot_layout import (
    figure_legend,
    hide_unused,
    make_grid,
    panel,
    plain_log_axis,
    save,
)
from leaderboards.plot_styles import line_handle, markevery, method_styles

ERROR_FLOOR = {"rot_err_deg": 1e-3, "trans_cm": 1e-3}
"""Errors are clipped from below to this before a log axis (deg, cm)."""
ERRORS = (
    ("rot_err_deg", "rotation error (°)"),
    ("trans_cm", "translation error (cm)"),
)
THRESHOLDS = np.linspace(0.0, 20.0, 201)
"""Accuracy-curve thresholds: x deg and x cm."""
PANEL = "panel"
"""The column :func:`with_panels` adds: the panel a row is drawn in."""


def _with_cm(per_frame: pd.DataFrame) -> pd.DataFrame:
    frame = per_frame.copy()
    frame["trans_cm"] = frame["trans_err_m"].astype(float) * 100.0
    return frame


def with_panels(per_frame: pd.DataFrame) -> tuple[pd.DataFrame, list[str], str]:
    """``per_frame`` with a :data:`PANEL` column, the panels in order, and what they are.

    Returns:
        (rows, panels, what): one panel per category ("category"); for a dataset of one
        category and several parts, one per part, named by ``part_name`` ("part").
    """
    frame = per_frame.copy()
    categories = list(dict.fromkeys(frame["category"]))
    by_part = len(categories) == 1 and frame["part"].nunique() > 1
    if by_part:
        order = frame.drop_duplicates("part").sort_values("part")
        names = order["part_name"].astype(str).tolist()
        frame[PANEL] = frame["part_name"].astype(str)
        return frame, list(dict.fromkeys(names)), "part"
    frame[PANEL] = frame["category"]
    return frame, categories, "category"


def drift_curves(per_frame: pd.DataFrame, by: str = "category") -> pd.DataFrame:
    """Per method, ``by`` (category or panel) and frame: quartiles of the errors across videos
    (and parts).

    Returns:
        Columns method, ``by``, frame and, for ``rot_err_deg`` (deg) and ``trans_cm`` (cm),
        ``<error>_q25``, ``<error>_median``, ``<error>_q75``.
    """
    frame = _with_cm(per_frame)
    grouped = frame.groupby(["method", by, "frame"], sort=False)
    parts = []
    for error, _ in ERRORS:
        q = grouped[error].quantile([0.25, 0.5, 0.75]).unstack()
        q.columns = [f"{error}_q25", f"{error}_median", f"{error}_q75"]
        parts.append(q)
    out = pd.concat(parts, axis=1).reset_index()
    return out.sort_values(["method", by, "frame"], kind="stable").reset_index(drop=True)


def accuracy_curve(
    rot_err_deg: np.ndarray, trans_err_m: np.ndarray, thresholds: np.ndarray = THRESHOLDS
) -> np.ndarray:
    """The share of frame-parts with rotation < x deg and translation < x cm, for each x.

    Args:
        rot_err_deg: per frame-part rotation errors, degrees.
        trans_err_m: the matching translation errors, metres.
        thresholds: x values (deg and cm at once).

    Returns:
        Shares in [0, 1], one per threshold (NaN when there are no frames).
    """
    worst = np.maximum(np.asarray(rot_err_deg, float), np.asarray(trans_err_m, float) * 100.0)
    worst = np.sort(worst[np.isfinite(worst)])
    if worst.size == 0:
        return np.full(len(thresholds), np.nan)
    return np.searchsorted(worst, thresholds, side="left") / worst.size


def _dataset_name(per_frame: pd.DataFrame) -> str:
    return ", ".join(dict.fromkeys(per_frame["dataset"])) if "dataset" in per_frame else ""


def _title_of(kind: str, per_frame: pd.DataFrame, what: str, detail: str) -> str:
    """A figure title: "<kind> on <dataset>[ (<category>, one panel per part)]: <detail>"."""
    where = _dataset_name(per_frame)
    if what == "part":
        where += f" ({per_frame['category'].iloc[0]}, one panel per part)"
    return f"{kind} on {where}: {detail}"


def _line_legend(fig: plt.Figure, styles: dict[str, dict]) -> None:
    figure_legend(
        fig, [line_handle(s) for s in styles.values()], [s["label"] for s in styles.values()]
    )


def drift_figure(per_frame: pd.DataFrame) -> plt.Figure:
    """Median error against frame index with the inter-quartile band (log error axis).

    Args:
        per_frame: per_frame.parquet rows of one dataset.
    """
    frame, panels, what = with_panels(per_frame)
    curves = drift_curves(frame, by=PANEL)
    styles = method_styles(per_frame)
    pooled = "videos" if what == "part" else "videos and parts"
    title = _title_of("Drift", per_frame, what, f"median over {pooled}, band = IQR")
    labels = [s["label"] for s in styles.values()]
    fig, axes, rpb = make_grid(len(panels), len(ERRORS), title, labels)
    for block, (error, ylabel) in enumerate(ERRORS):
        for i, name in enumerate(panels):
            ax = panel(axes, block, i, rpb)
            for j, (method, style) in enumerate(styles.items()):
                c = curves[(curves["method"] == method) & (curves[PANEL] == name)]
                if not len(c):
                    continue
                floor = ERROR_FLOOR[error]
                lo, mid, hi = (
                    c[f"{error}_{q}"].clip(lower=floor) for q in ("q25", "median", "q75")
                )
                ax.fill_between(c["frame"], lo, hi, color=style["color"], alpha=0.18, lw=0)
                ax.plot(
                    c["frame"],
                    mid,
                    color=style["color"],
                    linestyle=style["linestyle"],
                    marker=style["marker"],
                    markevery=markevery(len(c), j),
                    ms=4,
                    lw=1.5,
                )
            ax.set_yscale("log")
            plain_log_axis(ax, "y")
            ax.set_title(f"{name}: {ylabel.split(' (')[0]}", fontsize=10)
            ax.set_xlabel("frame index")
            ax.set_ylabel(ylabel)
            ax.grid(True, which="major", alpha=0.3)
    hide_unused(axes, len(panels), len(ERRORS), rpb)
    _line_legend(fig, styles)
    return fig


def error_distributions_figure(per_frame: pd.DataFrame) -> plt.Figure:
    """Box plots of per-frame rotation and translation errors, per method and panel.

    Boxes span the quartiles, whiskers 1.5 IQR, dots the frames beyond (log error axis).

    Args:
        per_frame: per_frame.parquet rows of one dataset.
    """
    frame, panels, what = with_panels(_with_cm(per_frame))
    styles = method_styles(per_frame)
    methods = list(styles)
    pooled = "all videos" if what == "part" else "all videos and parts"
    title = _title_of("Per-frame error distributions", per_frame, what, pooled)
    fig, axes, rpb = make_grid(len(panels), len(ERRORS), title)
    for block, (error, xlabel) in enumerate(ERRORS):
        for i, name in enumerate(panels):
            ax = panel(axes, block, i, rpb)
            cat = frame[frame[PANEL] == name]
            floor = ERROR_FLOOR[error]
            data = [
                cat.loc[cat["method"] == m, error].dropna().clip(lower=floor).to_numpy()
                for m in methods
            ]
            positions = np.arange(len(methods))[::-1]
            kept = [(d, p, m) for d, p, m in zip(data, positions, methods, strict=True) if d.size]
            if kept:
                boxes = ax.boxplot(
                    [d for d, _, _ in kept],
                    positions=[p for _, p, _ in kept],
                    orientation="horizontal",
                    widths=0.6,
                    patch_artist=True,
                    flierprops={"markersize": 2, "alpha": 0.4},
                    medianprops={"color": "black"},
                )
                for patch, (_, _, m) in zip(boxes["boxes"], kept, strict=True):
                    patch.set_facecolor(styles[m]["color"])
                    patch.set_alpha(0.6)
            ax.set_yticks(positions, [styles[m]["tick_label"] for m in methods], fontsize=8)
            ax.set_xscale("log")
            plain_log_axis(ax, "x")
            ax.set_xlabel(xlabel)
            ax.set_title(f"{name}: {xlabel.split(' (')[0]}", fontsize=10)
            ax.grid(True, axis="x", which="major", alpha=0.3)
    hide_unused(axes, len(panels), len(ERRORS), rpb)
    return fig


def accuracy_figure(per_frame: pd.DataFrame) -> plt.Figure:
    """Accuracy against threshold: share of frame-parts with rot < x deg and trans < x cm.

    Args:
        per_frame: per_frame.parquet rows of one dataset.
    """
    frame, panels, what = with_panels(per_frame)
    styles = method_styles(per_frame)
    title = _title_of(
        "Accuracy against threshold",
        per_frame,
        what,
        "share of frame-parts with rotation < x° and translation < x cm",
    )
    labels = [s["label"] for s in styles.values()]
    fig, axes, rpb = make_grid(len(panels), 1, title, labels)
    for i, name in enumerate(panels):
        ax = panel(axes, 0, i, rpb)
        cat = frame[frame[PANEL] == name]
        for j, (method, style) in enumerate(styles.items()):
            rows = cat[cat["method"] == method]
            if not len(rows):
                continue
            share = accuracy_curve(rows["rot_err_deg"].to_numpy(), rows["trans_err_m"].to_numpy())
            ax.plot(
                THRESHOLDS,
                share * 100.0,
                color=style["color"],
                ls=style["linestyle"],
                marker=style["marker"],
                markevery=markevery(len(THRESHOLDS), j),
                ms=4,
                lw=1.5,
            )
        ax.set_xlim(0, THRESHOLDS[-1])
        ax.set_ylim(0, 100)
        ax.set_xlabel("threshold x (° and cm)")
        if i % axes.shape[1] == 0:
            ax.set_ylabel("within x° and x cm (%)")
        ax.set_title(name, fontsize=10)
        ax.grid(True, alpha=0.3)
    hide_unused(axes, len(panels), 1, rpb)
    _line_legend(fig, styles)
    return fig


def plot_drift(per_frame: pd.DataFrame, path: Path) -> Path:
    """Write :func:`drift_figure` as a PNG; return its path."""
    return save(drift_figure(per_frame), path)


def plot_error_distributions(per_frame: pd.DataFrame, path: Path) -> Path:
    """Write :func:`error_distributions_figure` as a PNG; return its path."""
    return save(error_distributions_figure(per_frame), path)


def plot_accuracy_curves(per_frame: pd.DataFrame, path: Path) -> Path:
    """Write :func:`accuracy_figure` as a PNG; return its path."""
    return save(accuracy_figure(per_frame), path)


PLOTS = {
    "drift": plot_drift,
    "errors": plot_error_distributions,
    "accuracy": plot_accuracy_curves,
}
"""File stem -> plot function."""


def _write_plot(job: tuple[str, pd.DataFrame, Path]) -> Path:
    """One plot of :data:`PLOTS`: (kind, its dataset's rows, the PNG's path) -> the path."""
    kind, rows, path = job
    return PLOTS[kind](rows, path)


def write_plots(per_frame: pd.DataFrame, out: Path, executor: Executor | None = None) -> list[Path]:
    """Every plot for every dataset of ``per_frame``: ``out/<kind>_<dataset>.png``.

    Args:
        per_frame: per_frame.parquet rows (any datasets; an empty frame writes nothing).
        out: the plot folder.
        executor: draws the plots (one job each; ``None``: here, one after another).

    Returns:
        The written paths, dataset by dataset.
    """
    if per_frame is None or not len(per_frame):
        return []
    jobs = [
        (kind, rows, Path(out) / f"{kind}_{dataset}.png")
        for dataset, rows in per_frame.groupby("dataset", sort=False)
        for kind in PLOTS
    ]
    run_jobs(_write_plot, jobs, executor)
    return [path for _, _, path in jobs]
