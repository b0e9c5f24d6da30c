"""Leaderboard tables in the layout of the paper's Tables 1-4 (docs/PROTOCOL.md, "Reference rows").

Every table is built by a pure function from ``summary`` (the summary.csv of one or more results
folders, concatenated; docs/RESULTS.md) and ``reported``
(:func:`leaderboards.reported.load_reported`).
Within each category (table 2: each study) the rows come in three blocks, never mixed: the
paper's rows (source "reported (paper)"), then the honest methods measured here, then the
privileged measured methods (marked with a dagger). Per-part values share one cell, joined as
"a, b" in part order, as in the paper; a missing value is shown as "–".

A table is a :class:`LeaderboardTable`: ``display`` (strings, one row per method) and ``cells``
(the same numbers in tidy long form, numeric). :func:`table_note` says what the numbers are and
where they came from; :func:`write_table` writes Markdown, CSV and HTML.
"""

from __future__ import annotations

import html
import re
import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from harness.results_io import write_csv
from leaderboards.reported import PAPER_GPU, PART_ORDER_ASSUMPTION
from trackers.methods import methods_for_setting

DASH = "–"
DAGGER = "†"
SOURCE_REPORTED = "reported (paper)"
SOURCE_MEASURED = "measured here"
BLOCK_REPORTED = "reported"
BLOCK_MEASURED = "measured"
BLOCK_PRIVILEGED = "measured, privileged"

CELL_COLUMNS = [
    "table", "dataset", "row", "category", "study", "setting", "block", "source", "method",
    "label", "privileged", "metric", "unit", "part", "part_name", "value",
]  # fmt: skip
"""Columns of :attr:`LeaderboardTable.cells` (and of the written CSV)."""


@dataclass(frozen=True)
class Metric:
    """One column of a table.

    Attributes:
        key: the value's name in the long form (``cells.metric``).
        header: the column header, with its unit.
        unit: the unit of ``cells.value`` for this metric.
        per_part: one value per part ("a, b") rather than one per method.
        decimals: digits after the point; ``None`` for two significant digits (times).
    """

    key: str
    header: str
    unit: str
    per_part: bool
    decimals: int | None


ROT = Metric("rot_err_deg", "Rotation error (°)", "deg", True, 1)
ROT_2DP = Metric("rot_err_deg", "Rotation error (°)", "deg", True, 2)
TRANS = Metric("trans_err_m", "Translation error (m)", "m", True, 3)
IOU = Metric("iou_3d_pct", "3D IoU (%)", "%", True, 1)
TIME_PAPER = Metric("time_ms_paper", "Time, paper (ms/frame, RTX 4090)", "ms", False, None)
TIME_HERE = Metric("time_ms_here", "Time, here (ms/frame, median, our machine)", "ms", False, None)
ACC = Metric("acc_5deg5cm_pct", "5°5cm accuracy (%)", "%", True, 1)
LOST = Metric("lost_any_pct", "Lost, any part (% of videos)", "%", False, 0)
FAILED = Metric("failed_videos", "Failed videos (n/N)", "videos", False, 0)
"""Shown as "n/N"; in ``cells`` as two rows, ``n_failed_videos`` and ``n_videos``."""

TABLE1_METRICS = (ROT, TRANS, IOU, TIME_PAPER, TIME_HERE, ACC, LOST, FAILED)
TABLE2_METRICS = (ROT, TRANS, ACC, LOST, FAILED, TIME_HERE)
TABLE3_METRICS = (ROT, TRANS, ACC, LOST, FAILED, TIME_HERE)
TABLE4_METRICS = (ROT_2DP, TRANS, ACC, LOST, FAILED, TIME_HERE)


@dataclass(frozen=True)
class Ablation:
    """One setting of the paper's Table 2 and the methods here that measure it.

    Attributes:
        study: "Kinematic constraints" or "Keyframe selection".
        setting: the paper's row, e.g. "off", "dynamic".
        variant: its ``variant`` in reported_tables.csv.
    """

    study: str
    setting: str
    variant: str

    @property
    def methods(self) -> tuple[str, ...]:
        """Our method names that measure it (the methods table's ``table2``); the first present
        in a results folder is used."""
        return methods_for_setting(self.study, self.setting)


ABLATIONS: tuple[Ablation, ...] = (
    Ablation("Kinematic constraints", "off", "kinematics_off"),
    Ablation("Kinematic constraints", "on", "kinematics_on"),
    Ablation("Keyframe selection", "none", "keyframe_none"),
    Ablation("Keyframe selection", "fixed", "keyframe_fixed"),
    Ablation("Keyframe selection", "dynamic", "keyframe_dynamic"),
)
"""Table 2's settings; ``ppf-tracker`` is the full method (kinematics on, dynamic keyframes)."""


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
            ``n_videos``; ``part`` is empty for per-method values (times, lost share).
        section_columns: key columns that the Markdown writer turns into sub-headings.
        notes: notes particular to this table, added to :func:`table_note`.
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


@dataclass(frozen=True)
class _Row:
    keys: dict[str, str]
    block: str
    method: str
    label: str
    privileged: bool
    values: dict[str, list[float] | float]
    part_names: list[str]


# ---------------------------------------------------------------- formatting


def format_number(value: float, decimals: int | None) -> str:
    """One number as text; NaN -> "–"; ``decimals=None``: two significant digits (>= 100: none).

    Args:
        value: the number, in the metric's unit.
        decimals: digits after the point, or ``None`` for times (e.g. 0.00064, 3.1, 50, 1670).
    """
    if value is None or not np.isfinite(value):
        return DASH
    if decimals is not None:
        return f"{value:.{decimals}f}"
    if abs(value) >= 100:
        return f"{value:.0f}"
    return np.format_float_positional(value, precision=2, unique=False, fractional=False, trim="-")


def format_parts(values: Sequence[float], decimals: int | None) -> str:
    """Per-part values as one cell, "a, b" in part order; "–" when every value is missing."""
    if len(values) == 0 or all(not np.isfinite(v) for v in values):
        return DASH
    return ", ".join(format_number(float(v), decimals) for v in values)


def format_failed(n_failed: float, n_videos: float) -> str:
    """Failed videos as "n/N"; "–" when unknown."""
    if not (np.isfinite(n_failed) and np.isfinite(n_videos)):
        return DASH
    return f"{int(n_failed)}/{int(n_videos)}"


# ---------------------------------------------------------------- rows


def _first_finite(values: pd.Series) -> float:
    finite = values.astype(float).dropna()
    return float(finite.iloc[0]) if len(finite) else np.nan


def _is_true(value: object) -> bool:
    if isinstance(value, str):
        return value.strip().lower() == "true"
    return bool(value)


def _ordered_union(*columns: pd.Series) -> list[str]:
    return list(dict.fromkeys(v for col in columns for v in col.tolist()))


def _reported_row(keys: dict[str, str], rows: pd.DataFrame) -> _Row:
    """The paper's row of one method (and variant) from reported_tables.csv rows."""
    rows = rows.sort_values("part_index")
    method = str(rows["method"].iloc[0])
    return _Row(
        keys=keys,
        block=BLOCK_REPORTED,
        method=method,
        label=f"{method} — {SOURCE_REPORTED}",
        privileged=False,
        values={
            "rot_err_deg": rows["rot_err_deg"].tolist(),
            "trans_err_m": rows["trans_err_m"].tolist(),
            "iou_3d_pct": rows["iou_3d_pct"].tolist(),
            "time_ms_paper": _first_finite(rows["time_s_per_frame"]) * 1000.0,
        },
        part_names=[""] * len(rows),
    )


def _measured_row(keys: dict[str, str], rows: pd.DataFrame) -> _Row:
    """One method's row from its summary rows on one category (one row per part)."""
    rows = rows.sort_values("part")
    method = str(rows["method"].iloc[0])
    privileged = _is_true(rows["privileged"].iloc[0])
    return _Row(
        keys=keys,
        block=BLOCK_PRIVILEGED if privileged else BLOCK_MEASURED,
        method=method,
        label=f"{method}{DAGGER}" if privileged else method,
        privileged=privileged,
        values={
            "rot_err_deg": rows["rot_err_deg"].astype(float).tolist(),
            "trans_err_m": rows["trans_err_m"].astype(float).tolist(),
            "iou_3d_pct": rows["iou_3d_pct"].astype(float).tolist(),
            "acc_5deg5cm_pct": (rows["acc_5deg5cm"].astype(float) * 100.0).tolist(),
            "time_ms_here": _first_finite(rows["median_ms"]),
            "lost_any_pct": _first_finite(rows["lost_any_share"]) * 100.0,
            "n_failed_videos": _first_finite(rows["n_failed"]),
            "n_videos": _first_finite(rows["n_videos"]),
        },
        part_names=[str(n) if isinstance(n, str) else "" for n in rows["part_name"]],
    )


def _measured_rows(keys: dict[str, str], summary: pd.DataFrame) -> list[_Row]:
    """Every method of ``summary`` (one category), honest ones first, each in summary order."""
    rows = [_measured_row(keys, g) for _, g in summary.groupby("method", sort=False) if len(g)]
    return [r for r in rows if not r.privileged] + [r for r in rows if r.privileged]


# ---------------------------------------------------------------- assembly


def _cell_values(row: _Row, metric: Metric) -> list[tuple[str, int | None, float]]:
    """(metric key, part or None, value) of one row's cells for one metric."""
    if metric.key == FAILED.key:
        return [
            ("n_failed_videos", None, float(row.values.get("n_failed_videos", np.nan))),
            ("n_videos", None, float(row.values.get("n_videos", np.nan))),
        ]
    value = row.values.get(metric.key, np.nan)
    if metric.per_part:
        parts = value if isinstance(value, list) else []
        return [(metric.key, k, float(v)) for k, v in enumerate(parts)]
    return [(metric.key, None, float(value))]


def _display_cell(row: _Row, metric: Metric) -> str:
    if metric.key == FAILED.key:
        return format_failed(
            float(row.values.get("n_failed_videos", np.nan)),
            float(row.values.get("n_videos", np.nan)),
        )
    value = row.values.get(metric.key, np.nan)
    if metric.per_part:
        return format_parts(value if isinstance(value, list) else [], metric.decimals)
    return format_number(float(value), metric.decimals)


def _assemble(
    name: str,
    title: str,
    dataset: str,
    rows: list[_Row],
    metrics: Sequence[Metric],
    section_columns: tuple[str, ...],
    notes: tuple[str, ...] = (),
) -> LeaderboardTable:
    key_columns = list(dict.fromkeys(k for r in rows for k in r.keys)) or ["Category"]
    display_rows, cells = [], []
    for i, row in enumerate(rows):
        source = SOURCE_REPORTED if row.block == BLOCK_REPORTED else SOURCE_MEASURED
        shown = {k: row.keys.get(k, "") for k in key_columns}
        shown.update(Method=row.label, Source=source)
        shown.update({m.header: _display_cell(row, m) for m in metrics})
        display_rows.append(shown)
        for metric in metrics:
            for key, part, value in _cell_values(row, metric):
                unit = metric.unit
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


def _per_category_table(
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
    rows: list[_Row] = []
    for category in _ordered_union(rep["category"], meas["category"]):
        keys = {"Category": category}
        rep_cat = rep[rep["category"] == category]
        rows += [_reported_row(keys, g) for _, g in rep_cat.groupby("method", sort=False)]
        rows += _measured_rows(keys, meas[meas["category"] == category])
    return _assemble(name, title, dataset, rows, metrics, ("Category",), notes)


# ---------------------------------------------------------------- the tables


def table1(
    summary: pd.DataFrame, reported: pd.DataFrame, dataset: str = "pm_videos"
) -> LeaderboardTable:
    """Table 1: PM-Videos, per category: the paper's five methods and every method measured here.

    Columns: per-part rotation error (deg), translation error (m), 3D IoU (%); the paper's time
    (its s/frame on an RTX 4090, converted to ms) and ours (median ms per ``step``); then what
    this benchmark adds: per-part 5deg5cm accuracy (%), lost share (any part, % of videos) and
    failed videos "n/N".

    Args:
        summary: summary.csv rows (any datasets; those of ``dataset`` are used).
        reported: :func:`leaderboards.reported.load_reported`.
        dataset: the dataset of the measured rows.
    """
    notes = (
        "3D IoU here is the exact volume IoU of the posed oriented boxes; the authors' public "
        "code compares box sizes only (docs/PAPER.md), another reason the columns differ.",
    )
    title = "Table 1 — PM-Videos: per-part pose tracking, reported (paper) and measured here"
    return _per_category_table("table1", title, dataset, summary, reported, TABLE1_METRICS, notes)


def table2(
    summary: pd.DataFrame,
    reported: pd.DataFrame,
    dataset: str = "pm_videos",
    category: str = "dishwasher",
) -> LeaderboardTable:
    """Table 2: ablations of PPF-Tracker (kinematic constraints; keyframe selection).

    The paper does not name the category; its full-method row equals Table 1's dishwasher row,
    so it is filed as dishwasher (docs/PAPER.md). Measured rows come from the methods of
    :data:`ABLATIONS` that ``summary`` holds for ``dataset`` and ``category`` (any subset, none
    included); the paper's rows are shown regardless. Columns: per-part rotation error (deg)
    and translation error (m), then 5deg5cm accuracy (%), lost share, failed videos, time (ms).

    Args:
        summary: summary.csv rows.
        reported: :func:`leaderboards.reported.load_reported`.
        dataset: the dataset of the measured rows.
        category: the category of the ablation.
    """
    rep = reported[(reported["table"] == "table2") & (reported["category"] == category)]
    meas = summary[(summary["dataset"] == dataset) & (summary["category"] == category)]
    present = set(meas["method"])
    rows: list[_Row] = []
    missing: list[str] = []
    for study in dict.fromkeys(a.study for a in ABLATIONS):
        ablations = [a for a in ABLATIONS if a.study == study]
        measured: list[_Row] = []
        for a in ablations:
            keys = {"Category": category, "Study": study, "Setting": a.setting}
            rep_rows = rep[rep["variant"] == a.variant]
            if len(rep_rows):
                rows.append(_reported_row(keys, rep_rows))
            method = next((m for m in a.methods if m in present), None)
            if method is None:
                missing.append(f"{a.methods[0]} ({study.lower()}: {a.setting})")
            else:
                measured += _measured_rows(keys, meas[meas["method"] == method])
        rows += [r for r in measured if not r.privileged] + [r for r in measured if r.privileged]
    notes = [
        "The paper does not name the category of its ablation; its full-method row equals its "
        f"Table 1 dishwasher row, so it is filed as {category} (docs/PAPER.md).",
        "Our methods: ppf-tracker = kinematics on, dynamic keyframes; ppf-tracker/no-kin, "
        "ppf-tracker/kf-none, ppf-tracker/kf-fixed, ppf-tracker/kf-dynamic = the other settings "
        "(ppf-tracker stands for keyframe 'dynamic' when ppf-tracker/kf-dynamic is absent).",
    ]
    if missing:
        notes.append("Not measured here (no such results given): " + "; ".join(missing) + ".")
    title = f"Table 2 — PPF-Tracker ablations ({category}), reported (paper) and measured here"
    return _assemble(
        "table2", title, dataset, rows, TABLE2_METRICS, ("Category", "Study"), tuple(notes)
    )


def table3(
    summary: pd.DataFrame, reported: pd.DataFrame, dataset: str = "reart_videos"
) -> LeaderboardTable:
    """Table 3: ReArt-Videos, per category: per-part rotation (deg) and translation (m) errors.

    Args:
        summary: summary.csv rows.
        reported: :func:`leaderboards.reported.load_reported`.
        dataset: the dataset of the measured rows.
    """
    title = "Table 3 — ReArt-Videos: per-part pose tracking, reported (paper) and measured here"
    return _per_category_table("table3", title, dataset, summary, reported, TABLE3_METRICS)


def table4(
    summary: pd.DataFrame, reported: pd.DataFrame, dataset: str = "robotarm_videos"
) -> LeaderboardTable:
    """Table 4: RobotArm-Videos, 7 parts: per-part rotation (deg) and translation (m) errors.

    Args:
        summary: summary.csv rows.
        reported: :func:`leaderboards.reported.load_reported`.
        dataset: the dataset of the measured rows.
    """
    title = "Table 4 — RobotArm-Videos (7 parts), reported (paper) and measured here"
    # The paper files its robot as one category, "robot_arm": show our robot (the Panda, or
    # whichever URDF made the store) under it, so measured rows sit beside the reported ones.
    # Our rows have one part more: the static base (link 0) comes first; the paper's seven
    # values are read as links 1-7.
    summary = summary.copy()
    mine = summary["dataset"] == dataset
    summary.loc[mine, "category"] = "robot_arm"
    return _per_category_table("table4", title, dataset, summary, reported, TABLE4_METRICS)


TABLE_DATASETS: dict[str, str] = {
    "table1": "pm_videos",
    "table2": "pm_videos",
    "table3": "reart_videos",
    "table4": "robotarm_videos",
}
"""The dataset whose presence in a summary makes each table."""


def build_tables(summary: pd.DataFrame, reported: pd.DataFrame) -> list[LeaderboardTable]:
    """Every table whose dataset ``summary`` holds (tables 1 and 2 for pm_videos: table 2 is
    built even when no ablation was measured, with the paper's rows only and a note saying so).
    """
    datasets = set(summary["dataset"])
    builders = {"table1": table1, "table2": table2, "table3": table3, "table4": table4}
    wanted = [name for name in builders if TABLE_DATASETS[name] in datasets]
    return [builders[name](summary, reported) for name in wanted]


# ---------------------------------------------------------------- the note


def machine_text(machine: Mapping | None) -> str:
    """A run.json ``machine`` dict in one line, e.g. "AMD EPYC, 2 cores, 23.5 GiB, Linux ...".

    Missing fields are left out; ``None`` gives "an unrecorded machine".
    """
    if not machine:
        return "an unrecorded machine"
    parts = [str(machine["cpu"])] if machine.get("cpu") else []
    if machine.get("cores") is not None:
        parts.append(f"{machine['cores']} cores")
    if machine.get("memory_gib") is not None:
        parts.append(f"{machine['memory_gib']} GiB")
    if machine.get("os"):
        parts.append(str(machine["os"]))
    if machine.get("python"):
        parts.append(f"Python {machine['python']}")
    if machine.get("gpu"):
        parts.append(f"GPU: {machine['gpu']}")
    return ", ".join(parts) or "an unrecorded machine"


def run_command(run: Mapping) -> str:
    """The command that made a results folder: run.json ``command`` (a string or argv list)
    when recorded, else the ``ppfbench evaluate`` call rebuilt from its ``config``."""
    command = run.get("command")
    if isinstance(command, list):
        return shlex.join(str(c) for c in command)
    if command:
        return str(command)
    cfg = run.get("config") or {}
    args = ["ppfbench", "evaluate", "--data", str(cfg.get("store", "?"))]
    args += ["--methods", ",".join(cfg.get("methods", []))]
    args += ["--out", str(run.get("folder", "?"))]
    args += ["--split", str(cfg.get("split", "test"))]
    args += ["--frame-stride", str(cfg.get("frame_stride", 1))]
    workers = (run.get("threads") or {}).get("workers")
    if workers is not None:
        args += ["--workers", str(workers)]
    return shlex.join(args)


def run_dataset(run: Mapping) -> str | None:
    """The dataset of a run.json's store, or ``None``."""
    return (run.get("store_attrs") or {}).get("dataset")


def _part_order(table: LeaderboardTable) -> str:
    cells = table.cells[(table.cells["source"] == SOURCE_MEASURED) & table.cells["part"].notna()]
    orders = []
    for category, g in cells.groupby("category", sort=False):
        names = g.drop_duplicates("part").sort_values("part")["part_name"].tolist()
        orders.append(f"{category}: {', '.join(names)}")
    return "; ".join(orders)


def note_lines(table: LeaderboardTable, runs: Sequence[Mapping]) -> list[str]:
    """The note beneath a table, one statement per line (Markdown inline syntax).

    Args:
        table: the built table.
        runs: run.json contents, each with ``folder`` (the results folder's name) added; those
            whose store's dataset is ``table.dataset`` are cited.
    """
    mine = [r for r in runs if run_dataset(r) == table.dataset]
    lines = [
        f"Measured rows use {table.dataset} data generated here by ppfbench, not the authors' "
        "renders (which are not public), so measured and reported numbers are not directly "
        "comparable; reported rows are the paper's numbers, shown for reference in their own "
        "block and never mixed with measured rows.",
        PART_ORDER_ASSUMPTION,
    ]
    order = _part_order(table)
    if order:
        lines.append(f"Measured part order: {order}.")
    machines = list(dict.fromkeys(machine_text(r.get("machine")) for r in mine))
    where = "; ".join(machines) if machines else "no measured run given"
    lines.append(
        "Timings: 'Time, here' is the median wall time of one tracker `step` per frame, in ms, "
        f"on the machine named in run.json: {where}. The paper's times are s/frame on an "
        f"{PAPER_GPU} (a GPU), shown converted to ms; the hardware differs, so times are not "
        "comparable either."
    )
    lines.append(
        f"{DAGGER} marks methods that use ground-truth part labels (privileged inputs); they sit "
        "in their own block below the honest measured rows and are not ranked with them."
    )
    lines.append(
        "Errors are means over every scored frame (frame 0 is not) of every successful test "
        "video, per part: rotation as the unfolded geodesic angle in degrees, translation of the "
        "part frame origin in metres; 5°5cm accuracy is the share of frames under both limits; "
        "a video is lost once a part exceeds 30° or 0.2 m (docs/PROTOCOL.md)."
    )
    lines += list(table.notes)
    if not mine:
        lines.append(f"No results folder of {table.dataset} was given: no measured rows.")
    for r in mine:
        rebuilt = "" if r.get("command") else " (rebuilt from run.json `config`)"
        wall = (
            f"; wall time {r['wall_s'] / 60:.1f} min for {r.get('jobs_run', '?')} of "
            f"{r.get('n_jobs', '?')} video jobs"
            if r.get("wall_s") is not None
            else ""
        )
        lines.append(
            f"Results folder `{r.get('folder', '?')}`: git revision "
            f"`{r.get('git_revision', 'unrecorded')}`; command: `{run_command(r)}`{rebuilt}{wall}."
        )
    return lines


def table_note(table: LeaderboardTable, runs: Sequence[Mapping]) -> str:
    """The note beneath a table as a Markdown bullet list (see :func:`note_lines`)."""
    return "\n".join(f"- {line}" for line in note_lines(table, runs))


# ---------------------------------------------------------------- writers


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def markdown_grid(frame: pd.DataFrame, right_from: int = 0) -> str:
    """A DataFrame of strings as a Markdown pipe table, columns from ``right_from`` on right."""
    header = "| " + " | ".join(_md_escape(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---:" if i >= right_from else "---" for i in range(frame.shape[1])) + "|"
    body = ["| " + " | ".join(_md_escape(v) for v in row) + " |" for row in frame.itertuples(False)]
    return "\n".join([header, rule, *body])


def to_markdown(table: LeaderboardTable, runs: Sequence[Mapping]) -> str:
    """The table as a Markdown document: title, one sub-table per section, the note."""
    display = table.display
    sections = [c for c in table.section_columns if c in display.columns]
    shown = display.drop(columns=sections)
    right_from = list(shown.columns).index("Source") + 1
    out = [f"# {table.title}", ""]
    if sections and len(display):
        keys = display[sections].apply(tuple, axis=1)
        for key in dict.fromkeys(keys):
            out += [f"## {' — '.join(key)}", "", markdown_grid(shown[keys == key], right_from), ""]
    else:
        out += [markdown_grid(shown, right_from), ""]
    out += ["**Note.**", "", table_note(table, runs), ""]
    return "\n".join(out)


def _html_inline(text: str) -> str:
    return re.sub(r"`([^`]*)`", r"<code>\1</code>", html.escape(text))


def to_html(table: LeaderboardTable, runs: Sequence[Mapping]) -> str:
    """The table as an HTML page: ``DataFrame.to_html`` with the note beneath it."""
    items = "\n".join(f"<li>{_html_inline(line)}</li>" for line in note_lines(table, runs))
    grid = table.display.to_html(index=False, escape=True, border=1, na_rep=DASH)
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head><meta charset="utf-8">'
        f"<title>{html.escape(table.title)}</title></head>\n<body>\n"
        f"<h1>{html.escape(table.title)}</h1>\n{grid}\n"
        f'<div class="note"><p><strong>Note.</strong></p>\n<ul>\n{items}\n</ul></div>\n'
        "</body>\n</html>\n"
    )


def write_table(table: LeaderboardTable, runs: Sequence[Mapping], out: Path) -> list[Path]:
    """Write ``out/<name>.md``, ``.csv`` (the long form) and ``.html``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    md, csv, page = (out / f"{table.name}{ext}" for ext in (".md", ".csv", ".html"))
    md.write_text(to_markdown(table, runs), encoding="utf-8")
    write_csv(csv, table.cells)
    page.write_text(to_html(table, runs), encoding="utf-8")
    return [md, csv, page]
