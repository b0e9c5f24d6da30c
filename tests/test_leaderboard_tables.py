"""Leaderboard tables, notes, writers and plots, from small hand-made results folders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from leaderboards.build import write_leaderboards
from leaderboards.plots import accuracy_curve, drift_curves
from leaderboards.reported import load_reported
from leaderboards.tables import (
    DASH,
    SOURCE_MEASURED,
    SOURCE_REPORTED,
    format_number,
    table1,
    table2,
    table4,
    table_note,
)

ROT = "Rotation error (°)"
TRANS = "Translation error (m)"
IOU = "3D IoU (%)"
PAPER_MS = "Time, paper (ms/frame, RTX 4090)"
HERE_MS = "Time, here (ms/frame, median, our machine)"
FAILED = "Failed videos (n/N)"

MACHINE = {
    "cpu": "Test CPU 9000",
    "cores": 4,
    "memory_gib": 8.0,
    "os": "Linux 6.0",
    "python": "3.11.7",
    "gpu": "none used",
}


def _summary_row(method, privileged, category, part, part_name, rot, trans, iou, **kw) -> dict:
    row = {
        "method": method,
        "privileged": privileged,
        "dataset": "pm_videos",
        "category": category,
        "part": part,
        "part_name": part_name,
        "n_videos": 2,
        "n_failed": 0,
        "n_frames": 4,
        "rot_err_deg": rot,
        "trans_err_m": trans,
        "iou_3d_pct": iou,
        "acc_5deg5cm": 0.5,
        "acc_10deg10cm": 0.75,
        "joint_err": np.nan,
        "joint_unit": "",
        "last_rot_err_deg": rot,
        "last_trans_err_m": trans,
        "drift_rot_deg_per_100": 0.0,
        "drift_trans_m_per_100": 0.0,
        "lost_share": 0.0,
        "lost_any_share": 0.5,
        "median_frames_to_loss": np.nan,
        "median_ms": 12.3,
        "p95_ms": 20.0,
    }
    row.update(kw)
    return row


@pytest.fixture()
def summary() -> pd.DataFrame:
    """Laptop: a privileged method listed first, an honest one with parts in reverse order."""
    rows = [
        _summary_row("oracle", True, "laptop", 0, "base", 0.51, 0.0012, 90.04),
        _summary_row("oracle", True, "laptop", 1, "lid", 0.66, 0.0023, 80.06),
        _summary_row("icp", False, "laptop", 1, "lid", 4.56, 0.0456, np.nan, n_failed=1),
        _summary_row("icp", False, "laptop", 0, "base", 1.23, 0.0123, 45.67, n_failed=1),
    ]
    return pd.DataFrame(rows)


def _per_frame(methods: dict[str, bool]) -> pd.DataFrame:
    rows = []
    for m_i, (method, privileged) in enumerate(methods.items()):
        for video in ("v0", "v1"):
            for frame in (1, 2, 3):
                for part, name in enumerate(("base", "lid")):
                    err = 1.0 + m_i + frame * 0.5 + part
                    rows.append(
                        {
                            "dataset": "pm_videos",
                            "category": "laptop",
                            "instance": video,
                            "video": video,
                            "method": method,
                            "privileged": privileged,
                            "frame": frame,
                            "part": part,
                            "part_name": name,
                            "rot_err_deg": err,
                            "trans_err_m": err / 100.0,
                            "iou_3d_pct": 50.0,
                            "iou_aabb_legacy_pct": 50.0,
                            "joint_err": np.nan if part == 0 else 1.0,
                            "joint_type": "" if part == 0 else "revolute",
                            "step_ms": 10.0,
                            "lost": False,
                        }
                    )
    return pd.DataFrame(rows)


def _run_json(methods: list[str]) -> dict:
    return {
        "config": {"frame_stride": 1, "methods": methods, "split": "test", "store": "/s.zarr"},
        "git_revision": "abc1234",
        "machine": MACHINE,
        "store_attrs": {"dataset": "pm_videos"},
        "threads": {"workers": 2},
    }


@pytest.fixture()
def results_dir(tmp_path: Path, summary: pd.DataFrame) -> Path:
    folder = tmp_path / "results"
    folder.mkdir()
    summary.to_csv(folder / "summary.csv", index=False)
    _per_frame({"oracle": True, "icp": False}).to_parquet(folder / "per_frame.parquet")
    (folder / "failures.csv").write_text("method,video,reason\nicp,v9,boom\n")
    (folder / "run.json").write_text(json.dumps(_run_json(["oracle", "icp"])))
    return folder


@pytest.fixture(scope="module")
def reported() -> pd.DataFrame:
    return load_reported()


def _row(table, category: str, method_label: str) -> pd.Series:
    d = table.display
    hit = d[(d["Category"] == category) & (d["Method"] == method_label)]
    assert len(hit) == 1, f"{method_label} on {category}: {len(hit)} rows"
    return hit.iloc[0]


def test_measured_cells_are_joined_in_part_order(summary, reported):
    t = table1(summary, reported)
    icp = _row(t, "laptop", "icp")
    assert icp["Source"] == SOURCE_MEASURED
    assert icp[ROT] == "1.2, 4.6"
    assert icp[TRANS] == "0.012, 0.046"
    assert icp[IOU] == f"45.7, {DASH}"
    assert icp["5°5cm accuracy (%)"] == "50.0, 50.0"
    assert icp["Lost, any part (% of videos)"] == "50"
    assert icp[FAILED] == "1/2"
    assert icp[HERE_MS] == "12"
    assert icp[PAPER_MS] == DASH


def test_reported_rows_carry_the_papers_values(summary, reported):
    t = table1(summary, reported)
    ppf = _row(t, "laptop", "PPF-Tracker — reported (paper)")
    assert ppf["Source"] == SOURCE_REPORTED
    assert ppf[ROT] == "3.7, 4.5"
    assert ppf[TRANS] == "0.043, 0.055"
    assert ppf[IOU] == "68.5, 49.6"
    assert ppf[PAPER_MS] == "70"
    assert ppf[HERE_MS] == DASH and ppf[FAILED] == DASH
    drawer = _row(t, "drawer", "A-NCSH — reported (paper)")
    assert drawer[ROT] == "8.6, 9.8, 11.5, 8.5"
    # every paper category appears, even those without measured rows
    assert list(dict.fromkeys(t.display["Category"])) == [
        "laptop", "eyeglasses", "dishwasher", "scissors", "drawer",
    ]  # fmt: skip


def test_reported_and_measured_rows_are_never_mixed(summary, reported):
    t = table1(summary, reported)
    assert set(t.display["Source"]) == {SOURCE_REPORTED, SOURCE_MEASURED}
    for _, rows in t.display.groupby("Category", sort=False):
        sources = rows["Source"].tolist()
        n_reported = sources.count(SOURCE_REPORTED)
        assert sources[:n_reported] == [SOURCE_REPORTED] * n_reported
        assert SOURCE_REPORTED not in sources[n_reported:]
    reported_labels = t.display.loc[t.display["Source"] == SOURCE_REPORTED, "Method"]
    assert reported_labels.str.endswith("— reported (paper)").all()
    cells = t.cells
    assert set(cells.loc[cells["source"] == SOURCE_REPORTED, "block"]) == {"reported"}
    assert cells["value"].dtype == float
    icp_rot = cells[(cells["method"] == "icp") & (cells["metric"] == "rot_err_deg")]
    assert icp_rot.sort_values("part")["value"].tolist() == [1.23, 4.56]
    assert icp_rot.sort_values("part")["part_name"].tolist() == ["base", "lid"]


def test_privileged_method_gets_a_dagger_and_its_own_block(summary, reported):
    t = table1(summary, reported)
    laptop = t.display[t.display["Category"] == "laptop"]["Method"].tolist()
    assert "oracle†" in laptop and "oracle" not in laptop
    assert laptop[-2:] == ["icp", "oracle†"]
    blocks = t.cells[t.cells["category"] == "laptop"].drop_duplicates("row")["block"].tolist()
    assert blocks == ["reported"] * 5 + ["measured", "measured, privileged"]


def test_note_names_machine_gpu_assumption_and_provenance(summary, reported):
    t = table1(summary, reported)
    run = _run_json(["oracle", "icp"]) | {"folder": "results"}
    note = table_note(t, [run])
    for text in ("Test CPU 9000", "RTX 4090", "†", "abc1234", "not public", "assumption"):
        assert text in note
    assert "ppfbench evaluate" in note and "--methods oracle,icp" in note
    assert "laptop: base, lid" in note


def test_table2_works_with_any_subset_of_ablations(reported):
    rows = [
        _summary_row("ppf-tracker/kf-none", False, "dishwasher", k, n, 9.0 + k, 0.1, 50.0)
        for k, n in enumerate(("body", "door"))
    ]
    t = table2(pd.DataFrame(rows), reported)
    d = t.display
    assert (d["Source"] == SOURCE_REPORTED).sum() == 5
    measured = d[d["Source"] == SOURCE_MEASURED]
    assert measured["Method"].tolist() == ["ppf-tracker/kf-none"]
    assert measured["Setting"].tolist() == ["none"]
    assert measured[ROT].tolist() == ["9.0, 10.0"]
    off = d[(d["Setting"] == "off") & (d["Source"] == SOURCE_REPORTED)]
    assert off[ROT].tolist() == ["8.6, 9.1"]
    assert any("ppf-tracker/no-kin" in n for n in t.notes)
    empty = table2(pd.DataFrame(rows).iloc[0:0], reported)
    assert (empty.display["Source"] == SOURCE_REPORTED).all() and len(empty.display) == 5


def test_table4_has_seven_parts_from_the_paper(reported):
    t = table4(pd.DataFrame(columns=["dataset", "category", "method"]), reported)
    assert t.display[ROT].tolist() == ["0.08, 0.75, 2.26, 9.73, 13.55, 17.80, 19.43"]
    assert t.display[TRANS].tolist() == ["0.002, 0.016, 0.022, 0.068, 0.070, 0.127, 0.155"]


def test_time_format_keeps_small_and_large_values_readable():
    assert format_number(0.000641, None) == "0.00064"
    assert format_number(50.44, None) == "50"
    assert format_number(1670.0, None) == "1670"
    assert format_number(float("nan"), 1) == DASH


def test_accuracy_curve_and_drift_quartiles():
    share = accuracy_curve(np.array([1.0, 3.0, 30.0]), np.array([0.01, 0.001, 0.0]), [0, 2, 5])
    assert share.tolist() == pytest.approx([0.0, 1 / 3, 2 / 3])
    curves = drift_curves(_per_frame({"icp": False}))
    first = curves[curves["frame"] == 1].iloc[0]
    assert first["rot_err_deg_median"] == pytest.approx(2.0)
    assert first["trans_cm_q25"] == pytest.approx(1.5)


def test_write_leaderboards_writes_tables_plots_and_index(results_dir, tmp_path):
    out = tmp_path / "lb"
    paths = write_leaderboards([results_dir], out)
    names = {p.relative_to(out).as_posix() for p in paths}
    for stem in ("table1", "table2"):
        assert {f"{stem}.md", f"{stem}.csv", f"{stem}.html"} <= names
    md = (out / "table1.md").read_text(encoding="utf-8")
    assert md.startswith("# Table 1") and "| PPF-Tracker — reported (paper) |" in md
    assert "Test CPU 9000" in md and "RTX 4090" in md
    cells = pd.read_csv(out / "table1.csv")
    assert pd.api.types.is_float_dtype(cells["value"])
    html = (out / "table1.html").read_text(encoding="utf-8")
    assert "<table" in html and "Test CPU 9000" in html and "icp" in html
    pngs = [p for p in paths if p.suffix == ".png"]
    assert {p.name for p in pngs} == {
        "drift_pm_videos.png", "errors_pm_videos.png", "accuracy_pm_videos.png",
    }  # fmt: skip
    for png in pngs:
        assert png.parent == out / "plots"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 1000
    index = (out / "index.md").read_text(encoding="utf-8")
    assert "(table1.md)" in index and "(plots/drift_pm_videos.png)" in index


def test_a_folder_without_summary_is_not_a_results_folder(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="not a results folder"):
        write_leaderboards([tmp_path / "empty"], tmp_path / "lb")


def test_the_same_method_from_two_folders_is_refused(results_dir, tmp_path):
    twin = tmp_path / "twin"
    twin.mkdir()
    (twin / "summary.csv").write_text((results_dir / "summary.csv").read_text())
    with pytest.raises(ValueError, match="two results folders"):
        write_leaderboards([results_dir, twin], tmp_path / "lb")


def test_a_method_that_failed_every_video_still_gets_a_row(results_dir, tmp_path):
    summary = pd.read_csv(results_dir / "summary.csv")
    failed = summary[summary["method"] == "icp"].copy()
    failed["method"] = "broken"
    failed["dataset"] = ""  # summary.csv leaves it empty when a cell has no frames
    failed["n_failed"] = 2
    for col in ("rot_err_deg", "trans_err_m", "iou_3d_pct", "acc_5deg5cm", "median_ms"):
        failed[col] = np.nan
    pd.concat([summary, failed]).to_csv(results_dir / "summary.csv", index=False)
    write_leaderboards([results_dir], tmp_path / "lb")
    md = (tmp_path / "lb" / "table1.md").read_text(encoding="utf-8")
    row = next(line for line in md.splitlines() if line.startswith("| broken |"))
    assert "| 2/2 |" in row and f"| {DASH} |" in row
