"""The protocol-effect tables: PPF-Tracker as the paper reports it and as measured here under
each condition, one table per dataset.

Per category: the paper's PPF-Tracker row (from its table of that dataset,
:data:`PROTOCOL_SOURCES`), then the rows measured here of :data:`PROTOCOL_METHODS`:
``ppf-tracker`` (honest: the protocol's inputs), ``ppf-tracker/canonical`` (ground-truth
canonical part clouds as its part models), ``ppf-tracker/release`` (also the ground-truth poses
every 15 frames, as the authors' released evaluation resets its keyframes) and
``icp-oracle-seg`` (ICP on ground-truth part labels); the privileged ones with a dagger, each
condition a block of its own (long-form ``block``, :mod:`leaderboards.conditions`). A method the
results lack is left out, and the note says so.
Columns: per-part rotation error (deg) and translation error (cm), 5deg5cm accuracy (%), lost
share, failed videos, sample.
"""

from __future__ import annotations

import pandas as pd

from leaderboards.assembly import LeaderboardTable, assemble, ordered_union
from leaderboards.columns import ACC, FAILED, LOST, ROT, ROT_2DP, SAMPLE, TRANS, Metric
from leaderboards.conditions import CANONICAL, CONDITION_TEXT, HONEST, RELEASE, second_names
from leaderboards.formatting import DAGGER
from leaderboards.robot import (
    as_paper_category,
    measured_part_names,
    offset_note,
    part_offset,
    reported_part_count,
)
from leaderboards.rows import Row, honest_first, measured_row, reported_row

PAPER_METHOD = "PPF-Tracker"
"""The paper's name of its method in reported_tables.csv."""

PROTOCOL_SOURCES: dict[str, tuple[str, str]] = {
    "pm_videos": ("table1", "PM-Videos"),
    "reart_videos": ("table3", "ReArt-Videos"),
    "robotarm_videos": ("table4", "RobotArm-Videos"),
}
"""Per dataset: the paper's table that reports PPF-Tracker on it, and the dataset's name."""

ROBOT_DATASET = "robotarm_videos"
"""The dataset whose measured parts are lined up with the paper's links
(:mod:`leaderboards.robot`)."""

PROTOCOL_METHODS: dict[str, str] = {
    "ppf-tracker": HONEST,
    "ppf-tracker/canonical": CANONICAL,
    "ppf-tracker/release": RELEASE,
    "icp-oracle-seg": HONEST,
}
"""The measured rows, in table order, and the condition each stands for; a method may be
measured under another name of its configuration (``ppf-tracker/kf-dynamic`` for
``ppf-tracker``)."""

PROTOCOL_METRICS: tuple[Metric, ...] = (ROT, TRANS, ACC, LOST, FAILED, SAMPLE)
ROBOT_PROTOCOL_METRICS: tuple[Metric, ...] = (ROT_2DP, TRANS, ACC, LOST, FAILED, SAMPLE)
"""The robot's rotation errors with two decimals, as its Table 4 shows them."""


def table_name(dataset: str) -> str:
    """The file stem of a dataset's protocol-effect table, e.g. ``protocol_effect_pm_videos``."""
    return f"protocol_effect_{dataset}"


def condition_notes(dataset: str) -> tuple[str, ...]:
    """What each row of the table is: the paper's row and, one sentence each, what the tracker
    gets under each condition."""
    source, shown = PROTOCOL_SOURCES[dataset]
    number = source.removeprefix("table")
    return (
        f"The paper's row is its Table {number} PPF-Tracker row ({shown}); the measured rows are "
        "PPF-Tracker here under three conditions, which differ only in what the tracker gets, "
        "and ICP on ground-truth part labels as a privileged reference.",
        f"Honest condition (ppf-tracker): the tracker gets {CONDITION_TEXT[HONEST]}.",
        f"{DAGGER} Canonical condition (ppf-tracker/canonical): the tracker gets "
        f"{CONDITION_TEXT[CANONICAL]}.",
        f"{DAGGER} Release condition (ppf-tracker/release): the tracker gets "
        f"{CONDITION_TEXT[RELEASE]}.",
        f"{DAGGER} icp-oracle-seg: per-part ICP that gets the honest inputs plus the "
        "ground-truth part label of every point.",
        "The release condition gives the inputs of the authors' released evaluation, not its "
        "scoring: every measured row is scored by this benchmark's metrics (rotation errors "
        "unfolded, where the released code folds those above 45°; docs/PAPER.md).",
    )


def missing_note(missing: dict[str, list[str]], categories: list[str]) -> str:
    """The "not measured here" sentence: each absent method, with the categories it lacks
    when it is present on others ("" when nothing is missing).

    Args:
        missing: method -> the categories of the table without its row.
        categories: the table's categories (those of its measured or reported rows).
    """
    parts = []
    for method, lacking in missing.items():
        if not lacking:
            continue
        where = "" if set(lacking) >= set(categories) else f" (not on {', '.join(lacking)})"
        parts.append(f"{method}{where}")
    if not parts:
        return ""
    return (
        "Not measured here (no such results given), so their rows are left out: "
        + "; ".join(parts)
        + "."
    )


def protocol_effect(
    summary: pd.DataFrame, reported: pd.DataFrame, dataset: str = "pm_videos"
) -> LeaderboardTable:
    """The protocol-effect table of one dataset (see the module's docstring).

    Args:
        summary: summary.csv rows (any datasets; those of ``dataset`` are used).
        reported: :func:`leaderboards.reported.load_reported`.
        dataset: one of :data:`PROTOCOL_SOURCES`.

    Raises:
        KeyError: a dataset the paper does not report.
    """
    source, shown = PROTOCOL_SOURCES[dataset]
    rep = reported[(reported["table"] == source) & (reported["method"] == PAPER_METHOD)]
    meas = summary[summary["dataset"] == dataset]
    metrics, offset, notes = PROTOCOL_METRICS, 0, list(condition_notes(dataset))
    if dataset == ROBOT_DATASET:
        names = measured_part_names(summary, dataset)
        n_reported = reported_part_count(rep)
        offset = part_offset(n_reported, names)
        meas, metrics = as_paper_category(summary, dataset), ROBOT_PROTOCOL_METRICS
        if offset:
            notes.append(offset_note(n_reported, names))
    categories = ordered_union(rep["category"], meas["category"])
    rows: list[Row] = []
    missing: dict[str, list[str]] = {m: [] for m in PROTOCOL_METHODS}
    for category in categories:
        keys = {"Category": category}
        rep_cat = rep[rep["category"] == category]
        if len(rep_cat):
            rows.append(reported_row(keys, rep_cat, offset))
        meas_cat = meas[meas["category"] == category]
        present = set(meas_cat["method"])
        measured: list[Row] = []
        for method in PROTOCOL_METHODS:
            name = next((n for n in second_names(method) if n in present), None)
            if name is None:
                missing[method].append(category)
            else:
                measured.append(measured_row(keys, meas_cat[meas_cat["method"] == name]))
        rows += honest_first(measured)
    absent = missing_note(missing, categories)
    if absent:
        notes.append(absent)
    title = (
        f"Protocol effect — {shown}: PPF-Tracker reported (paper) and measured here under the "
        "honest, canonical and release conditions"
    )
    return assemble(table_name(dataset), title, dataset, rows, metrics, ("Category",), tuple(notes))
