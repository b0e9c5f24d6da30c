"""The checkpoints' report: curve slopes, rows from manifests, and `ppfbench checkpoints`."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from ppf_tracker.checkpoint import CHECKPOINT_DIR
from ppf_tracker.checkpoint_report import curve_slope, folder_manifests, manifest_rows
from ppfbench.cli import app

runner = CliRunner()


def test_curve_slope_is_the_line_through_the_last_quarter():
    # 10 degrees until step 3000, then falling by 0.5 degrees per 1000 steps
    curve = [{"step": s, "rotation_error_deg": 10.0} for s in (1000, 2000, 3000)]
    curve += [{"step": s, "rotation_error_deg": 10 - 0.5 * (s - 3000) / 1000} for s in (3500, 4000)]
    assert curve_slope(curve, "rotation_error_deg") == pytest.approx(-0.5)
    # over the whole curve the flat start weighs in
    assert -0.5 < curve_slope(curve, "rotation_error_deg", last_share=1.0) < 0
    assert curve_slope(curve[:1], "rotation_error_deg") is None
    assert curve_slope(curve, "centre_error_m") is None  # not recorded


def test_rows_of_the_committed_manifests_are_their_figures():
    manifest = folder_manifests(CHECKPOINT_DIR)
    rows = manifest_rows(manifest)
    assert [r["network"] for r in rows] == sorted(manifest)
    assert {r["network"].split("/")[0] for r in rows} == {
        "pm_videos",
        "reart_videos",
        "robotarm_videos",
    }
    for row in rows:
        entry = manifest[row["network"]]
        assert row["steps"] == entry["steps"]
        assert row["rotation_error_deg"] == entry["validation"]["rotation_error_deg"]
        assert row["mask_accuracy"] == entry["validation"]["mask_accuracy"]
        assert row["met"] == entry["targets_met"]  # the training run's own verdict


def test_a_network_without_validation_figures_meets_no_target():
    (row,) = manifest_rows({"pm_videos/laptop": {"steps": 10, "curve": []}})
    assert row["met"] == {
        "rotation_error_deg": False,
        "centre_error_m": False,
        "mask_accuracy": False,
    }
    assert row["rotation_error_deg"] is None and row["rotation_per_1000_steps"] is None


def test_checkpoints_command(tmp_path):
    result = runner.invoke(app, ["checkpoints"])
    assert result.exit_code == 0, result.output
    assert "robotarm_videos/panda" in result.output and "pm_videos/laptop" in result.output
    result = runner.invoke(app, ["checkpoints", "--checkpoints", str(tmp_path)])
    assert result.exit_code == 2
    assert "no manifest.json" in result.output and "Traceback" not in result.output
    folder = tmp_path / "reart_videos"
    folder.mkdir()
    entry = {"steps": 500, "schedule_steps": 1000, "train_seconds": 120.0, "curve": []}
    entry["validation"] = {"rotation_error_deg": 1.5, "centre_error_m": 0.02, "mask_accuracy": 0.97}
    (folder / "manifest.json").write_text(json.dumps({"reart_videos/box": entry}))
    result = runner.invoke(app, ["checkpoints", "--checkpoints", str(tmp_path)])
    assert result.exit_code == 0, result.output
    (line,) = [x for x in result.output.splitlines() if x.startswith("reart_videos/box")]
    assert "500/1000" in line and "2.00" in line  # centre in cm
    assert line.endswith("rotation_error_deg, mask_accuracy (of 3)")


def test_checkpoints_command_refuses_a_broken_manifest_in_one_sentence(tmp_path):
    folder = tmp_path / "pm_videos"
    folder.mkdir()
    (folder / "manifest.json").write_text("{not json")
    result = runner.invoke(app, ["checkpoints", "--checkpoints", str(tmp_path)])
    assert result.exit_code == 2
    assert "is not JSON" in result.output and "Traceback" not in result.output
    (folder / "manifest.json").write_text(json.dumps({"pm_videos/laptop": 3}))
    result = runner.invoke(app, ["checkpoints", "--checkpoints", str(tmp_path)])
    assert result.exit_code == 2
    assert "pm_videos/laptop is not a manifest entry" in result.output
