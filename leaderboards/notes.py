"""The note beneath a table: what the numbers are, where they came from, on which machine.

:func:`note_lines` is pure: a built table and the run.json records of the results folders in,
one statement per line (Markdown inline syntax) out.
"""

from __future__ import annotations

import shlex
from collections.abc import Mapping, Sequence

from infra.machine import machine_line
from leaderboards.assembly import LeaderboardTable
from leaderboards.columns import SAMPLE, TIME_HERE, TIME_PAPER
from leaderboards.conditions import CONDITION_GIST, PRIVILEGED_CONDITIONS, block_of
from leaderboards.formatting import DAGGER
from leaderboards.reported import PAPER_GPU, PART_ORDER_ASSUMPTION
from leaderboards.rows import SOURCE_MEASURED


def machine_text(machine: Mapping | None) -> str:
    """A run.json ``machine`` dict in one line (:func:`infra.machine.machine_line`); ``None``
    or an empty record gives "an unrecorded machine"."""
    return (machine_line(machine) if machine else "") or "an unrecorded machine"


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
    if cfg.get("categories"):
        args += ["--categories", ",".join(cfg["categories"])]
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


def sample_text(table: LeaderboardTable) -> str:
    """Per category, what its measured rows rest on, e.g. "laptop: 4 × 99; drawer: 3 × 99 or
    4 × 99" (successful videos × scored frames per video); "" when nothing was measured."""
    column = SAMPLE.header
    if column not in table.display.columns:
        return ""
    measured = table.display[table.display["Source"] == SOURCE_MEASURED]
    key = "Category" if "Category" in measured.columns else None
    groups = measured.groupby(key, sort=False) if key else [("", measured)]
    texts = []
    for category, rows in groups:
        samples = " or ".join(dict.fromkeys(rows[column]))
        texts.append(f"{category}: {samples}" if category else samples)
    return "; ".join(texts)


def shows_times(table: LeaderboardTable) -> bool:
    """Whether the table has a time column (ours or the paper's)."""
    return bool({TIME_HERE.header, TIME_PAPER.header} & set(table.display.columns))


def privileged_conditions(table: LeaderboardTable) -> list[str]:
    """The privileged conditions (canonical, release) of the table's measured rows, in
    :data:`~leaderboards.conditions.PRIVILEGED_CONDITIONS` order."""
    blocks = set(table.cells["block"])
    return [c for c in PRIVILEGED_CONDITIONS if block_of(True, c) in blocks]


def note_lines(table: LeaderboardTable, runs: Sequence[Mapping]) -> list[str]:
    """The note beneath a table, one statement per line (Markdown inline syntax).

    Args:
        table: the built table.
        runs: run.json contents, each with ``folder`` (the results folder's name) added; those
            whose store's dataset is ``table.dataset`` are cited. Their paths are written as
            given: pass them through :func:`leaderboards.paths.shown_run` first for a note to
            commit.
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
    sample = sample_text(table)
    if sample:
        lines.append(
            "Sample size: each measured row's means rest on its successful videos × the "
            "scored frames of each (frame 0 is not scored; a `--frame-stride S` run scores every "
            f"S-th frame), shown in the 'Sample' column: {sample}. Few videos make noisy means."
        )
    machines = list(dict.fromkeys(machine_text(r.get("machine")) for r in mine))
    where = "; ".join(machines) if machines else "no measured run given"
    if shows_times(table):
        lines.append(
            "Timings: 'Time, here' is the median wall time of one tracker `step` per frame, in "
            f"ms, on the machine named in run.json: {where}. The paper's times are s/frame on "
            f"an {PAPER_GPU} (a GPU), shown converted to ms; the hardware differs, so times are "
            "not comparable either."
        )
    lines.append(
        f"{DAGGER} marks methods that use ground-truth part labels (privileged inputs); they sit "
        "in their own block below the honest measured rows and are not ranked with them."
    )
    conditions = privileged_conditions(table)
    if conditions:
        given = "; ".join(f"{c}: {CONDITION_GIST[c]}" for c in conditions)
        lines.append(
            f"{DAGGER} also marks rows under a privileged condition, each condition a block of "
            f"its own below the honest rows ({given})."
        )
    lines.append(
        "Errors are means over every scored frame (frame 0 is not) of every successful test "
        "video, per part: rotation as the unfolded geodesic angle in degrees, translation of the "
        "part frame origin in centimetres (as in the plots and recordings; the paper's metres "
        "are shown converted, and the csv's long form keeps metres, its `unit` column says "
        "so); 5°5cm accuracy is the share of frames under both limits; a video is lost once a "
        "part exceeds 30° or 20 cm (docs/PROTOCOL.md)."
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
