"""Write the leaderboards of one or more results folders: tables, plots and an index.

``write_leaderboards([RESULTS, ...], OUT)`` reads each folder's summary.csv, per_frame.parquet and
run.json (docs/RESULTS.md), concatenates them and writes

```
OUT/index.md                        links to everything below
OUT/<table>.md|.csv|.html           table1, table2 (pm_videos), table3 (reart_videos),
                                    table4 (robotarm_videos): whichever datasets are present
OUT/plots/<kind>_<dataset>.png      drift, errors, accuracy
```

Table 2 is written whenever pm_videos is present, with the paper's ablation rows even when no
ablation method was measured; its note lists the settings not measured here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from harness.results_io import read_csv, read_json, read_parquet
from infra.storage import Location
from leaderboards.plots import write_plots
from leaderboards.reported import load_reported
from leaderboards.tables import LeaderboardTable, build_tables, run_dataset, write_table


@dataclass(frozen=True)
class Results:
    """One results folder, read.

    Attributes:
        folder: its path.
        summary: summary.csv.
        per_frame: per_frame.parquet (empty when absent or when every video failed).
        run: run.json (empty when absent) with ``folder`` added, the path as given.
    """

    folder: Location
    summary: pd.DataFrame
    per_frame: pd.DataFrame
    run: dict


def read_results(folder: str | Path | Location) -> Results:
    """Read a results folder.

    Rows of summary.csv without a dataset (a method whose every video of a category failed)
    get the dataset of the folder's store, from run.json.

    Raises:
        ValueError: the folder has no summary.csv.
    """
    folder = Location.of(folder)
    if not (folder / "summary.csv").is_file():
        raise ValueError(f"{folder} is not a results folder: it has no summary.csv.")
    summary = read_csv(folder / "summary.csv")
    pf_path = folder / "per_frame.parquet"
    per_frame = read_parquet(pf_path) if pf_path.is_file() else pd.DataFrame()
    run_path = folder / "run.json"
    run = read_json(run_path) if run_path.is_file() else {}
    run["folder"] = str(folder)
    dataset = run_dataset(run)
    if dataset and "dataset" in summary:
        blank = summary["dataset"].isna() | (summary["dataset"].astype(str).str.strip() == "")
        summary.loc[blank, "dataset"] = dataset
    return Results(folder=folder, summary=summary, per_frame=per_frame, run=run)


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


def index_markdown(
    tables: Sequence[LeaderboardTable], plots: Sequence[Path], runs: Sequence[dict], out: Path
) -> str:
    """The index page: the results folders used, links to every table and every plot."""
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
    lines += [
        "",
        "Reported rows are the paper's numbers, on the authors' data, which are not public; "
        "measured rows use data generated here. Each table's note says what differs.",
        "",
        "## Plots",
        "",
    ]
    if not plots:
        lines.append("No plot: no per-frame rows.")
    for p in plots:
        rel = Path(p).relative_to(out).as_posix()
        lines += [f"### {Path(p).stem}", "", f"![{Path(p).stem}]({rel})", ""]
    return "\n".join(lines).rstrip() + "\n"


def write_leaderboards(results_dirs: list[Path], out: Path) -> list[Path]:
    """Write every table and plot of the given results folders under ``out``.

    Args:
        results_dirs: results folders (``ppfbench evaluate --out``); one method on one dataset
            may come from one folder only.
        out: the leaderboard folder (made if missing; files in it are replaced).

    Returns:
        The written files: tables (.md, .csv, .html each), plots, then index.md.

    Raises:
        ValueError: no folder given, a folder that is not a results folder, or a method on a
            dataset given twice.
    """
    if not results_dirs:
        raise ValueError("no results folder was given.")
    out = Path(out)
    summary, per_frame, runs = combine([read_results(d) for d in results_dirs])
    tables = build_tables(summary, load_reported())
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for table in tables:
        written += write_table(table, runs, out)
    plots = write_plots(per_frame, out / "plots")
    index = out / "index.md"
    index.write_text(index_markdown(tables, plots, runs, out), encoding="utf-8")
    return written + plots + [index]
