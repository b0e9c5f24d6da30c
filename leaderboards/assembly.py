"""Rows and columns into a :class:`LeaderboardTable`: display strings and the tidy long form.

``display`` has one row per method, all strings (per-part values share one cell, "a, b" in part
order, as in the paper; a missing value is "–"); ``cells`` holds the same numbers in tidy long
form (columns :data:`CELL_COLUMNS`), in the units of its ``unit`` column (SI: translation in
metres, while its display column shows centimetres; see :mod:`leaderboards.columns`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from leaderboards.columns import FAILED, SAMPLE, Metric
from leaderboards.formatting import format_failed, format_number, format_parts, format_sample
from leaderboards.rows import (
    BLOCK_REPORTED,
    SOURCE_MEASURED,
    SOURCE_REPORTED,
    Row,
    measured_rows,
    reported_row,
)

CELL_COLUMNS = [
    "table", "dataset", "row", "category", "study", "setting", "block", "source", "method",
    "label", "privileged", "metric", "unit", "part", "part_name", "value",
]  # fmt: skip
"""Columns of :attr:`LeaderboardTable.cells` (and of the written CSV)."""


@dataclass(frozen=True)
class LeaderboardTable:
    """A built table.

    Attributes:
        name: file stem, e.g. "table1".
        title: one line.
        dataset: the dataset of its measured rows, e.g. "pm_videos".
        display: one row per method, all strings: the key columns (``Category``, for table 2
            also ``Study`` and ``Setting``), ``Method``, ``Source``, then one column per metric.
        cells: the same values in tidy long form (columns :data:`CELL_COLUMNS`), numeric; one
            row per shown value (a "–" has none); failed videos as ``n_failed_videos`` and
            ``n_videos``, the sample as ``n_ok_videos`` and ``n_scored_frames``; ``part`` is
            empty for per-method values (times, lost share, counts).
        section_columns: key columns that the Markdown writer turns into sub-headings.
        notes: notes particular to this table, added to the common note
            (:func:`leaderboards.notes.table_note`).
    """

    name: str
    title: str
    dataset: str
    display: pd.DataFrame
    cells: pd.DataFrame
    section_columns: tuple[str, ...]
    notes: tuple[str, ...] = ()

    @property
    def measured_methods(self) -> list[str]:
        """The methods measured here that the table shows, in table order."""
        measured = self.cells[self.cells["source"] == SOURCE_MEASURED]
        return list(dict.fromkeys(measured["method"]))


def ordered_union(*columns: pd.Series) -> list[str]:
    """The distinct values of ``columns``, in order of first appearance."""
    return list(dict.fromkeys(v for col in columns for v in col.tolist()))


_COUNTS: dict[str, tuple[tuple[str, str], ...]] = {
    FAILED.key: (("n_failed_videos", "videos"), ("n_videos", "videos")),
    SAMPLE.key: (("n_ok_videos", "videos"), ("n_scored_frames", "frames")),
}
"""Columns shown as one cell of two counts: their (value key, unit) in the long form."""


def cell_values(row: Row, metric: Metric) -> list[tuple[str, int | None, float, str]]:
    """(metric key, part or None, value, unit) of one row's cells for one metric, in the long
    form's units (not scaled for display)."""
    if metric.key in _COUNTS:
        return [
            (key, None, float(row.values.get(key, np.nan)), unit)
            for key, unit in _COUNTS[metric.key]
        ]
    value = row.values.get(metric.key, np.nan)
    if metric.per_part:
        parts = value if isinstance(value, list) else []
        return [(metric.key, k, float(v), metric.unit) for k, v in enumerate(parts)]
    return [(metric.key, None, float(value), metric.unit)]


def display_cell(row: Row, metric: Metric) -> str:
    """The text of one row's cell in one metric's column (values times ``metric.scale``)."""
    if metric.key in _COUNTS:
        fmt = format_failed if metric.key == FAILED.key else format_sample
        first, second = (float(row.values.get(k, np.nan)) for k, _ in _COUNTS[metric.key])
        return fmt(first, second)
    value = row.values.get(metric.key, np.nan)
    if metric.per_part:
        parts = value if isinstance(value, list) else []
        return format_parts([float(v) * metric.scale for v in parts], metric.decimals)
    return format_number(float(value) * metric.scale, metric.decimals)


def assemble(
    name: str,
    title: str,
    dataset: str,
    rows: list[Row],
    metrics: Sequence[Metric],
    section_columns: tuple[str, ...],
    notes: tuple[str, ...] = (),
) -> LeaderboardTable:
    """The table of ``rows`` (in the order given) with one column per metric."""
    key_columns = list(dict.fromkeys(k for r in rows for k in r.keys)) or ["Category"]
    display_rows, cells = [], []
    for i, row in enumerate(rows):
        source = SOURCE_REPORTED if row.block == BLOCK_REPORTED else SOURCE_MEASURED
        shown = {k: row.keys.get(k, "") for k in key_columns}
        shown.update(Method=row.label, Source=source)
        shown.update({m.header: display_cell(row, m) for m in metrics})
        display_rows.append(shown)
        for metric in metrics:
            for key, part, value, unit in cell_values(row, metric):
                cells.append(
                    {
                        "table": name,
                        "dataset": dataset,
                        "row": i,
                        "category": row.keys.get("Category", ""),
                        "study": row.keys.get("Study", ""),
                        "setting": row.keys.get("Setting", ""),
                        "block": row.block,
                        "source": source,
                        "method": row.method,
                        "label": row.label,
                        "privileged": row.privileged,
                        "metric": key,
                        "unit": unit,
                        "part": part,
                        "part_name": row.part_names[part]
                        if part is not None and part < len(row.part_names)
                        else "",
                        "value": value,
                    }
                )
    columns = key_columns + ["Method", "Source"] + [m.header for m in metrics]
    cell_frame = pd.DataFrame(cells, columns=CELL_COLUMNS)
    cell_frame = cell_frame[np.isfinite(cell_frame["value"].astype(float))].reset_index(drop=True)
    cell_frame["part"] = cell_frame["part"].astype("Int64")
    cell_frame["value"] = cell_frame["value"].astype(float)
    cell_frame["privileged"] = cell_frame["privileged"].astype(bool)
    return LeaderboardTable(
        name=name,
        title=title,
        dataset=dataset,
        display=pd.DataFrame(display_rows, columns=columns),
        cells=cell_frame,
        section_columns=section_columns,
        notes=notes,
    )


def per_category_table(
    name: str,
    title: str,
    dataset: str,
    summary: pd.DataFrame,
    reported: pd.DataFrame,
    metrics: Sequence[Metric],
    notes: tuple[str, ...] = (),
) -> LeaderboardTable:
    """Rows (category, method): the paper's categories first, in its order, then any others."""
    rep = reported[reported["table"] == name]
    meas = summary[summary["dataset"] == dataset]
    rows: list[Row] = []
    for category in ordered_union(rep["category"], meas["category"]):
        keys = {"Category": category}
        rep_cat = rep[rep["category"] == category]
        rows += [reported_row(keys, g) for _, g in rep_cat.groupby("method", sort=False)]
        rows += measured_rows(keys, meas[meas["category"] == category])
    return assemble(name, title, dataset, rows, metrics, ("Category",), notes)
