"""Leaderboard tables, notes, writers and plots, from small hand-made results folders."""

from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from leaderboards.build import link_recordings, write_leaderboards
from leaderboards.formatting import DASH, format_number, format_sample
from leaderboards.notes import table_note
from leaderboards.paths import shown_command, shown_path
from leaderboards.plot_layout import figure_size
from leaderboards.plot_styles import coinciding_methods, method_styles
from leaderboards.plots import (
    ERRORS,
    accuracy_curve,
    accuracy_figure,
    drift_curves,
    drift_figure,
    error_distributions_figure,
)
from leaderboards.protocol_effect import protocol_effect
from leaderboards.reported import load_reported
from leaderboards.rows import SOURCE_MEASURED, SOURCE_REPORTED
from leaderboards.tables import table1, table2, table4
from leaderboards.worst_videos import inspected_methods, worst_of_each
from trackers.methods import METHODS, MethodSpec

ROT = "Rotation error (°)"
TRANS = "Translation error (cm)"
IOU = "3D IoU (%)"
PAPER_MS = "Time, paper (ms/frame, RTX 4090)"
HERE_MS = "Time, here (ms/frame, median, our machine)"
FAILED = "Failed videos (n/N)"
SAMPLE = "Sample (videos × scored frames/video)"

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
    assert icp[TRANS] == "1.2, 4.6"  # cm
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
    assert ppf[TRANS] == "4.3, 5.5"  # the paper's metres, shown in cm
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
    assert t.display[TRANS].tolist() == ["0.2, 1.6, 2.2, 6.8, 7.0, 12.7, 15.5"]
    assert "7 links" in t.title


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


@pytest.mark.parametrize(
    ("name", "content", "said"),
    [
        ("summary.csv", "x,y\n1,2\n", "summary.csv is not a results summary: it has no column"),
        ("summary.csv", "", "summary.csv is not a readable CSV file"),
        ("per_frame.parquet", "PAR1 cut short", "per_frame.parquet is not a readable parquet file"),
        ("run.json", "{'config': 1}", "run.json is not a readable JSON file"),
    ],
)
def test_a_damaged_file_is_named_and_nothing_is_written(results_dir, tmp_path, name, content, said):
    (results_dir / name).write_text(content)
    with pytest.raises(ValueError, match=f"^{re.escape(str(results_dir / said))}"):
        write_leaderboards([results_dir], tmp_path / "lb")
    assert not (tmp_path / "lb").exists()


def test_an_out_that_is_a_file_is_refused_before_anything_is_read(results_dir, tmp_path):
    taken = tmp_path / "taken.md"
    taken.write_text("mine")
    with pytest.raises(ValueError, match="taken.md exists and is not a directory"):
        write_leaderboards([results_dir], taken)
    with pytest.raises(ValueError, match="taken.md is not a directory"):
        write_leaderboards([results_dir], taken / "lb")
    assert taken.read_text() == "mine"


def test_results_of_another_split_than_test_are_refused(results_dir, tmp_path):
    run = json.loads((results_dir / "run.json").read_text())
    run["config"]["split"] = "train"
    (results_dir / "run.json").write_text(json.dumps(run))
    with pytest.raises(ValueError, match="holds train-split results"):
        write_leaderboards([results_dir], tmp_path / "lb")
    assert not (tmp_path / "lb").exists()


def test_a_folder_given_twice_is_refused(results_dir, tmp_path):
    with pytest.raises(ValueError, match="is given twice"):
        write_leaderboards([results_dir, results_dir], tmp_path / "lb")
    assert not (tmp_path / "lb").exists()


def test_tables_are_never_written_into_a_results_folder_or_a_store(results_dir, tmp_path):
    store, other = tmp_path / "s.zarr", tmp_path / "other"
    store.mkdir()
    (store / "zarr.json").write_text(json.dumps({"attributes": {"ppfbench_schema": 2}}))
    other.mkdir()
    (other / "config.json").write_text("{}")  # another run's results folder
    for out, said in [
        (results_dir, "is the results folder"),
        (results_dir / "lb", "lies inside the results folder"),
        (tmp_path, "holds the results folder"),
        (store / "lb", "lies inside the ppfbench store"),
        (other, "is the results folder"),
    ]:
        with pytest.raises(ValueError, match=f"the output {re.escape(str(out))} {said}"):
            write_leaderboards([results_dir], out)
    assert not (results_dir / "lb").exists() and not (store / "lb").exists()
    assert sorted(p.name for p in other.iterdir()) == ["config.json"]


def test_a_folder_without_per_frame_rows_gets_its_table_rows_and_a_note(results_dir, tmp_path):
    """A summary-only folder is read on purpose (its table rows, no plots or intervals), but
    not in silence."""
    (results_dir / "per_frame.parquet").unlink()
    notes: list[str] = []
    written = write_leaderboards([results_dir], tmp_path / "lb", note=notes.append)
    assert notes == [
        f"{results_dir} has no per_frame.parquet: its methods get no plots or intervals"
    ]
    assert tmp_path / "lb" / "table1.md" in written
    assert not [p for p in written if p.suffix == ".png"]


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


# ---------------------------------------------------------------- table 4: 7 vs 8 links

PANDA = [f"panda_link{k}" for k in range(8)]


def _robot_summary() -> pd.DataFrame:
    rows = [
        _summary_row("icp", False, "panda", k, name, 10.0 + k, 0.01 * (k + 1), np.nan)
        | {"dataset": "robotarm_videos"}
        for k, name in enumerate(PANDA)
    ]
    return pd.DataFrame(rows)


def test_table4_lines_the_papers_seven_links_up_with_our_eight(reported):
    t = table4(_robot_summary(), reported)
    assert "7 links" in t.title and "8" in t.title and "(7 parts)" not in t.title
    paper = _row(t, "robot_arm", "PPF-Tracker — reported (paper)")
    ours = _row(t, "robot_arm", "icp")
    for column in (ROT, TRANS):
        assert len(paper[column].split(", ")) == len(ours[column].split(", ")) == 8
    assert paper[ROT] == f"{DASH}, 0.08, 0.75, 2.26, 9.73, 13.55, 17.80, 19.43"
    assert paper[TRANS].startswith(f"{DASH}, 0.2, 1.6")
    # in the long form the paper's values sit under our links 1-7
    rep = t.cells[(t.cells["source"] == SOURCE_REPORTED) & (t.cells["metric"] == "rot_err_deg")]
    assert rep["part"].tolist() == list(range(1, 8))
    assert any("panda_link0" in n and "not in the paper" in n for n in t.notes)


# ---------------------------------------------------------------- sample size


def test_format_sample_says_videos_times_scored_frames():
    assert format_sample(2, 58) == "2 × 29"  # a quick-profile category: 2 videos of 30 frames
    assert format_sample(3, 296) == "3 × 98.7"
    assert format_sample(0, 0) == "0 × 0"
    assert format_sample(float("nan"), 4) == DASH


def test_every_measured_row_and_the_note_state_the_sample(summary, reported):
    t = table1(summary, reported)
    assert _row(t, "laptop", "icp")[SAMPLE] == "1 × 4"  # 2 videos, 1 failed, 4 scored frames
    assert _row(t, "laptop", "oracle†")[SAMPLE] == "2 × 2"
    assert _row(t, "laptop", "PPF-Tracker — reported (paper)")[SAMPLE] == DASH
    note = table_note(t, [])
    assert "Sample size" in note and "laptop: 1 × 4 or 2 × 2" in note
    counts = t.cells[(t.cells["method"] == "icp") & t.cells["metric"].str.startswith("n_")]
    assert dict(zip(counts["metric"], counts["value"], strict=True)) == {
        "n_failed_videos": 1.0, "n_videos": 2.0, "n_ok_videos": 1.0, "n_scored_frames": 4.0,
    }  # fmt: skip


# ---------------------------------------------------------------- units


def test_translation_is_shown_in_cm_in_tables_and_plots_and_kept_in_metres_in_the_csv(
    summary, reported
):
    for build in (table1, table2, table4):
        headers = [c for c in build(summary, reported).display.columns if "Translation" in c]
        assert headers == ["Translation error (cm)"]
    cells = table1(summary, reported).cells
    icp = cells[(cells["method"] == "icp") & (cells["metric"] == "trans_err_m")]
    assert icp.sort_values("part")["value"].tolist() == [0.0123, 0.0456]
    assert set(icp["unit"]) == {"m"}
    assert dict(ERRORS)["trans_cm"] == "translation error (cm)"
    assert "20 cm" in table_note(table1(summary, reported), [])


# ---------------------------------------------------------------- plots


def _robot_per_frame(methods: dict[str, float]) -> pd.DataFrame:
    """One category, 8 parts; each method's errors scaled by its factor."""
    rows = []
    for method, factor in methods.items():
        for video in ("r0", "r1"):
            for frame in range(1, 11):
                for part, name in enumerate(PANDA):
                    err = factor * (1.0 + 0.1 * frame + part)
                    rows.append(
                        {"dataset": "robotarm_videos", "category": "panda", "video": video,
                         "method": method, "privileged": False, "frame": frame, "part": part,
                         "part_name": name, "rot_err_deg": err, "trans_err_m": err / 100.0}
                    )  # fmt: skip
    return pd.DataFrame(rows)


def _inside(fig, artist) -> bool:
    box = artist.get_window_extent(fig.canvas.get_renderer())
    frame = fig.bbox
    return box.x0 >= frame.x0 - 1 and box.x1 <= frame.x1 + 1 and box.y0 >= frame.y0 - 1


def test_a_one_category_dataset_gets_a_wide_figure_with_a_panel_per_part_and_nothing_clipped():
    per_frame = _robot_per_frame({"ppf-tracker/a-long-ablation-name": 1.0, "icp": 2.0})
    for draw in (drift_figure, error_distributions_figure, accuracy_figure):
        fig = draw(per_frame)
        fig.canvas.draw()
        visible = [ax for ax in fig.axes if ax.get_visible()]
        assert len(visible) in (8, 16)  # one panel per link (per error)
        assert fig.get_size_inches()[0] * 100 >= 4 * 340  # 4 columns of panels, was 340 px
        assert _inside(fig, fig._suptitle), draw.__name__
        for legend in fig.legends:
            assert _inside(fig, legend), draw.__name__
        plt.close(fig)
    wide, narrow = figure_size(8, 1, "t"), figure_size(1, 1, "t")
    assert wide[0] > narrow[0]
    assert figure_size(1, 1, "a long title " * 10)[0] > narrow[0]
    assert figure_size(1, 1, "t", ["a-very-long-method-name"] * 4)[0] > narrow[0]


def test_methods_with_identical_errors_are_drawn_once_and_named_together():
    per_frame = _robot_per_frame({"ppf-tracker": 1.0, "ppf-tracker/kf-dynamic": 1.0, "icp": 2.0})
    assert coinciding_methods(per_frame) == {
        "ppf-tracker": ["ppf-tracker", "ppf-tracker/kf-dynamic"],
        "icp": ["icp"],
    }
    styles = method_styles(per_frame)
    assert styles["ppf-tracker"]["label"] == (
        "ppf-tracker = ppf-tracker/kf-dynamic (identical errors)"
    )
    assert styles["ppf-tracker"]["marker"] != styles["icp"]["marker"]
    fig = accuracy_figure(per_frame)
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert labels == ["ppf-tracker = ppf-tracker/kf-dynamic (identical errors)", "icp"]
    lines = [ax.get_lines() for ax in fig.axes if ax.get_visible()]
    assert all(len(panel) == 2 for panel in lines)  # one curve per group, not three
    plt.close(fig)
    different = per_frame.copy()
    different.loc[different["method"] == "icp", "rot_err_deg"] = 1.0
    assert len(coinciding_methods(different)) == 2  # same rotation, other translation: apart


def test_a_long_group_of_identical_methods_leaves_the_box_panels_their_width():
    """Five categories of box plots, one group of two long privileged names: the axis label
    is one name per line, so the layout keeps every panel (a one-line label of 70 characters
    beside each of five panels collapsed them, and matplotlib warned)."""
    import warnings

    frames = []
    for category in ("laptop", "eyeglasses", "dishwasher", "scissors", "drawer"):
        one = _robot_per_frame(
            {"ppf-tracker": 1.0, "ppf-tracker/canonical": 1.5, "ppf-tracker/release": 1.5}
        )
        one["dataset"], one["category"] = "pm_videos", category
        frames.append(one[one["part"] < 2])
    per_frame = pd.concat(frames, ignore_index=True)
    per_frame["privileged"] = per_frame["method"] != "ppf-tracker"
    styles = method_styles(per_frame)
    assert styles["ppf-tracker/canonical"]["tick_label"] == (
        "ppf-tracker/canonical\N{DAGGER}\n= ppf-tracker/release\N{DAGGER}"
    )
    fig = error_distributions_figure(per_frame)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig.canvas.draw()
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == 10
    width = fig.get_size_inches()[0] * fig.dpi
    assert all(ax.get_window_extent().width > 0.08 * width for ax in visible)
    plt.close(fig)


# ---------------------------------------------------------------- recordings in the index


def test_inspected_methods_come_from_the_methods_table_ppf_tracker_first():
    chosen = inspected_methods()
    assert chosen[0] == "ppf-tracker" and "icp" in chosen
    assert all(name in {spec.name for spec in METHODS} for name in chosen)
    assert "ppf-tracker/kf-none" not in chosen and "icp-oracle-seg" not in chosen
    assert "static" not in chosen
    table = (
        MethodSpec("mine", "pkg:Mine", "d", groups=("reproduce", "inspect")),
        MethodSpec("mine/ablation", "pkg:Mine", "d"),
        MethodSpec("theirs", "pkg:Theirs", "d", groups=("inspect",)),
        MethodSpec("timed-only", "pkg:Timed", "d", groups=("bench",)),
    )
    assert inspected_methods(table) == ("mine", "theirs")


def test_worst_of_each_takes_k_videos_per_method_in_the_order_given():
    per_frame = _robot_per_frame({"ppf-tracker": 1.0, "icp": 2.0})
    per_frame.loc[per_frame["video"] == "r1", "rot_err_deg"] *= 3.0
    assert worst_of_each(per_frame, ("ppf-tracker", "absent", "icp"), 1) == [
        ("ppf-tracker", "r1"),
        ("icp", "r1"),
    ]
    assert worst_of_each(per_frame, ("icp",), 5) == [("icp", "r1"), ("icp", "r0")]


def test_the_index_links_recordings_by_relative_paths(results_dir, tmp_path):
    out = tmp_path / "reports" / "quick"
    rrd = tmp_path / "data" / "recordings" / "pm_videos" / "ppf-tracker__laptop-0001-00.rrd"
    rrd.parent.mkdir(parents=True)
    rrd.write_bytes(b"rrd")
    write_leaderboards([results_dir], out, recordings=[rrd])
    index = (out / "index.md").read_text(encoding="utf-8")
    link = "../../data/recordings/pm_videos/ppf-tracker__laptop-0001-00.rrd"
    assert f"[ppf-tracker__laptop-0001-00]({link})" in index
    assert (out / link).resolve() == rrd.resolve()
    # reproduce records after the tables: the index's section is replaced, the rest kept
    write_leaderboards([results_dir], out)
    assert "No recording linked" in (out / "index.md").read_text(encoding="utf-8")
    link_recordings(out, [rrd])
    relinked = (out / "index.md").read_text(encoding="utf-8")
    assert relinked == index and relinked.count("## Recordings") == 1
    with pytest.raises(ValueError, match="not a leaderboard index"):
        link_recordings(tmp_path, [rrd])


# ---------------------------------------------------------------- paths in committed outputs


def test_shown_paths_are_relative_to_the_working_directory_or_just_a_name(tmp_path):
    assert shown_path(tmp_path / "data" / "pm.zarr", cwd=tmp_path) == "data/pm.zarr"
    assert shown_path("/somewhere/else/pm.zarr", cwd=tmp_path) == "pm.zarr"
    assert shown_path("data/pm.zarr", cwd=tmp_path) == "data/pm.zarr"
    assert shown_path("memory://bucket/pm.zarr", cwd=tmp_path) == "memory://bucket/pm.zarr"
    command = f"ppfbench evaluate --data {tmp_path}/d/pm.zarr --out=/elsewhere/res --workers 2"
    assert shown_command(command, cwd=tmp_path) == (
        "ppfbench evaluate --data d/pm.zarr --out=res --workers 2"
    )


def test_written_notes_and_index_hold_no_absolute_path(tmp_path, monkeypatch, summary):
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "data" / "results" / "pm_videos"
    folder.mkdir(parents=True)
    summary.to_csv(folder / "summary.csv", index=False)
    run = _run_json(["oracle", "icp"])
    run["config"]["store"] = str(tmp_path / "data" / "pm_videos.zarr")
    run["command"] = ["ppfbench", "evaluate", "--data", "/elsewhere/stores/pm_videos.zarr"]
    (folder / "run.json").write_text(json.dumps(run))
    twin = tmp_path / "data" / "results" / "rebuilt"
    twin.mkdir()
    other = pd.read_csv(folder / "summary.csv").assign(method=lambda f: f["method"] + "-2")
    other.to_csv(twin / "summary.csv", index=False)
    (twin / "run.json").write_text(json.dumps(_run_json(["oracle-2", "icp-2"])))
    out = tmp_path / "reports"
    write_leaderboards([folder, twin], out)
    for name in ("index.md", "table1.md", "table1.html", "table2.md"):
        text = (out / name).read_text(encoding="utf-8")
        assert str(tmp_path) not in text and "/elsewhere" not in text, name
    note = (out / "table1.md").read_text(encoding="utf-8")
    assert "`data/results/pm_videos`" in note
    assert "--data stores/pm_videos.zarr" not in note and "--data pm_videos.zarr" in note
    assert "--data s.zarr" in note  # the rebuilt command's absolute store: its name only
    assert "`data/results/pm_videos`" in (out / "index.md").read_text(encoding="utf-8")


# ---------------------------------------------------------------- conditions: table 2, protocol

CANONICAL_BLOCK = "measured, privileged, canonical"
RELEASE_BLOCK = "measured, privileged, release"
PAPER_PPF = "PPF-Tracker — reported (paper)"


def _method_rows(method, privileged, category="dishwasher", parts=("body", "door"), rot=5.0):
    return [
        _summary_row(method, privileged, category, k, n, rot + k, 0.01 * (k + 1), 50.0)
        for k, n in enumerate(parts)
    ]


def _conditions_summary(category="dishwasher", parts=("body", "door")) -> pd.DataFrame:
    """Honest ppf-tracker and kf-none; their canonical twins; the release row; ICP with and
    without ground-truth labels; each method's rotation error tells it apart. The privileged
    rows come in another order than the tables' and mixed with the honest ones."""
    methods = [
        ("icp-oracle-seg", True, 4.0),
        ("ppf-tracker/release", True, 1.0),
        ("ppf-tracker/canonical", True, 2.0),
        ("ppf-tracker", False, 5.0),
        ("ppf-tracker/canonical/kf-none", True, 3.0),
        ("ppf-tracker/kf-none", False, 9.0),
        ("icp", False, 7.0),
    ]
    rows = [r for m, p, rot in methods for r in _method_rows(m, p, category, parts, rot)]
    return pd.DataFrame(rows)


def _blocks(table, category: str) -> list[tuple[str, str]]:
    cells = table.cells[table.cells["category"] == category].drop_duplicates("row")
    return list(zip(cells["method"], cells["block"], strict=True))


def test_table2_shows_the_canonical_condition_in_its_own_block_with_a_dagger(reported):
    t = table2(_conditions_summary(), reported)
    d = t.display
    on = d[(d["Study"] == "Kinematic constraints")]
    assert on["Method"].tolist() == [
        PAPER_PPF, PAPER_PPF, "ppf-tracker", "ppf-tracker/canonical†",
    ]  # fmt: skip
    keyframes = d[d["Study"] == "Keyframe selection"]
    assert keyframes["Method"].tolist()[3:] == [
        "ppf-tracker/kf-none", "ppf-tracker", "ppf-tracker/canonical/kf-none†",
        "ppf-tracker/canonical†",
    ]  # fmt: skip
    assert keyframes["Setting"].tolist()[3:] == ["none", "dynamic", "none", "dynamic"]
    assert _row_of(keyframes, "ppf-tracker/canonical/kf-none†")[ROT] == "3.0, 4.0"
    # the long form carries the condition in `block`; privileged rows are marked so
    canonical = t.cells[t.cells["block"] == CANONICAL_BLOCK]
    assert set(canonical["method"]) == {"ppf-tracker/canonical", "ppf-tracker/canonical/kf-none"}
    assert canonical["privileged"].all()
    honest = t.cells[t.cells["block"] == "measured"]
    assert set(honest["method"]) == {"ppf-tracker", "ppf-tracker/kf-none"}
    assert not honest["privileged"].any()
    assert "icp-oracle-seg" not in set(t.cells["method"])  # not an ablation
    (note,) = [n for n in t.notes if n.startswith("† The canonical condition (")]
    assert note.startswith("†") and "ground-truth surface points of each part" in note
    assert "ppf-tracker/canonical, ppf-tracker/canonical/kf-none" in note
    (absent,) = [n for n in t.notes if n.startswith("Not measured here under the canonical")]
    assert "ppf-tracker/canonical/no-kin (kinematic constraints: off)" in absent
    assert "ppf-tracker/canonical/kf-fixed (keyframe selection: fixed)" in absent
    assert "kf-none" not in absent and "kinematic constraints: on" not in absent
    assert "privileged condition" in table_note(t, [])


def _row_of(display: pd.DataFrame, label: str) -> pd.Series:
    hit = display[display["Method"] == label]
    assert len(hit) == 1, f"{label}: {len(hit)} rows"
    return hit.iloc[0]


def test_a_canonical_row_gets_its_dagger_even_when_its_summary_does_not_say_privileged(reported):
    t = table2(pd.DataFrame(_method_rows("ppf-tracker/canonical", False)), reported)
    measured = t.display[t.display["Source"] == SOURCE_MEASURED]
    assert measured["Method"].tolist() == ["ppf-tracker/canonical†"] * 2  # on; dynamic
    assert set(t.cells.loc[t.cells["source"] == SOURCE_MEASURED, "block"]) == {CANONICAL_BLOCK}


def test_table2_without_canonical_results_only_adds_what_is_not_measured(reported):
    honest = pd.DataFrame(_method_rows("ppf-tracker/kf-none", False))
    t = table2(honest, reported)
    assert not t.display["Method"].str.endswith("†").any()
    assert set(t.cells["block"]) == {"reported", "measured"}
    assert not any(n.startswith("† The canonical condition") for n in t.notes)
    (absent,) = [n for n in t.notes if n.startswith("Not measured here under the canonical")]
    for name in (
        "ppf-tracker/canonical/no-kin", "ppf-tracker/canonical (kinematic constraints: on)",
        "ppf-tracker/canonical/kf-none", "ppf-tracker/canonical/kf-fixed",
        "ppf-tracker/canonical/kf-dynamic",
    ):  # fmt: skip
        assert name in absent
    assert "privileged condition" not in table_note(t, [])
    # the honest note is as before, and comes first
    notes = list(t.notes)
    assert notes.index(next(n for n in notes if n.startswith("Not measured here ("))) < (
        notes.index(absent)
    )


def test_the_protocol_effect_table_compares_the_paper_with_each_condition(reported):
    summary = _conditions_summary("laptop", ("base", "lid"))
    t = protocol_effect(summary, reported, "pm_videos")
    assert t.name == "protocol_effect_pm_videos" and "PM-Videos" in t.title
    laptop = t.display[t.display["Category"] == "laptop"]
    assert laptop["Method"].tolist() == [
        PAPER_PPF, "ppf-tracker", "ppf-tracker/canonical†", "ppf-tracker/release†",
        "icp-oracle-seg†",
    ]  # fmt: skip
    assert list(t.display.columns) == [
        "Category", "Method", "Source", ROT, TRANS, "5°5cm accuracy (%)",
        "Lost, any part (% of videos)", FAILED, SAMPLE,
    ]  # fmt: skip
    paper = _row_of(laptop, PAPER_PPF)
    assert paper[ROT] == "3.7, 4.5" and paper[TRANS] == "4.3, 5.5"  # Table 1's laptop row
    assert _row_of(laptop, "ppf-tracker/release†")[ROT] == "1.0, 2.0"
    assert _row_of(laptop, "ppf-tracker/canonical†")[TRANS] == "1.0, 2.0"  # cm
    assert _blocks(t, "laptop") == [
        ("PPF-Tracker", "reported"), ("ppf-tracker", "measured"),
        ("ppf-tracker/canonical", CANONICAL_BLOCK), ("ppf-tracker/release", RELEASE_BLOCK),
        ("icp-oracle-seg", "measured, privileged"),
    ]  # fmt: skip
    notes = "\n".join(t.notes)
    assert "Table 1 PPF-Tracker row" in notes
    assert "Honest condition (ppf-tracker): the tracker gets the protocol's inputs only" in notes
    assert "† Canonical condition (ppf-tracker/canonical)" in notes
    assert "ground-truth surface points of each part in its own frame" in notes
    assert "ground-truth part poses every 15 frames" in notes and "released evaluation" in notes
    # the paper's categories without measured rows show the paper's row only
    assert _blocks(t, "drawer") == [("PPF-Tracker", "reported")]
    (absent,) = [n for n in t.notes if n.startswith("Not measured here")]
    assert "ppf-tracker (not on eyeglasses, dishwasher, scissors, drawer)" in absent
    assert "Timings" not in table_note(t, [])  # no time column here


def test_the_protocol_effect_table_leaves_out_absent_methods_and_says_so(reported):
    only_icp = pd.DataFrame(_method_rows("icp", False, "laptop", ("base", "lid")))
    t = protocol_effect(only_icp, reported, "pm_videos")
    assert (t.display["Source"] == SOURCE_REPORTED).all()
    assert t.display["Category"].tolist() == [
        "laptop", "eyeglasses", "dishwasher", "scissors", "drawer",
    ]  # fmt: skip
    (absent,) = [n for n in t.notes if n.startswith("Not measured here")]
    assert absent.endswith(
        "left out: ppf-tracker; ppf-tracker/canonical; ppf-tracker/release; icp-oracle-seg."
    )
    # another name of the same configuration stands in for ppf-tracker
    alias = pd.DataFrame(_method_rows("ppf-tracker/kf-dynamic", False, "laptop", ("base", "lid")))
    t = protocol_effect(alias, reported, "pm_videos")
    assert _blocks(t, "laptop") == [
        ("PPF-Tracker", "reported"), ("ppf-tracker/kf-dynamic", "measured"),
    ]  # fmt: skip
    assert "ppf-tracker (not on" in next(n for n in t.notes if n.startswith("Not measured"))


def test_the_protocol_effect_table_of_the_robot_lines_up_the_papers_links(reported):
    summary = _conditions_summary("panda", tuple(PANDA)).assign(dataset="robotarm_videos")
    t = protocol_effect(summary, reported, "robotarm_videos")
    assert t.display["Category"].unique().tolist() == ["robot_arm"]
    paper = _row_of(t.display, PAPER_PPF)
    assert paper[ROT] == f"{DASH}, 0.08, 0.75, 2.26, 9.73, 13.55, 17.80, 19.43"
    assert _row_of(t.display, "ppf-tracker/release†")[ROT].startswith("1.00, 2.00")
    assert any("panda_link0" in n and "not in the paper" in n for n in t.notes)
    assert "Table 4 PPF-Tracker row" in "\n".join(t.notes)


def test_other_tables_put_each_privileged_condition_in_a_block_of_its_own(reported):
    t = table1(_conditions_summary("laptop", ("base", "lid")), reported)
    assert [b for _, b in _blocks(t, "laptop")][5:] == [
        "measured", "measured", "measured", CANONICAL_BLOCK, CANONICAL_BLOCK, RELEASE_BLOCK,
        "measured, privileged",
    ]  # fmt: skip
    note = table_note(t, [])
    assert "privileged condition" in note and "release: those and the ground-truth poses" in note


def test_written_leaderboards_hold_a_protocol_effect_table_listed_in_the_index(
    results_dir, tmp_path
):
    summary = pd.read_csv(results_dir / "summary.csv")
    extra = pd.DataFrame(_method_rows("ppf-tracker/canonical", True, "laptop", ("base", "lid")))
    pd.concat([summary, extra]).to_csv(results_dir / "summary.csv", index=False)
    out = tmp_path / "lb"
    names = {p.name for p in write_leaderboards([results_dir], out)}
    assert {f"protocol_effect_pm_videos.{ext}" for ext in ("md", "csv", "html")} <= names
    assert "protocol_effect_reart_videos.md" not in names  # only the datasets present
    index = (out / "index.md").read_text(encoding="utf-8")
    assert "(protocol_effect_pm_videos.md)" in index
    assert index.index("(table2.md)") < index.index("(protocol_effect_pm_videos.md)")
    cells = pd.read_csv(out / "protocol_effect_pm_videos.csv")
    assert set(cells.loc[cells["method"] == "ppf-tracker/canonical", "block"]) == {CANONICAL_BLOCK}
    md = (out / "protocol_effect_pm_videos.md").read_text(encoding="utf-8")
    assert "| ppf-tracker/canonical† |" in md and "Release condition" in md


def test_means_weigh_every_category_part_the_same_and_stand_beside_the_paper(summary, reported):
    from leaderboards.means import means_markdown, method_means, reported_means

    rows = summary.to_dict("records") + [
        _summary_row("icp", False, "drawer", 0, "body", 10.0, 0.1, 1.0, n_videos=6,
                     lost_any_share=1.0, median_ms=30.0),
    ]  # fmt: skip
    means = method_means(pd.DataFrame(rows)).set_index("method")
    assert means.loc["icp", "rot_err_deg"] == pytest.approx((1.23 + 4.56 + 10.0) / 3)
    assert means.loc["icp", "trans_err_cm"] == pytest.approx(100 * (0.0123 + 0.0456 + 0.1) / 3)
    assert means.loc["icp", "lost_any_share"] == pytest.approx((0.5 * 2 + 1.0 * 6) / 8)
    assert means.loc["icp", "n_failed"] == 1 and means.loc["icp", "n_videos"] == 8
    assert means.loc["icp", "median_ms"] == pytest.approx((12.3 + 30.0) / 2)
    assert bool(means.loc["oracle", "privileged"]) and not bool(means.loc["icp", "privileged"])
    paper = reported_means(reported)["pm_videos"]
    ppf = reported[(reported["table"] == "table1") & (reported["method"] == "PPF-Tracker")]
    assert paper["rot_err_deg"] == pytest.approx(ppf["rot_err_deg"].mean())
    text = means_markdown(pd.DataFrame(rows), reported)
    assert "| oracle† | 0.58 |" in text and "| icp | 5.26 |" in text
    assert "| PPF-Tracker, reported (paper) |" in text


def test_each_honest_method_stands_against_icp_category_by_category(summary):
    from leaderboards.versus import versus_baseline, versus_markdown

    rows = summary.to_dict("records") + [
        # laptop: below icp in rotation on both parts, above in translation on the lid
        _summary_row("ppf", False, "laptop", 0, "base", 1.0, 0.010, 50.0, lost_any_share=0.25),
        _summary_row("ppf", False, "laptop", 1, "lid", 2.0, 0.050, 50.0, lost_any_share=0.25),
        # drawer: icp is absent, so it is not compared
        _summary_row("ppf", False, "drawer", 0, "body", 9.0, 0.1, 1.0),
        # another dataset without icp is left out
        _summary_row("ppf", False, "box", 0, "body", 1.0, 0.01, 1.0, dataset="reart_videos"),
    ]  # fmt: skip
    table = versus_baseline(pd.DataFrame(rows))
    assert list(table["method"]) == ["ppf"]  # not the privileged oracle, not icp itself
    r = table.iloc[0]
    assert (r.dataset, r.category, r.n_parts) == ("pm_videos", "laptop", 2)
    assert r.rot_err_deg == pytest.approx(1.5) and r.base_rot_err_deg == pytest.approx(2.895)
    assert r.trans_err_cm == pytest.approx(3.0) and r.base_trans_err_cm == pytest.approx(2.895)
    assert r.below_rot and not r.below_trans
    assert r.parts_below_both == 1  # the base; the lid's 5.0 cm is above icp's 4.56
    assert r.lost_any_share == 0.25 and r.base_lost_any_share == 0.5
    text = versus_markdown(pd.DataFrame(rows))
    assert "| ppf | 1 of 1 | 0 of 1 | 0 of 1 | 1 of 2 |" in text
    icp_rot, icp_trans = f"{r.base_rot_err_deg:.2f}", f"{r.base_trans_err_cm:.2f}"
    assert (
        f"| ppf | laptop | 1.50 (below) | {icp_rot} | 3.00 (**not below**) | {icp_trans} | "
        "0.25 | 0.50 |"
    ) in text
    assert "## reart_videos" not in text
    assert "No dataset holds" in versus_markdown(pd.DataFrame(rows[4:]))


def test_written_leaderboards_hold_the_means_linked_from_the_index(results_dir, tmp_path):
    out = tmp_path / "lb"
    written = write_leaderboards([results_dir], out)
    assert out / "means.md" in written and out / "versus_icp.md" in written
    index = (out / "index.md").read_text(encoding="utf-8")
    assert "(means.md)" in index and "(versus_icp.md)" in index
    assert "## pm_videos" in (out / "means.md").read_text(encoding="utf-8")


def test_the_index_links_the_leaderboards_of_its_subfolders(results_dir, tmp_path):
    out = tmp_path / "lb"
    write_leaderboards([results_dir], out)
    assert "## Other leaderboards" not in (out / "index.md").read_text(encoding="utf-8")
    write_leaderboards([results_dir], out / "stride4")
    write_leaderboards([results_dir], out)
    text = (out / "index.md").read_text(encoding="utf-8")
    assert "- [stride4](stride4/index.md)" in text
    assert "[plots]" not in text  # a folder without an index is not a leaderboard


def test_plots_drawn_by_a_process_pool_are_the_same_files(results_dir, tmp_path):
    # reproduce hands its executor to the leaderboards: the workers draw the same PNGs
    from infra.executors import local_executor

    here = [p for p in write_leaderboards([results_dir], tmp_path / "a") if p.suffix == ".png"]
    pool = local_executor(2)
    try:
        pooled = write_leaderboards([results_dir], tmp_path / "b", executor=pool)
    finally:
        pool.shutdown()
    pooled = [p for p in pooled if p.suffix == ".png"]
    assert here and [p.name for p in here] == [p.name for p in pooled]
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(here, pooled, strict=True))


def test_a_rebuilt_command_names_the_categories_only_where_a_run_chose_some():
    from leaderboards.notes import run_command

    cfg = {"store": "s.zarr", "methods": ["icp"], "split": "train", "frame_stride": 4}
    assert "--categories" not in run_command({"config": {**cfg, "categories": []}})
    rebuilt = run_command({"config": {**cfg, "categories": ["laptop", "drawer"]}})
    assert rebuilt.endswith("--split train --frame-stride 4 --categories laptop,drawer")
