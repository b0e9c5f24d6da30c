"""The command line: exit codes, one-sentence errors, no tracebacks for a user's mistake."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
from typer.testing import CliRunner

from ppfbench.cli import app

runner = CliRunner()


def test_validate_and_info_on_a_valid_store(tiny_store):
    result = runner.invoke(app, ["validate", str(tiny_store)])
    assert result.exit_code == 0, result.output
    assert "valid ppfbench store" in result.output
    result = runner.invoke(app, ["info", str(tiny_store)])
    assert result.exit_code == 0, result.output
    for word in (
        "laptop",
        "drawer",
        "train",
        "test",
        "body, drawer_0, drawer_1, drawer_2",
        "on disk",
    ):
        assert word in result.output


def test_validate_rejects_a_non_store_with_exit_2(tmp_path):
    result = runner.invoke(app, ["validate", str(tmp_path)])
    assert result.exit_code == 2
    assert "is not a Zarr store" in result.output
    assert "Traceback" not in result.output


def test_generate_refuses_unknown_category_and_bad_paths(tmp_path):
    out = tmp_path / "x.zarr"
    result = runner.invoke(
        app, ["generate", "pm-videos", "--out", str(out), "--categories", "toaster"]
    )
    assert result.exit_code == 2 and "unknown category 'toaster'" in result.output
    result = runner.invoke(app, ["generate", "pm-videos", "--out", str(out), "--profile", "huge"])
    assert result.exit_code == 2 and "unknown profile 'huge'" in result.output
    result = runner.invoke(
        app,
        [
            "generate",
            "pm-videos",
            "--out",
            str(out),
            "--partnet-root",
            str(tmp_path),
            "--category",
            "laptop",
            "--ids",
            "42",
        ],
    )
    assert result.exit_code == 2 and "has no mobility.urdf" in result.output
    for empty in ("", " , "):
        result = runner.invoke(
            app, ["generate", "pm-videos", "--out", str(out), "--categories", empty]
        )
        assert result.exit_code == 2 and "names no category" in result.output
    for wrong in (["--category", "laptop"], ["--ids", "42"]):  # a --partnet-root option alone
        result = runner.invoke(app, ["generate", "pm-videos", "--out", str(out), *wrong])
        assert result.exit_code == 2 and "give --partnet-root too" in result.output
    assert not out.exists()


def test_console_script_exits_2_with_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "ppfbench.cli", "validate", str(tmp_path / "none.zarr")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "does not exist" in proc.stderr


def test_a_url_no_filesystem_can_open_is_one_line():
    url = "nosuchprotocol://x.zarr"  # a protocol fsspec does not know (s3:// without s3fs alike)
    proc = subprocess.run(
        [sys.executable, "-m", "ppfbench.cli", "validate", url],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and f"cannot open {url}" in proc.stderr


def test_an_empty_path_option_is_one_line_not_the_working_directory(tmp_path):
    for args in (["leaderboard", str(tmp_path), "--out", ""], ["validate", "x", "--data="]):
        proc = subprocess.run(
            [sys.executable, "-m", "ppfbench.cli", *args],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=tmp_path,
        )
        assert proc.returncode == 2 and "is empty; give a path" in proc.stderr, proc.stderr
    assert not list(tmp_path.iterdir())


def test_evaluate_one_category_with_that_category_s_checkpoint_alone(tiny_store, tmp_path):
    import shutil

    from ppf_tracker.checkpoint import CHECKPOINT_DIR

    own = tmp_path / "ckpts" / "pm_videos"
    own.mkdir(parents=True)
    shutil.copy(CHECKPOINT_DIR / "pm_videos" / "laptop.pt", own / "laptop.pt")
    base = ["evaluate", "--data", str(tiny_store), "--methods", "ppf-tracker", "--workers", "1"]
    base += ["--checkpoints", str(tmp_path / "ckpts")]
    result = runner.invoke(app, [*base, "--out", str(tmp_path / "all")])
    assert result.exit_code == 2 and "drawer" in result.output  # no drawer checkpoint there
    assert not (tmp_path / "all").exists()
    out = tmp_path / "laptop"
    result = runner.invoke(app, [*base, "--out", str(out), "--categories", "laptop, laptop"])
    assert result.exit_code == 0, result.output
    run = json.loads((out / "run.json").read_text())
    assert run["config"]["categories"] == ["laptop"]
    assert set(pd.read_parquet(out / "per_frame.parquet")["category"]) == {"laptop"}
    result = runner.invoke(app, [*base, "--out", str(out), "--categories", "chair"])
    assert result.exit_code == 2 and "has no chair videos" in result.output
    result = runner.invoke(app, [*base, "--out", str(tmp_path / "none"), "--categories", ","])
    assert result.exit_code == 2 and "names no category" in result.output


def test_an_out_that_is_a_file_is_refused_by_every_command_that_writes_a_folder(
    tiny_store, tmp_path
):
    results = tmp_path / "res"
    args = ["evaluate", "--data", str(tiny_store), "--methods", "static", "--workers", "1"]
    result = runner.invoke(app, [*args, "--out", str(results)])
    assert result.exit_code == 0, result.output
    (tmp_path / "pred" / "held").mkdir(parents=True)
    taken = tmp_path / "notes.txt"
    taken.write_text("mine\n")
    for command in (
        ["score", "--data", str(tiny_store), "--predictions", str(tmp_path / "pred")],
        ["leaderboard", str(results)],
        ["inspect", str(results)],
        args,
    ):
        result = runner.invoke(app, [*command, "--out", str(taken)])
        assert result.exit_code == 2, (command[0], result.output)
        assert result.output == f"error: {taken} exists and is not a directory\n"
        result = runner.invoke(app, [*command, "--out", str(taken / "sub")])
        assert result.exit_code == 2, (command[0], result.output)
        assert f"{taken} is not a directory" in result.output and "Traceback" not in result.output
    assert taken.read_text() == "mine\n" and sorted(tmp_path.iterdir()) == [
        taken,
        tmp_path / "pred",
        results,
    ]
