"""A built table written as Markdown (sections and the note), CSV (the long form) and HTML."""

from __future__ import annotations

import html
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from harness.results_io import write_csv
from leaderboards.assembly import LeaderboardTable
from leaderboards.formatting import DASH
from leaderboards.notes import note_lines, table_note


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
