"""Figure layout of the leaderboard plots: panels, figure size, legend, saving.

A figure holds ``n_blocks`` row blocks (e.g. rotation, then translation), each holding one panel
per category (or per part, when a dataset has one category) in wrapped rows of at most
:data:`MAX_COLUMNS`. Its width grows with the number of panels and is never narrower than its
title and its legend need; figures are saved with ``bbox_inches="tight"``, so no title, label or
legend is clipped. Sizes are in inches, at :data:`DPI` dots per inch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker as mticker  # noqa: E402
import numpy as np  # noqa: E402

DPI = 100
PANEL_SIZE = (3.4, 2.6)
"""Inches per panel (width, height)."""
MIN_WIDTH = 6.4
"""Inches: no figure is narrower, however few its panels."""
MAX_COLUMNS = 5
LEGEND_COLUMNS = 4
TITLE_FONTSIZE = 12.0
LEGEND_FONTSIZE = 9.0
CHAR_WIDTH_EM = 0.6
"""A generous mean character width of the default font, in em (1 em = the font size)."""
LEGEND_HANDLE_IN = 0.75
"""Inches a legend entry needs besides its text (the line sample and the gaps)."""


def text_width(text: str, fontsize: float) -> float:
    """An upper estimate of the width of one line of text, inches (font size in points)."""
    return len(text) * CHAR_WIDTH_EM * fontsize / 72.0


def legend_width(labels: Sequence[str], ncol: int, fontsize: float = LEGEND_FONTSIZE) -> float:
    """Inches a legend of ``labels`` in ``ncol`` columns needs (each column as its widest)."""
    if not labels:
        return 0.0
    widths = [text_width(label, fontsize) + LEGEND_HANDLE_IN for label in labels]
    columns = [max(widths[c::ncol]) for c in range(min(ncol, len(widths)))]
    return sum(columns)


def grid_shape(n_panels: int) -> tuple[int, int]:
    """(rows, columns) of one block: at most :data:`MAX_COLUMNS` columns, rows filled evenly
    (8 panels: 2 rows of 4, not 5 and 3)."""
    n = max(n_panels, 1)
    rows = math.ceil(n / MAX_COLUMNS)
    return rows, math.ceil(n / rows)


def figure_size(
    n_panels: int, n_blocks: int, title: str, legend_labels: Sequence[str] = ()
) -> tuple[float, float]:
    """(width, height) in inches of a figure of ``n_blocks`` blocks of ``n_panels`` panels.

    The width is the widest of: the panels side by side, the title, the legend, and
    :data:`MIN_WIDTH`; the height the panel rows plus room for the title and the legend rows.
    """
    rows, cols = grid_shape(n_panels)
    ncol = legend_columns(legend_labels)
    width = max(
        PANEL_SIZE[0] * cols,
        text_width(title, TITLE_FONTSIZE) + 0.5,
        legend_width(legend_labels, ncol) + 0.5,
        MIN_WIDTH,
    )
    legend_rows = math.ceil(len(legend_labels) / ncol) if legend_labels else 0
    height = PANEL_SIZE[1] * rows * n_blocks + 0.6 + 0.25 * legend_rows
    return width, height


def legend_columns(labels: Sequence[str]) -> int:
    """Columns of a figure legend of ``labels`` (at most :data:`LEGEND_COLUMNS`)."""
    return max(1, min(len(labels), LEGEND_COLUMNS))


def make_grid(
    n_panels: int, n_blocks: int, title: str, legend_labels: Sequence[str] = ()
) -> tuple[plt.Figure, np.ndarray, int]:
    """A constrained-layout figure sized by :func:`figure_size`, titled ``title``.

    Returns:
        The figure, its axes (rows x columns), and the rows per block.
    """
    rows, cols = grid_shape(n_panels)
    fig, axes = plt.subplots(
        rows * n_blocks,
        cols,
        figsize=figure_size(n_panels, n_blocks, title, legend_labels),
        squeeze=False,
        layout="constrained",
    )
    fig.suptitle(title, fontsize=TITLE_FONTSIZE)
    return fig, axes, rows


def panel(axes: np.ndarray, block: int, index: int, rows_per_block: int) -> plt.Axes:
    """The axes of panel ``index`` of block ``block``."""
    ncols = axes.shape[1]
    return axes[block * rows_per_block + index // ncols, index % ncols]


def hide_unused(axes: np.ndarray, n_panels: int, n_blocks: int, rows_per_block: int) -> None:
    """Hide the axes past the last panel of each block."""
    ncols = axes.shape[1]
    for block in range(n_blocks):
        for index in range(n_panels, rows_per_block * ncols):
            panel(axes, block, index, rows_per_block).set_visible(False)


def figure_legend(fig: plt.Figure, handles: list, labels: list[str]) -> None:
    """A legend below the panels, outside them, in :func:`legend_columns` columns."""
    fig.legend(
        handles,
        labels,
        loc="outside lower center",
        ncol=legend_columns(labels),
        frameon=False,
        fontsize=LEGEND_FONTSIZE,
    )


def plain_log_axis(ax: plt.Axes, which: str) -> None:
    """Log scale on ``which`` ("x" or "y") with plain labels and no minor ticks.

    Labelled at 1, 2 and 5 per decade when the axis spans at most two decades, else at the
    powers of ten only. Call after the data are drawn. Without minor ticks a figure of ten log
    panels saves in half the time (1.59 against 0.74 s, PM-Videos' drift figure of 12 methods,
    2-core AMD EPYC): the layout engine measures every tick, labelled or not.
    """
    axis = ax.xaxis if which == "x" else ax.yaxis
    lo, hi = ax.get_xlim() if which == "x" else ax.get_ylim()
    span = math.log10(hi / lo) if lo > 0 and hi > lo else 0.0
    subs = (1.0, 2.0, 5.0) if span <= 2.0 else (1.0,)
    axis.set_major_locator(mticker.LogLocator(base=10.0, subs=subs))
    axis.set_major_formatter(mticker.FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_locator(mticker.NullLocator())


def save(fig: plt.Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG at :data:`DPI`, cropped to (and never clipping) its content."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.1)
    plt.close(fig)
    return path
