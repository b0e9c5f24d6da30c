"""Leaderboard plots from per_frame.parquet (docs/RESULTS.md), one figure per dataset and kind.

- drift: median rotation and translation error against frame index, across videos and parts,
  with the inter-quartile band; one panel per category, one line per method;
- error distributions: box plots of the per-frame errors, one box per method;
- accuracy curves: the share of frame-parts with rotation < x deg and translation < x cm, for x
  from 0 to 20.

Translation is plotted in centimetres (the tables give metres). Privileged methods (ground-truth
part labels) are drawn dashed and marked with a dagger. PNGs at 100 dpi.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker as mticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

DPI = 100
PANEL_SIZE = (3.4, 2.6)
"""Inches per panel (width, height)."""
MAX_COLUMNS = 5
ERROR_FLOOR = {"rot_err_deg": 1e-3, "trans_cm": 1e-3}
"""Errors are clipped from below to this before a log axis (deg, cm)."""
ERRORS = (
    ("rot_err_deg", "rotation error (°)"),
    ("trans_cm", "translation error (cm)"),
)
THRESHOLDS = np.linspace(0.0, 20.0, 201)
"""Accuracy-curve thresholds: x deg and x cm."""
DAGGER = "†"


def _with_cm(per_frame: pd.DataFrame) -> pd.DataFrame:
    frame = per_frame.copy()
    frame["trans_cm"] = frame["trans_err_m"].astype(float) * 100.0
    return frame


def method_styles(per_frame: pd.DataFrame) -> dict[str, dict]:
    """Colour, line style and legend label of every method, in order of appearance.

    Returns:
        method -> ``{"color", "linestyle", "label", "privileged"}``; privileged methods are
        dashed and labelled with a dagger.
    """
    cmap = plt.get_cmap("tab10")
    privileged = per_frame.groupby("method", sort=False)["privileged"].first()
    styles = {}
    for i, (method, priv) in enumerate(privileged.items()):
        priv = bool(priv)
        styles[method] = {
            "color": cmap(i % 10),
            "linestyle": "--" if priv else "-",
            "label": f"{method}{DAGGER}" if priv else method,
            "privileged": priv,
        }
    return styles


def drift_curves(per_frame: pd.DataFrame) -> pd.DataFrame:
    """Per method, category and frame: quartiles of the errors across videos and parts.

    Returns:
        Columns method, category, frame and, for ``rot_err_deg`` (deg) and ``trans_cm`` (cm),
        ``<error>_q25``, ``<error>_median``, ``<error>_q75``.
    """
    frame = _with_cm(per_frame)
    grouped = frame.groupby(["method", "category", "frame"], sort=False)
    parts = []
    for error, _ in ERRORS:
        q = grouped[error].quantile([0.25, 0.5, 0.75]).unstack()
        q.columns = [f"{error}_q25", f"{error}_median", f"{error}_q75"]
        parts.append(q)
    out = pd.concat(parts, axis=1).reset_index()
    return out.sort_values(["method", "category", "frame"], kind="stable").reset_index(drop=True)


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


def _grid(n_panels: int, n_blocks: int) -> tuple[plt.Figure, np.ndarray, int]:
    """A figure of ``n_blocks`` row blocks, each holding ``n_panels`` panels in wrapped rows."""
    ncols = max(1, min(n_panels, MAX_COLUMNS))
    rows_per_block = math.ceil(max(n_panels, 1) / ncols)
    nrows = rows_per_block * n_blocks
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(PANEL_SIZE[0] * ncols, PANEL_SIZE[1] * nrows + 0.9),
        squeeze=False,
        layout="constrained",
    )
    return fig, axes, rows_per_block


def _panel(axes: np.ndarray, block: int, index: int, rows_per_block: int) -> plt.Axes:
    ncols = axes.shape[1]
    return axes[block * rows_per_block + index // ncols, index % ncols]


def _hide_unused(axes: np.ndarray, n_panels: int, n_blocks: int, rows_per_block: int) -> None:
    ncols = axes.shape[1]
    for block in range(n_blocks):
        for index in range(n_panels, rows_per_block * ncols):
            _panel(axes, block, index, rows_per_block).set_visible(False)


def _legend(fig: plt.Figure, styles: dict[str, dict], kind: str = "line") -> None:
    handles = []
    for s in styles.values():
        if kind == "line":
            handles.append(plt.Line2D([], [], color=s["color"], linestyle=s["linestyle"]))
        else:
            handles.append(plt.Rectangle((0, 0), 1, 1, facecolor=s["color"], alpha=0.6))
    labels = [s["label"] for s in styles.values()]
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 6), frameon=False)


def _plain_log_axis(ax: plt.Axes, which: str) -> None:
    """Log scale on ``which`` ("x" or "y") with plain labels and no minor labels.

    Labelled at 1, 2 and 5 per decade when the axis spans at most two decades, else at the
    powers of ten only. Call after the data are drawn.
    """
    axis = ax.xaxis if which == "x" else ax.yaxis
    lo, hi = ax.get_xlim() if which == "x" else ax.get_ylim()
    span = math.log10(hi / lo) if lo > 0 and hi > lo else 0.0
    subs = (1.0, 2.0, 5.0) if span <= 2.0 else (1.0,)
    axis.set_major_locator(mticker.LogLocator(base=10.0, subs=subs))
    axis.set_major_formatter(mticker.FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(mticker.NullFormatter())


def _categories(per_frame: pd.DataFrame) -> list[str]:
    return list(dict.fromkeys(per_frame["category"]))


def _save(fig: plt.Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _dataset_name(per_frame: pd.DataFrame) -> str:
    return ", ".join(dict.fromkeys(per_frame["dataset"])) if "dataset" in per_frame else ""


def plot_drift(per_frame: pd.DataFrame, path: Path) -> Path:
    """Median error against frame index with the inter-quartile band (log error axis).

    Args:
        per_frame: per_frame.parquet rows of one dataset.
        path: the PNG to write.
    """
    curves = drift_curves(per_frame)
    styles = method_styles(per_frame)
    categories = _categories(per_frame)
    fig, axes, rpb = _grid(len(categories), len(ERRORS))
    for block, (error, ylabel) in enumerate(ERRORS):
        for i, category in enumerate(categories):
            ax = _panel(axes, block, i, rpb)
            for method, style in styles.items():
                c = curves[(curves["method"] == method) & (curves["category"] == category)]
                if not len(c):
                    continue
                floor = ERROR_FLOOR[error]
                lo, mid, hi = (
                    c[f"{error}_{q}"].clip(lower=floor) for q in ("q25", "median", "q75")
                )
                ax.fill_between(c["frame"], lo, hi, color=style["color"], alpha=0.18, lw=0)
                ax.plot(c["frame"], mid, color=style["color"], linestyle=style["linestyle"], lw=1.5)
            ax.set_yscale("log")
            _plain_log_axis(ax, "y")
            ax.set_title(f"{category}: {ylabel.split(' (')[0]}", fontsize=10)
            ax.set_xlabel("frame index")
            ax.set_ylabel(ylabel)
            ax.grid(True, which="major", alpha=0.3)
    _hide_unused(axes, len(categories), len(ERRORS), rpb)
    fig.suptitle(f"Drift on {_dataset_name(per_frame)}: median over videos and parts, band = IQR")
    _legend(fig, styles)
    return _save(fig, path)


def plot_error_distributions(per_frame: pd.DataFrame, path: Path) -> Path:
    """Box plots of per-frame rotation and translation errors, per method and category.

    Boxes span the quartiles, whiskers 1.5 IQR, dots the frames beyond (log error axis).

    Args:
        per_frame: per_frame.parquet rows of one dataset.
        path: the PNG to write.
    """
    frame = _with_cm(per_frame)
    styles = method_styles(per_frame)
    methods = list(styles)
    categories = _categories(per_frame)
    fig, axes, rpb = _grid(len(categories), len(ERRORS))
    for block, (error, xlabel) in enumerate(ERRORS):
        for i, category in enumerate(categories):
            ax = _panel(axes, block, i, rpb)
            cat = frame[frame["category"] == category]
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
            ax.set_yticks(positions, [styles[m]["label"] for m in methods], fontsize=8)
            ax.set_xscale("log")
            _plain_log_axis(ax, "x")
            ax.set_xlabel(xlabel)
            ax.set_title(f"{category}: {xlabel.split(' (')[0]}", fontsize=10)
            ax.grid(True, axis="x", which="major", alpha=0.3)
    _hide_unused(axes, len(categories), len(ERRORS), rpb)
    fig.suptitle(f"Per-frame error distributions on {_dataset_name(per_frame)} (all parts)")
    return _save(fig, path)


def plot_accuracy_curves(per_frame: pd.DataFrame, path: Path) -> Path:
    """Accuracy against threshold: share of frame-parts with rot < x deg and trans < x cm.

    Args:
        per_frame: per_frame.parquet rows of one dataset.
        path: the PNG to write.
    """
    styles = method_styles(per_frame)
    categories = _categories(per_frame)
    fig, axes, rpb = _grid(len(categories), 1)
    for i, category in enumerate(categories):
        ax = _panel(axes, 0, i, rpb)
        cat = per_frame[per_frame["category"] == category]
        for method, style in styles.items():
            rows = cat[cat["method"] == method]
            if not len(rows):
                continue
            share = accuracy_curve(rows["rot_err_deg"].to_numpy(), rows["trans_err_m"].to_numpy())
            ax.plot(THRESHOLDS, share * 100.0, color=style["color"], ls=style["linestyle"], lw=1.5)
        ax.set_xlim(0, THRESHOLDS[-1])
        ax.set_ylim(0, 100)
        ax.set_xlabel("threshold x (° and cm)")
        if i % axes.shape[1] == 0:
            ax.set_ylabel("within x° and x cm (%)")
        ax.set_title(category, fontsize=10)
        ax.grid(True, alpha=0.3)
    _hide_unused(axes, len(categories), 1, rpb)
    fig.suptitle(
        f"Accuracy against threshold on {_dataset_name(per_frame)}: "
        "share of frame-parts with rotation < x° and translation < x cm"
    )
    _legend(fig, styles)
    return _save(fig, path)


PLOTS = {
    "drift": plot_drift,
    "errors": plot_error_distributions,
    "accuracy": plot_accuracy_curves,
}
"""File stem -> plot function."""


def write_plots(per_frame: pd.DataFrame, out: Path) -> list[Path]:
    """Every plot for every dataset of ``per_frame``: ``out/<kind>_<dataset>.png``.

    Args:
        per_frame: per_frame.parquet rows (any datasets; an empty frame writes nothing).
        out: the plot folder.

    Returns:
        The written paths, dataset by dataset.
    """
    if per_frame is None or not len(per_frame):
        return []
    paths = []
    for dataset, rows in per_frame.groupby("dataset", sort=False):
        for kind, plot in PLOTS.items():
            paths.append(plot(rows, Path(out) / f"{kind}_{dataset}.png"))
    return paths
