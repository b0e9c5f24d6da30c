"""Write the leaderboards of one or more results folders: tables, plots and an index.

``write_leaderboards([RESULTS, ...], OUT)`` reads each folder's summary.csv, per_frame.parquet and
run.json (docs/RESULTS.md), concatenates them and writes

```
OUT/index.md                        links to everything below, and to the leaderboards of
                                    OUT's subfolders that hold an index (reproduce's stride4/)
OUT/<table>.md|.csv|.html           table1, table2 (pm_videos), table3 (reart_videos),
                                    table4 (robotarm_videos), protocol_effect_<dataset> (each
                                    of them): whichever datasets are present
OUT/means.md                        means over category-parts per dataset and method
                                    (:mod:`leaderboards.means`), beside the paper's row
OUT/versus_icp.md                   each honest method against icp, category by category
                                    (:mod:`leaderboards.versus`)
OUT/plots/<kind>_<dataset>.png      drift, errors, accuracy
```

Table 2 is written whenever pm_videos is present, with the paper's ablation rows even when no
ablation method was measured; its note lists the settings not measured here (honest and
canonical). A protocol-effect table (:mod:`leaderboards.protocol_effect`) is written for each
dataset present, with the paper's PPF-Tracker rows even when none of its methods was measured.

The index ends with the rerun recordings (``.rrd``) given to :func:`write_leaderboards`, or
added later by :func:`link_recordings` (``ppfbench reproduce`` records after the tables), each
linked by its path relative to OUT. Every path written (results folders, stores, commands) is a
shown path (:mod:`leaderboards.paths`): relative to the working directory, never an absolute
path of this machine.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from harness.results_io import read_csv, read_json, read_parquet, report_folder_problem
from infra.storage import Location
from leaderboards.assembly import LeaderboardTable
from leaderboards.means import means_markdown
from leaderboards.notes import run_dataset
from leaderboards.paths import shown_run
from leaderboards.plots import write_plots
from leaderboards.reported import load_reported
from leaderboards.tables import build_tables
from leaderboards.versus import VERSUS, versus_markdown
from leaderboards.writers import write_table

INDEX = "index.md"
MEANS = "means.md"
RECORDINGS_HEADING = "## Recordings"
"""The index's last section; :func:`link_recordings` replaces it."""


SUMMARY_READ = (
    "method", "privileged", "dataset", "category", "part", "part_name", "n_videos", "n_failed",
    "n_frames", "rot_err_deg", "trans_err_m", "iou_3d_pct", "acc_5deg5cm", "lost_any_share",
    "median_ms",
)  # fmt: skip
"""The columns of summary.csv (``harness.summary.SUMMARY_COLUMNS``) the leaderboards read."""

OPTIONAL = ("per_frame.parquet", "run.json")
"""The files of a results folder that a leaderboard can do without: with only summary.csv a
folder's methods get their table rows, and no plots or intervals (per_frame.parquet) and no
store or provenance in the notes (run.json)."""


@dataclass(frozen=True)
class Results:
    """One results folder, read.

    Attributes:
        folder: its path.
        summary: summary.csv.
        per_frame: per_frame.parquet (empty when absent or when every video failed).
        run: run.json (empty when absent) with ``folder`` added, the path as given.
        absent: the files of :data:`OPTIONAL` the folder lacks.
    """

    folder: Location
    summary: pd.DataFrame
    per_frame: pd.DataFrame
    run: dict
    absent: tuple[str, ...] = ()


def read_results(folder: str | Path | Location) -> Results:
    """Read a results folder.

    Rows of summary.csv without a dataset (a method whose every video of a category failed)
    get the dataset of the folder's store, from run.json.

    Raises:
        ValueError: the folder has no summary.csv, or one without the columns
            :data:`SUMMARY_READ`; a file of it that cannot be read
            (:class:`harness.results_io.ResultsFileError`, naming the file).
    """
    folder = Location.of(folder)
    if not (folder / "summary.csv").is_file():
        raise ValueError(f"{folder} is not a results folder: it has no summary.csv.")
    summary = read_csv(folder / "summary.csv")
    lacking = [c for c in SUMMARY_READ if c not in summary.columns]
    if lacking:
        more = f" and {len(lacking) - 3} more" if len(lacking) > 3 else ""
        raise ValueError(
            f"{folder / 'summary.csv'} is not a results summary: it has no column "
            f"{', '.join(lacking[:3])}{more}."
        )
    absent = tuple(name for name in OPTIONAL if not (folder / name).is_file())
    pf_path = folder / "per_frame.parquet"
    per_frame = read_parquet(pf_path) if pf_path.is_file() else pd.DataFrame()
    run_path = folder / "run.json"
    run = read_json(run_path) if run_path.is_file() else {}
    run["folder"] = str(folder)
    dataset = run_dataset(run)
    if dataset:
        blank = summary["dataset"].isna() | (summary["dataset"].astype(str).str.strip() == "")
        summary.loc[blank, "dataset"] = dataset
    return Results(folder=folder, summary=summary, per_frame=per_frame, run=run, absent=absent)


def combine(results: Sequence[Results]) -> tuple[pd.DataFrame, pd.DataFrame, list[dict]]:
    """Concatenate the folders' summaries and per-frame rows; collect their run records.

    Raises:
        ValueError: the same method on the same dataset comes from two folders.
    """
    seen: dict[tuple[str, str], Path] = {}
    for r in results:
        for key in r.summary[["dataset", "method"]].drop_duplicates().itertuples(index=False):
            key = (str(key[0]), str(key[1]))
            if key in seen and seen[key] != r.folder:
                raise ValueError(
                    f"method {key[1]} on {key[0]} is in two results folders: {seen[key]} and "
                    f"{r.folder}."
                )
            seen[key] = r.folder
    summary = pd.concat([r.summary for r in results], ignore_index=True)
    frames = [r.per_frame for r in results if len(r.per_frame)]
    per_frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return summary, per_frame, [r.run for r in results]


def recordings_section(recordings: Sequence[Path], out: Path) -> str:
    """The index's recordings section: each ``.rrd`` linked relative to ``out``, grouped by its
    folder (one per dataset, as ``ppfbench reproduce`` writes them), in the order given."""
    lines = [RECORDINGS_HEADING, ""]
    if not recordings:
        lines.append(
            "No recording linked. `ppfbench inspect RESULTS --out DIR` records the worst videos "
            "of a results folder for the rerun viewer."
        )
        return "\n".join(lines) + "\n"
    lines += [
        "Rerun recordings of the worst videos (by mean rotation error) of the methods a user is "
        "likely to inspect, PPF-Tracker first: point cloud, true (green) and predicted (red) "
        "boxes, joint axes, error curves (rotation in °, translation in cm). Open one with "
        "`.venv/bin/rerun FILE.rrd` (the viewer installed with ppfbench).",
        "",
    ]
    groups: dict[str, list[Path]] = {}
    for path in recordings:
        groups.setdefault(Path(path).parent.name, []).append(Path(path))
    for group, paths in groups.items():
        lines += [f"### {group}", ""]
        for path in paths:
            rel = Path(os.path.relpath(Path(path).resolve(), Path(out).resolve())).as_posix()
            lines.append(f"- [{path.stem}]({rel})")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def index_markdown(
    tables: Sequence[LeaderboardTable],
    plots: Sequence[Path],
    runs: Sequence[dict],
    out: Path,
    recordings: Sequence[Path] = (),
) -> str:
    """The index page: the results folders used, links to every table, the leaderboards in
    ``out``'s subfolders (those with an index), every plot and recording.

    ``runs`` are shown as given (:func:`leaderboards.paths.shown_run` makes their paths fit to
    commit).
    """
    lines = ["# ppfbench leaderboards", "", "## Results folders", ""]
    for run in runs:
        methods = ", ".join((run.get("config") or {}).get("methods", [])) or "?"
        lines.append(
            f"- `{run['folder']}`: dataset {run_dataset(run) or '?'}; methods {methods}; git "
            f"revision `{run.get('git_revision', 'unrecorded')}`"
        )
    lines += ["", "## Tables", ""]
    if not tables:
        lines.append("No table: none of the datasets of tables 1-4 is present.")
    for t in tables:
        links = " · ".join(f"[{ext}]({t.name}.{ext})" for ext in ("md", "csv", "html"))
        lines.append(f"- {t.title}: {links}")
    lines.append(f"- Means over category-parts, per dataset and method: [md]({MEANS})")
    lines.append(f"- Honest methods against icp, category by category: [md]({VERSUS})")
    nested = sorted(p.parent.name for p in Path(out).glob(f"*/{INDEX}"))
    if nested:  # e.g. reproduce's stride4/: the same tables at --frame-stride 4
        lines += ["", "## Other leaderboards", ""]
        lines += [f"- [{name}]({name}/{INDEX})" for name in nested]
    lines += [
        "",
        "Reported rows are the paper's numbers, on the authors' data, which are not public; "
        "measured rows use data generated here. Each table's note says what differs, and how "
        "many videos and frames each measured row rests on.",
        "",
        "## Plots",
        "",
    ]
    if not plots:
        lines.append("No plot: no per-frame rows.")
    for p in plots:
        rel = Path(p).relative_to(out).as_posix()
        lines += [f"### {Path(p).stem}", "", f"![{Path(p).stem}]({rel})", ""]
    text = "\n".join(lines).rstrip() + "\n\n"
    return text + recordings_section(recordings, out)


def link_recordings(out: Path, recordings: Sequence[Path]) -> Path:
    """Replace the recordings section of ``out/index.md`` (written by
    :func:`write_leaderboards`) by links to ``recordings``; return the index's path.

    Raises:
        ValueError: ``out`` holds no index written by :func:`write_leaderboards`.
    """
    index = Path(out) / INDEX
    text = index.read_text(encoding="utf-8") if index.is_file() else ""
    marker = f"\n{RECORDINGS_HEADING}\n"
    if marker not in text:
        raise ValueError(f"{index} is not a leaderboard index (write the leaderboards first).")
    head = text[: text.rindex(marker) + 1]
    index.write_text(head + recordings_section(recordings, Path(out)), encoding="utf-8")
    return index


def _one_store_rows(per_frame: pd.DataFrame, runs: list[dict]) -> pd.DataFrame:
    """The per-frame rows of the datasets whose results folders were all made on one store
    (the same store attributes): only there are two methods' videos the same videos, as the
    means table's paired intervals need."""
    stores: dict[str, set[str]] = {}
    for run in runs:
        attrs = run.get("store_attrs") or {}
        key = json.dumps(attrs, sort_keys=True, default=str)
        stores.setdefault(str(attrs.get("dataset", "")), set()).add(key)
    one = [d for d, keys in stores.items() if len(keys) == 1]
    if not len(per_frame):
        return per_frame
    return per_frame[per_frame["dataset"].isin(one)]


def write_leaderboards(
    results_dirs: list[Path],
    out: Path,
    recordings: Sequence[Path] = (),
    executor: Executor | None = None,
    note: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write every table and plot of the given results folders under ``out``.

    Args:
        results_dirs: results folders (``ppfbench evaluate --out``); one method on one dataset
            may come from one folder only. A folder with only summary.csv is read as
            :data:`OPTIONAL` says.
        out: the leaderboard folder (made if missing; files in it are replaced).
        recordings: ``.rrd`` files to link from the index (see :func:`link_recordings`).
        executor: draws the plots (``None``: in this process).
        note: told, in one sentence each, what a folder without per_frame.parquet lacks.

    Returns:
        The written files: tables (.md, .csv, .html each), plots, then index.md.

    Raises:
        ValueError: no folder given, a folder that is not a results folder (or a file of it
            that cannot be read), a method on a dataset given twice, or an ``out`` that cannot
            be a folder.
    """
    if not results_dirs:
        raise ValueError("no results folder was given.")
    named = [str(Location.of(d)) for d in results_dirs]
    twice = sorted({d for d in named if named.count(d) > 1})
    if twice:
        raise ValueError(f"{', '.join(twice)} is given twice.")
    out = Path(out)
    problem = report_folder_problem(out, results_dirs)
    if problem:
        raise ValueError(problem)
    read = [read_results(d) for d in results_dirs]
    for r in read:
        split = (r.run.get("config") or {}).get("split", "test")
        if split != "test":
            raise ValueError(
                f"{r.folder} holds {split}-split results, and the leaderboards set test-split "
                "results beside the paper's (ppfbench compare compares any two runs)."
            )
    for r in read:
        if note is not None and "per_frame.parquet" in r.absent:
            note(f"{r.folder} has no per_frame.parquet: its methods get no plots or intervals")
    summary, per_frame, runs = combine(read)
    shown = [shown_run(r) for r in runs]
    tables = build_tables(summary, load_reported())
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for table in tables:
        written += write_table(table, shown, out)
    paired = _one_store_rows(per_frame, runs)
    means = means_markdown(summary, load_reported(), paired)
    (out / MEANS).write_text(means, encoding="utf-8")
    written.append(out / MEANS)
    (out / VERSUS).write_text(versus_markdown(summary, per_frame=paired), encoding="utf-8")
    written.append(out / VERSUS)
    plots = write_plots(per_frame, out / "plots", executor)
    index = out / INDEX
    index.write_text(index_markdown(tables, plots, shown, out, recordings), encoding="utf-8")
    return written + plots + [index]
