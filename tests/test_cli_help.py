"""What a newcomer meets: every --help, --version, info on a store, inspect's viewer command."""

from __future__ import annotations

import shutil
import sys
from importlib.metadata import version
from pathlib import Path

import pytest
import typer
import zarr
from typer.testing import CliRunner

from ppfbench import cli
from ppfbench.cli import app

runner = CliRunner()
WIDE = {"COLUMNS": "200", "TERMINAL_WIDTH": "200"}


def _flat(text: str) -> str:
    """Help text without the panels' box characters, whitespace collapsed."""
    for ch in "│╭╮╰╯─":
        text = text.replace(ch, " ")
    return " ".join(text.split())


def _command_paths(command, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    paths = [prefix]
    if isinstance(command, typer.core.TyperGroup):
        for name, sub in command.commands.items():
            paths += _command_paths(sub, (*prefix, name))
    return paths


COMMANDS = _command_paths(typer.main.get_command(app))


def test_every_command_is_listed():
    names = {" ".join(p) for p in COMMANDS}
    for name in ("", "info", "bench", "inspect", "generate pm-videos", "import reart", "train"):
        assert name in names


@pytest.mark.parametrize("path", COMMANDS, ids=lambda p: " ".join(p) or "ppfbench")
def test_help_shows_flags_as_flags(path):
    result = runner.invoke(app, [*path, "--help"], env=WIDE)
    assert result.exit_code == 0, result.output
    assert "<bool>" not in result.output
    assert "--no-" not in result.output  # flags are single: --overwrite, not --no-overwrite
    text = _flat(result.output)
    assert "--help Show this message and exit." in text
    if path in {("generate", "pm-videos"), ("evaluate",), ("import", "reart")}:
        assert "--overwrite Replace an existing" in text
    if path == ("reproduce",):
        assert "--retrain Train every" in text
        assert "(default reports/PROFILE)" in text  # where reproduce writes them
    if path == ("train",):
        assert "--resume Train on from" in text


def test_command_list_gives_one_line_each():
    result = runner.invoke(app, ["--help"], env=WIDE)
    lines = [line for line in result.output.splitlines() if line.startswith("│ ")]
    listed = {line.split()[1] for line in lines if len(line.split()) > 2}
    for name in ("info", "bench", "methods", "train", "reproduce", "inspect"):
        assert name in listed
    # a command's short help is one line at this width: no line holds only a continuation
    continuation = [line for line in lines if line.startswith("│" + " " * 14)]
    assert not continuation, continuation


def test_bench_help_names_everything_it_measures():
    text = _flat(runner.invoke(app, ["bench", "--help"], env=WIDE).output)
    for words in (
        "generation",
        "Metrics",
        "ms per step and peak memory",
        "ratio to icp",
        "local pool (1 and 2 workers)",
        "Ray cluster",
        "bench.json",
    ):
        assert words in text, words


def test_bench_refuses_bad_sizes_before_measuring(tmp_path):
    for args in (["--frames", "1"], ["--workers", "0"]):
        result = runner.invoke(app, ["bench", "--out", str(tmp_path / "b"), *args])
        assert result.exit_code == 2, result.output
        assert "must be at least" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "b").exists()


def test_version_prints_the_installed_version():
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0, result.output
    assert result.output.strip() == f"ppfbench {version('ppfbench')}"


def test_info_explains_its_columns(tiny_store):
    result = runner.invoke(app, ["info", str(tiny_store)])
    assert result.exit_code == 0, result.output
    assert "complete: 4 of 4 videos written" in result.output
    header = next(line for line in result.output.splitlines() if line.startswith("category"))
    assert header.split() == "category split instances videos frames in split parts".split()
    assert "split size" not in result.output
    assert "instances: instances with videos written in this store" in result.output
    assert "in split: the category's instances that its fixed instance split" in result.output
    # laptop: 50 procedural instances, 40 train and 10 test; one of each has a video here
    rows = [line.split() for line in result.output.splitlines() if line.startswith("laptop")]
    assert [r[1:6] for r in rows] == [["train", "1", "1", "6", "40"], ["test", "1", "1", "6", "10"]]


def test_info_on_an_interrupted_store_says_what_is_missing(tmp_path, tiny_store):
    store = tmp_path / "cut.zarr"
    shutil.copytree(tiny_store, store)
    victims = sorted(p.name for p in (store / "videos").iterdir() if p.is_dir())[:1]
    for name in victims:  # the interrupted generate never renamed this video into videos/
        shutil.rmtree(store / "videos" / name)
    zarr.open_group(str(store), mode="r+").attrs["complete"] = False
    result = runner.invoke(app, ["info", str(store)])
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    assert "INCOMPLETE: 3 of 4 videos written, 1 missing" in result.output
    assert "run the same generate command again" in result.output
    total = next(line for line in result.output.splitlines() if line.startswith("total"))
    assert total.split()[2] == "3"  # videos counted: the written ones
    # validate still refuses it, with one sentence
    result = runner.invoke(app, ["validate", str(store)])
    assert result.exit_code == 2 and "incomplete" in result.output


def test_info_on_a_complete_store_missing_a_video_refuses_with_one_sentence(tmp_path, tiny_store):
    store = tmp_path / "broken.zarr"
    shutil.copytree(tiny_store, store)
    victim = sorted(p for p in (store / "videos").iterdir() if p.is_dir())[0]
    shutil.rmtree(victim)
    result = runner.invoke(app, ["info", str(store)])
    assert result.exit_code == 2
    assert "planned but missing" in result.output and "Traceback" not in result.output


def test_inspect_names_the_rerun_viewer_that_exists(tmp_path, monkeypatch):
    bin_dir = tmp_path / ".venv" / "bin"
    bin_dir.mkdir(parents=True)
    (bin_dir / "rerun").write_text("#!/bin/sh\n")
    monkeypatch.setattr(sys, "executable", str(bin_dir / "python"))
    monkeypatch.chdir(tmp_path)
    recording = Path("rec") / "laptop one.rrd"
    assert cli._rerun_command(recording) == ".venv/bin/rerun 'rec/laptop one.rrd'"
    elsewhere = tmp_path / "work"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the environment is not under the working directory
    assert cli._rerun_command(recording) == f"{bin_dir / 'rerun'} 'rec/laptop one.rrd'"
    (bin_dir / "rerun").unlink()
    assert cli._rerun_command(recording) == "rerun 'rec/laptop one.rrd'"


def test_results_md_documents_every_file_and_key_evaluate_writes(tmp_path, tiny_store):
    import json

    import numpy as np
    import pandas as pd

    result = runner.invoke(
        app,
        [
            "evaluate",
            "--data",
            str(tiny_store),
            "--methods",
            "static",
            "--workers",
            "1",
            "--out",
            str(tmp_path / "r"),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "config.json" in result.output and "videos/" in result.output
    doc = (Path(__file__).parents[1] / "docs" / "RESULTS.md").read_text()
    out = tmp_path / "r"
    for path in out.rglob("*"):
        if path.is_file():
            parts = path.relative_to(out).parts
            name = parts[0] if len(parts) == 1 else f"videos/<method_slug>/<video>{path.suffix}"
            assert f"RESULTS/{name}" in doc, name
    config = json.loads((out / "config.json").read_text())
    assert config == json.loads((out / "run.json").read_text())["config"]
    for key in config:
        assert f"| {key} |" in doc, key
    one = sorted((out / "videos" / "static").glob("*.npz"))[0]
    for key in np.load(one):
        assert f"| {key} |" in doc, key
    for key in json.loads(one.with_suffix(".json").read_text()):
        assert f'"{key}"' in doc, key
    rows = pd.read_parquet(one.with_suffix(".parquet"))
    assert list(rows.columns) == list(pd.read_parquet(out / "per_frame.parquet").columns)
