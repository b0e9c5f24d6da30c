"""Leaderboard tables in the layout of the paper's Tables 1-4 (docs/PROTOCOL.md, "Reference rows").

Every table is built by a pure function from ``summary`` (the summary.csv of one or more results
folders, concatenated; docs/RESULTS.md) and ``reported``
(:func:`leaderboards.reported.load_reported`).
Within each category (table 2: each study) the rows come in blocks, never mixed: the paper's
rows (source "reported (paper)"), then the honest methods measured here, then the privileged
measured methods (marked with a dagger), by condition (:mod:`leaderboards.conditions`: Table 2
shows each setting measured under the honest and the canonical condition). The protocol-effect
tables (:mod:`leaderboards.protocol_effect`) are built here too.

The jobs around it are modules of their own: :mod:`leaderboards.columns` (what each column shows,
in which unit), :mod:`leaderboards.rows` (the paper's rows and ours), :mod:`leaderboards.assembly`
(rows into a :class:`~leaderboards.assembly.LeaderboardTable`), :mod:`leaderboards.formatting`
(numbers as cell text), :mod:`leaderboards.notes` (the note beneath a table) and
:mod:`leaderboards.writers` (Markdown, CSV, HTML).
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from leaderboards.assembly import LeaderboardTable, assemble, ordered_union, per_category_table
from leaderboards.columns import TABLE1_METRICS, TABLE2_METRICS, TABLE3_METRICS, TABLE4_METRICS
from leaderboards.conditions import CANONICAL, CONDITION_TEXT, HONEST
from leaderboards.formatting import DAGGER
from leaderboards.protocol_effect import PROTOCOL_SOURCES, protocol_effect
from leaderboards.robot import (
    as_paper_category,
    measured_part_names,
    offset_note,
    part_offset,
    reported_part_count,
)
from leaderboards.rows import Row, honest_first, measured_rows, reported_row
from trackers.methods import methods_for_setting

TABLE2_CONDITIONS: tuple[str, ...] = (HONEST, CANONICAL)
"""The conditions Table 2's settings are measured under, in block order."""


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
        """Our method names that measure it honestly (the methods table's ``table2``); the first
        present in a results folder is used."""
        return methods_for_setting(self.study, self.setting)

    def methods_under(self, condition: str) -> tuple[str, ...]:
        """Our method names that measure it under ``condition`` (``honest``, ``canonical``);
        the first present in a results folder is used."""
        return methods_for_setting(self.study, self.setting, condition)


ABLATIONS: tuple[Ablation, ...] = (
    Ablation("Kinematic constraints", "off", "kinematics_off"),
    Ablation("Kinematic constraints", "on", "kinematics_on"),
    Ablation("Keyframe selection", "none", "keyframe_none"),
    Ablation("Keyframe selection", "fixed", "keyframe_fixed"),
    Ablation("Keyframe selection", "dynamic", "keyframe_dynamic"),
)
"""Table 2's settings; ``ppf-tracker`` is the full method (kinematics on, dynamic keyframes)."""


def table1(
    summary: pd.DataFrame, reported: pd.DataFrame, dataset: str = "pm_videos"
) -> LeaderboardTable:
    """Table 1: PM-Videos, per category: the paper's five methods and every method measured here.

    Columns: per-part rotation error (deg), translation error (cm), 3D IoU (%); the paper's time
    (its s/frame on an RTX 4090, converted to ms) and ours (median ms per ``step``); then what
    this benchmark adds: per-part 5deg5cm accuracy (%), lost share (any part, % of videos) and
    failed videos "n/N" and the sample (successful videos x scored frames per video).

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
    return per_category_table("table1", title, dataset, summary, reported, TABLE1_METRICS, notes)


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
    included), under each of :data:`TABLE2_CONDITIONS`: per study, the honest rows, then the
    canonical ones (privileged: a dagger, a block of their own, long-form ``block``
    "measured, privileged, canonical"); the paper's rows are shown regardless. Columns:
    per-part rotation error (deg) and translation error (cm), then 5deg5cm accuracy (%), lost
    share, failed videos, sample, time (ms).

    Args:
        summary: summary.csv rows.
        reported: :func:`leaderboards.reported.load_reported`.
        dataset: the dataset of the measured rows.
        category: the category of the ablation.
    """
    rep = reported[(reported["table"] == "table2") & (reported["category"] == category)]
    meas = summary[(summary["dataset"] == dataset) & (summary["category"] == category)]
    present = set(meas["method"])
    rows: list[Row] = []
    missing: dict[str, list[str]] = {c: [] for c in TABLE2_CONDITIONS}
    for study in dict.fromkeys(a.study for a in ABLATIONS):
        ablations = [a for a in ABLATIONS if a.study == study]
        measured: list[Row] = []
        for a in ablations:
            keys = {"Category": category, "Study": study, "Setting": a.setting}
            rep_rows = rep[rep["variant"] == a.variant]
            if len(rep_rows):
                rows.append(reported_row(keys, rep_rows))
            for condition in TABLE2_CONDITIONS:
                names = a.methods_under(condition)
                method = next((m for m in names if m in present), None)
                if method is None:
                    missing[condition].append(f"{names[0]} ({study.lower()}: {a.setting})")
                else:
                    measured += measured_rows(keys, meas[meas["method"] == method])
        rows += honest_first(measured)
    notes = [
        "The paper does not name the category of its ablation; its full-method row equals its "
        f"Table 1 dishwasher row, so it is filed as {category} (docs/PAPER.md).",
        "Our methods: ppf-tracker = kinematics on, dynamic keyframes; ppf-tracker/no-kin, "
        "ppf-tracker/kf-none, ppf-tracker/kf-fixed, ppf-tracker/kf-dynamic = the other settings "
        "(ppf-tracker stands for keyframe 'dynamic' when ppf-tracker/kf-dynamic is absent).",
    ]
    canonical = list(dict.fromkeys(r.method for r in rows if r.condition == CANONICAL))
    if canonical:
        notes.append(
            f"{DAGGER} The canonical condition ({', '.join(canonical)}) measures the same "
            f"settings where the tracker gets {CONDITION_TEXT[CANONICAL]}: privileged, so its "
            "rows sit in their own block below the honest rows of each study."
        )
    if missing[HONEST]:
        notes.append(
            "Not measured here (no such results given): " + "; ".join(missing[HONEST]) + "."
        )
    if missing[CANONICAL]:
        notes.append(
            "Not measured here under the canonical condition (no such results given): "
            + "; ".join(missing[CANONICAL])
            + "."
        )
    title = f"Table 2 — PPF-Tracker ablations ({category}), reported (paper) and measured here"
    return assemble(
        "table2", title, dataset, rows, TABLE2_METRICS, ("Category", "Study"), tuple(notes)
    )


def table3(
    summary: pd.DataFrame, reported: pd.DataFrame, dataset: str = "reart_videos"
) -> LeaderboardTable:
    """Table 3: ReArt-Videos, per category: per-part rotation (deg) and translation (cm) errors.

    Args:
        summary: summary.csv rows.
        reported: :func:`leaderboards.reported.load_reported`.
        dataset: the dataset of the measured rows.
    """
    title = "Table 3 — ReArt-Videos: per-part pose tracking, reported (paper) and measured here"
    return per_category_table("table3", title, dataset, summary, reported, TABLE3_METRICS)


def table4(
    summary: pd.DataFrame, reported: pd.DataFrame, dataset: str = "robotarm_videos"
) -> LeaderboardTable:
    """Table 4: RobotArm-Videos: per-part rotation (deg) and translation (cm) errors.

    The paper reports 7 links; our robot (the Panda: 8 links, the base ``panda_link0`` first)
    has more parts. The paper's values are read as our last links, so they sit under the same
    columns as ours, and each of our first links the paper does not report is "–" in its row;
    the title and the note say so.

    Args:
        summary: summary.csv rows.
        reported: :func:`leaderboards.reported.load_reported`.
        dataset: the dataset of the measured rows.
    """
    rep = reported[reported["table"] == "table4"]
    n_reported = reported_part_count(rep)
    names = measured_part_names(summary, dataset)
    offset = part_offset(n_reported, names)
    notes: tuple[str, ...] = ()
    if offset:
        title = (
            f"Table 4 — RobotArm-Videos: the paper reports {n_reported} links, we measure "
            f"{len(names)}; reported (paper) and measured here"
        )
        notes = (offset_note(n_reported, names),)
    else:
        title = (
            f"Table 4 — RobotArm-Videos ({n_reported} links in the paper), reported (paper) "
            "and measured here"
        )
    # The paper files its robot as one category, "robot_arm": show our robot (the Panda, or
    # whichever URDF made the store) under it, so measured rows sit beside the reported ones.
    meas = as_paper_category(summary, dataset)
    rows: list[Row] = []
    for category in ordered_union(rep["category"], meas["category"]):
        keys = {"Category": category}
        rep_cat = rep[rep["category"] == category]
        rows += [reported_row(keys, g, offset) for _, g in rep_cat.groupby("method", sort=False)]
        rows += measured_rows(keys, meas[meas["category"] == category])
    return assemble("table4", title, dataset, rows, TABLE4_METRICS, ("Category",), notes)


TABLE_DATASETS: dict[str, str] = {
    "table1": "pm_videos",
    "table2": "pm_videos",
    "table3": "reart_videos",
    "table4": "robotarm_videos",
}
"""The dataset whose presence in a summary makes each table."""


def build_tables(summary: pd.DataFrame, reported: pd.DataFrame) -> list[LeaderboardTable]:
    """Every table whose dataset ``summary`` holds (tables 1 and 2 for pm_videos: table 2 is
    built even when no ablation was measured, with the paper's rows only and a note saying so),
    then one protocol-effect table per dataset present (:mod:`leaderboards.protocol_effect`),
    in the order of :data:`~leaderboards.protocol_effect.PROTOCOL_SOURCES`.
    """
    datasets = set(summary["dataset"])
    builders = {"table1": table1, "table2": table2, "table3": table3, "table4": table4}
    wanted = [name for name in builders if TABLE_DATASETS[name] in datasets]
    tables = [builders[name](summary, reported) for name in wanted]
    effect = [d for d in PROTOCOL_SOURCES if d in datasets]
    return tables + [protocol_effect(summary, reported, d) for d in effect]
