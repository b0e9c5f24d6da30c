"""Bootstrap intervals of the means table (leaderboards/uncertainty.py)."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

from leaderboards.uncertainty import mean_intervals


def _per_frame(shift: float = 1.0) -> pd.DataFrame:
    """Two categories (laptop: parts 0 and 1, 6 videos; drawer: part 0, 4 videos) of 5 frames
    per video; method "b" is method "a" plus ``shift`` degrees and cm on every frame."""
    rng = np.random.default_rng(3)
    rows = []
    for category, parts, videos in (("laptop", (0, 1), 6), ("drawer", (0,), 4)):
        for v in range(videos):
            hard = 5.0 * v  # videos differ a lot: the unpaired intervals are wide
            for part in parts:
                for frame in range(5):
                    rot = hard + rng.random()
                    trans = 0.01 * (hard + rng.random())
                    for method, extra in (("a", 0.0), ("b", shift)):
                        rows.append(
                            {
                                "dataset": "pm_videos",
                                "method": method,
                                "category": category,
                                "video": f"{category}-{v:04d}",
                                "part": part,
                                "frame": frame,
                                "rot_err_deg": rot + extra,
                                "trans_err_m": trans + extra / 100,
                            }
                        )
    return pd.DataFrame(rows)


def test_the_measured_mean_is_the_means_tables_and_the_paired_difference_is_exact() -> None:
    per_frame = _per_frame()
    out = mean_intervals(per_frame, reference="a").set_index("method")
    cells = per_frame[per_frame["method"] == "a"].groupby(["category", "part"])
    assert out.loc["a", "rot_err_deg"] == pytest.approx(cells["rot_err_deg"].mean().mean())
    assert out.loc["a", "trans_err_m"] == pytest.approx(100 * cells["trans_err_m"].mean().mean())
    for name in ("rot_err_deg", "trans_err_m"):
        a = out.loc["a"]
        assert a[f"{name}_low"] < a[name] < a[f"{name}_high"]
        assert a[f"{name}_high"] - a[f"{name}_low"] > 5.0  # the videos differ by 5 a step
        # "b" is "a" plus 1 on every frame: every draw's difference is 1, so the paired
        # interval has no width, however wide each method's own interval is
        b = out.loc["b"]
        assert b[f"{name}_diff"] == pytest.approx(1.0)
        assert b[f"{name}_diff_low"] == pytest.approx(1.0)
        assert b[f"{name}_diff_high"] == pytest.approx(1.0)
        assert a[f"{name}_diff"] == 0.0


def test_a_nan_error_counts_in_neither_the_sum_nor_the_frames() -> None:
    per_frame = _per_frame()
    per_frame.loc[per_frame.index[::7], "rot_err_deg"] = np.nan
    out = mean_intervals(per_frame, reference="a").set_index("method")
    cells = per_frame[per_frame["method"] == "a"].groupby(["category", "part"])
    assert out.loc["a", "rot_err_deg"] == pytest.approx(cells["rot_err_deg"].mean().mean())


def test_the_draws_are_the_same_on_every_run_and_a_noisy_difference_holds_zero() -> None:
    per_frame = _per_frame(shift=0.0)
    noise = np.random.default_rng(5).normal(0.0, 1.0, size=len(per_frame))
    per_frame.loc[per_frame["method"] == "b", "rot_err_deg"] += noise[per_frame["method"] == "b"]
    first = mean_intervals(per_frame, reference="a")
    pd.testing.assert_frame_equal(first, mean_intervals(per_frame, reference="a"))
    b = first.set_index("method").loc["b"]
    assert b["rot_err_deg_diff_low"] < 0.0 < b["rot_err_deg_diff_high"]
    assert np.isnan(mean_intervals(per_frame, reference=None)["rot_err_deg_diff"]).all()


def test_the_means_table_shows_the_intervals_and_the_differences() -> None:
    from leaderboards.means import means_markdown

    per_frame = _per_frame()
    per_frame["method"] = per_frame["method"].map({"a": "ppf-tracker", "b": "icp"})
    cells = per_frame.groupby(["method", "category", "part"], sort=False)
    summary = cells[["rot_err_deg", "trans_err_m"]].mean().reset_index()
    summary = summary.assign(
        dataset="pm_videos", privileged=False, acc_5deg5cm=0.5, lost_any_share=0.0,
        n_failed=0, n_videos=5, median_ms=10.0,
    )  # fmt: skip
    reported = pd.DataFrame(columns=["table", "method", "variant", "rot_err_deg", "trans_err_m"])
    plain = means_markdown(summary, reported)
    text = means_markdown(summary, reported, per_frame)
    assert "Δ rotation" not in plain and "| Δ rotation (deg) | Δ translation (cm) |" in text
    icp = next(line for line in text.splitlines() if line.startswith("| icp |"))
    assert "+1.00 (+1.00, +1.00) | +1.00 (+1.00, +1.00) |" in icp
    ours = next(line for line in text.splitlines() if line.startswith("| ppf-tracker |"))
    assert ours.count("(") == 2 and "| – | – |" in ours  # its intervals; no difference to itself


def test_only_datasets_measured_on_one_store_get_paired_intervals() -> None:
    """Two results folders of one dataset made on stores of different seeds hold different
    videos under the same ids: that dataset's rows are left out of the intervals."""
    from leaderboards.build import _one_store_rows

    per_frame = pd.concat(
        [_per_frame().assign(dataset="pm_videos"), _per_frame().assign(dataset="reart_videos")]
    )
    runs = [
        {"store_attrs": {"dataset": "pm_videos", "seed": 0}},
        {"store_attrs": {"dataset": "pm_videos", "seed": 0}},
        {"store_attrs": {"dataset": "reart_videos", "seed": 0}},
        {"store_attrs": {"dataset": "reart_videos", "seed": 1}},
    ]
    kept = _one_store_rows(per_frame, runs)
    assert set(kept["dataset"]) == {"pm_videos"}
    assert len(kept) == (per_frame["dataset"] == "pm_videos").sum()


def test_compare_puts_two_runs_of_one_store_side_by_side_and_refuses_two_stores(
    tiny_store, tmp_path
) -> None:
    """``ppfbench compare``: real evaluate runs of one store at one stride; a folder whose
    run.json names another store, a run at another stride, a folder named twice on one side,
    or one without run.json or per_frame.parquet is refused in one sentence, exit status 2."""
    import json
    import shutil

    from typer.testing import CliRunner

    from ppfbench.cli import app

    runner = CliRunner()
    folders = {}
    for name, methods, stride in (("a", "static,icp", 1), ("b", "icp,static", 1), ("s2", "icp", 2)):
        out = tmp_path / name
        args = ["evaluate", "--data", str(tiny_store), "--methods", methods, "--out", str(out)]
        result = runner.invoke(app, [*args, "--frame-stride", str(stride), "--workers", "1"])
        assert result.exit_code == 0, result.output
        folders[name] = str(out)
    result = runner.invoke(app, ["compare", folders["a"], folders["b"]])
    assert result.exit_code == 0, result.output
    lines = {line.split(" | ")[1]: line for line in result.output.splitlines() if "| " in line}
    assert {"static", "icp"} <= set(lines)
    assert " -> " in lines["icp"] and "(" in lines["icp"]

    def refused(*args: str) -> str:
        result = runner.invoke(app, ["compare", *args])
        assert result.exit_code == 2, result.output
        assert result.output.count("\n") == 1 and "Traceback" not in result.output
        return result.output

    other = tmp_path / "other"
    shutil.copytree(folders["b"], other)
    run = json.loads((other / "run.json").read_text())
    run["store_attrs"]["seed"] = run["store_attrs"].get("seed", 0) + 1
    (other / "run.json").write_text(json.dumps(run))
    assert "different stores" in refused(folders["a"], str(other))
    assert "not in both folders: x" in refused(folders["a"], folders["b"], "--methods", "x")
    assert refused(folders["a"], folders["s2"]) == (
        f"error: {folders['a']} and {folders['s2']} differ in frame stride (1 and 2): a paired "
        "comparison needs the same videos and frames.\n"
    )
    twice = f"{folders['a']},{folders['a']}"
    assert f"{folders['a']} is given twice before" in refused(twice, f"{folders['b']},{other}")
    (other / "run.json").unlink()
    assert f"{other} has no run.json, which a comparison needs" in refused(folders["a"], str(other))
    shutil.copytree(folders["b"], tmp_path / "c")
    (tmp_path / "c" / "per_frame.parquet").unlink()
    said = refused(folders["a"], str(tmp_path / "c"))
    assert f"{tmp_path / 'c'} has no per_frame.parquet, which a comparison needs" in said


def test_versus_icp_counts_the_categories_below_beyond_chance() -> None:
    """icp is ppf plus 1 on every frame of the laptop, and ppf plus noise on the drawer: the
    laptop's paired differences are exactly -1 (beyond chance), the drawer's hold 0."""
    from leaderboards.versus import versus_markdown

    per_frame = _per_frame(shift=1.0)
    per_frame["method"] = per_frame["method"].map({"a": "ppf", "b": "icp"})
    drawer_icp = (per_frame["category"] == "drawer") & (per_frame["method"] == "icp")
    noise = np.random.default_rng(1).normal(0.0, 2.0, size=int(drawer_icp.sum()))
    per_frame.loc[drawer_icp, "rot_err_deg"] = (
        per_frame.loc[(per_frame["category"] == "drawer") & (per_frame["method"] == "ppf"),
                      "rot_err_deg"].to_numpy() + noise
    )  # fmt: skip
    cells = per_frame.groupby(["method", "category", "part"], sort=False)
    summary = cells[["rot_err_deg", "trans_err_m"]].mean().reset_index()
    summary = summary.assign(dataset="pm_videos", privileged=False, lost_any_share=0.0)
    text = versus_markdown(summary, per_frame=per_frame)
    count = next(line for line in text.splitlines() if line.startswith("| ppf | "))
    assert count.split(" | ")[4] == "1 of 2"  # in both, beyond chance: the laptop only
    laptop = next(line for line in text.splitlines() if line.startswith("| ppf | laptop |"))
    assert "-1.00 (-1.00, -1.00) | -1.00 (-1.00, -1.00) |" in laptop
    assert "beyond chance" not in versus_markdown(summary)  # no per-frame rows: no intervals


def test_evaluate_settings_reach_ppf_tracker_and_compare_reads_the_change(
    tiny_store, tmp_path
) -> None:
    """``evaluate --settings``: PPF-Tracker tracks the same videos with a setting changed (the
    results folder records it), ``compare`` puts the two runs side by side; a bad setting, or a
    run without a PPF-Tracker row, is one sentence and exit status 2 before anything runs."""
    import json

    from typer.testing import CliRunner

    from ppfbench.cli import app

    runner = CliRunner()
    base = ["evaluate", "--data", str(tiny_store), "--methods", "ppf-tracker", "--workers", "1"]
    out = {}
    for name, extra in (
        ("default", []),
        ("changed", ["--settings", "velocity=0,refine.iterations=1"]),
    ):
        out[name] = tmp_path / name
        result = runner.invoke(app, [*base, "--out", str(out[name]), *extra])
        assert result.exit_code == 0, result.output
    config = json.loads((out["changed"] / "config.json").read_text())
    settings = config["method_options"]["ppf-tracker"]["settings"]
    assert settings == {"velocity": 0, "refine.iterations": 1}
    a = pd.read_parquet(out["default"] / "per_frame.parquet")
    b = pd.read_parquet(out["changed"] / "per_frame.parquet")
    assert not np.allclose(a["rot_err_deg"], b["rot_err_deg"])  # the setting was used
    result = runner.invoke(app, ["compare", str(out["default"]), str(out["changed"])])
    assert result.exit_code == 0 and "| ppf-tracker |" in result.output, result.output

    for bad, said in (
        ("refine.iteration=1", "no PPF-Tracker setting 'refine.iteration'"),
        ("refine.iterations=1.5", "takes a whole number"),
        ("velocity", "is not NAME=VALUE"),
        ("velocity=0.5,velocity=0.7", "velocity is given twice"),
    ):
        result = runner.invoke(app, [*base, "--out", str(tmp_path / "x"), "--settings", bad])
        assert result.exit_code == 2 and said in result.output, result.output
        assert "Traceback" not in result.output and not (tmp_path / "x").exists()
    icp = ["evaluate", "--data", str(tiny_store), "--methods", "icp", "--out", str(tmp_path / "y")]
    result = runner.invoke(app, [*icp, "--settings", "velocity=0"])
    assert result.exit_code == 2 and "takes PPF-Tracker settings" in result.output


def test_compare_pools_pairs_of_stores_and_keeps_their_videos_apart() -> None:
    """Two stores whose videos share ids: pooled, the same id in two stores is two videos."""
    from leaderboards.build import Results
    from leaderboards.compare import CompareError, compare_results

    def folder(method: str, seed: int, shift: float) -> Results:
        rows = _per_frame(shift=shift)
        rows = rows[rows["method"] == "b"].assign(method=method, lost=False)
        run = {"store_attrs": {"dataset": "pm_videos", "seed": seed}}
        return Results(folder=f"{method}-{seed}", summary=pd.DataFrame(), per_frame=rows, run=run)

    before = [folder("ppf", 0, 0.0), folder("ppf", 1, 0.0)]
    after = [folder("ppf", 0, 1.0), folder("ppf", 1, 1.0)]
    table = compare_results(before, after).set_index("method")
    assert table.loc["ppf", "videos"] == 2 * 10  # 10 videos per store, ids alike
    assert table.loc["ppf", "rot_diff"] == pytest.approx(1.0)
    assert table.loc["ppf", "rot_diff_low"] == pytest.approx(1.0)
    with pytest.raises(CompareError, match="different stores"):
        compare_results(before, after[::-1])
    with pytest.raises(CompareError, match="one after for each"):
        compare_results(before, after[:1])


def test_compare_refuses_pairs_of_other_videos_or_frames_and_no_method_in_common() -> None:
    """A pair must score the same videos and frames (split, stride, categories, as run.json
    records them; a key an older record lacks counts as its default), share a method, and a
    folder is pooled once."""
    from leaderboards.build import Results
    from leaderboards.compare import CompareError, compare_results

    rows = _per_frame().assign(lost=False)

    def folder(name: str, method: str = "a", **config) -> Results:
        run = {"store_attrs": {"dataset": "pm_videos", "seed": 0}, "config": config}
        mine = rows[rows["method"] == "a"].assign(method=method)
        return Results(folder=name, summary=pd.DataFrame(), per_frame=mine, run=run)

    old = Results(folder="old", summary=pd.DataFrame(), per_frame=folder("x").per_frame,
                  run={"store_attrs": {"dataset": "pm_videos", "seed": 0}})  # fmt: skip
    assert len(compare_results(old, folder("new", split="test", frame_stride=1, categories=[])))
    for config, said in (
        ({"frame_stride": 4}, "differ in frame stride (1 and 4)"),
        ({"split": "train"}, "differ in split (test and train)"),
        ({"categories": ["laptop"]}, "differ in categories (all and laptop)"),
    ):
        with pytest.raises(CompareError, match=re.escape(f"old and new {said}: a paired")):
            compare_results(old, folder("new", **config))
    with pytest.raises(CompareError, match="^no method is in both old and new.$"):
        compare_results(old, folder("new", method="b"))
    with pytest.raises(CompareError, match="^old is given twice before"):
        compare_results([old, old], [folder("new"), folder("newer")])
    bare = Results(folder="bare", summary=pd.DataFrame(), per_frame=pd.DataFrame(), run={},
                   absent=("per_frame.parquet", "run.json"))  # fmt: skip
    with pytest.raises(CompareError, match="^bare has no run.json and no per_frame.parquet"):
        compare_results(old, bare)


def test_compare_by_category_gives_each_category_its_own_paired_difference() -> None:
    """``--by-category``: the dataset's row as without it, then one row per category, each
    with its own videos; only the drawer changed, by 1 degree on every frame."""
    from leaderboards.build import Results
    from leaderboards.compare import compare_markdown, compare_results

    rows = _per_frame(shift=1.0)
    was = rows[rows["method"] == "a"].assign(method="ppf", lost=False).reset_index(drop=True)
    now = rows[rows["method"] == "b"].assign(method="ppf", lost=False).reset_index(drop=True)
    laptop = now["category"] == "laptop"
    now.loc[laptop, ["rot_err_deg", "trans_err_m"]] = was.loc[
        laptop, ["rot_err_deg", "trans_err_m"]
    ].values
    run = {"store_attrs": {"dataset": "pm_videos", "seed": 0}}
    before = Results(folder="before", summary=pd.DataFrame(), per_frame=was, run=run)
    after = Results(folder="after", summary=pd.DataFrame(), per_frame=now, run=run)

    plain = compare_results(before, after)
    table = compare_results(before, after, by_category=True).set_index("category")
    assert list(table.index) == ["all", "drawer", "laptop"]
    pd.testing.assert_series_equal(
        table.loc["all"].drop("videos"), plain.set_index("category").loc["all"].drop("videos")
    )
    assert table.loc["all", "rot_diff"] == pytest.approx(1.0 / 3)  # 1 of 3 category-parts moved
    assert table.loc["drawer", "rot_diff"] == pytest.approx(1.0)
    assert table.loc["drawer", "rot_diff_low"] == pytest.approx(1.0)
    assert table.loc["laptop", "rot_diff"] == pytest.approx(0.0)
    assert (table.loc["drawer", "videos"], table.loc["laptop", "videos"]) == (4, 6)
    text = compare_markdown(table.reset_index(), "before", "after")
    assert "| dataset | category | method |" in text and "| pm_videos | drawer | ppf |" in text
    assert "| category |" not in compare_markdown(plain, "before", "after")
