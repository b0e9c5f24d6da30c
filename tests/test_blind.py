"""Blind evaluation: an observations-only export holds no ground truth, and predictions made on
it are scored exactly as ``evaluate`` scores the same answers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import zarr
from typer.testing import CliRunner

from ppfbench.cli import app


def _hold_predictions(export, pred_dir, method="held"):
    """What a method run elsewhere would write: its initial state held (static's answers)."""
    root = zarr.open_group(str(export), mode="r")
    for vid in root.attrs["videos"]:
        init = root[f"videos/{vid}/init"]
        t = root[f"videos/{vid}"].attrs["n_frames"]
        poses = np.broadcast_to(init["poses"][:], (t, *init["poses"].shape)).copy()
        extents = np.broadcast_to(init["extents"][:], (t, *init["extents"].shape)).copy()
        (pred_dir / method).mkdir(parents=True, exist_ok=True)
        np.savez(
            pred_dir / method / f"{vid}.npz", frames=np.arange(t), poses=poses, extents=extents
        )
    return root


def test_an_export_holds_no_ground_truth_and_its_predictions_score_as_evaluate(
    tiny_store, tmp_path
):
    runner = CliRunner()
    export = tmp_path / "blind.zarr"
    res = runner.invoke(app, ["export", "--data", str(tiny_store), "--out", str(export)])
    assert res.exit_code == 0, res.output
    root = _hold_predictions(export, tmp_path / "pred")
    names = [p.relative_to(export).parts for p in export.rglob("*")]
    assert names and not any("gt" in n for n in names)
    assert not {"config", "seed", "splits"} & set(root.attrs)
    for vid in root.attrs["videos"]:
        assert "axis_directions" in root[f"videos/{vid}/init"]
        joint = root[f"videos/{vid}"].attrs["joints"][0]
        assert set(joint) == {"name", "type", "parent", "child"}
    # a broken prediction: the video fails from that frame, held and lost
    vid = root.attrs["videos"][0]
    broken = dict(np.load(tmp_path / "pred" / "held" / f"{vid}.npz"))
    broken["poses"][3, 0, 0, 3] = np.nan
    (tmp_path / "pred" / "broken").mkdir()
    np.savez(tmp_path / "pred" / "broken" / f"{vid}.npz", **broken)
    res = runner.invoke(
        app,
        ["score", "--data", str(tiny_store), "--predictions", str(tmp_path / "pred")]
        + ["--out", str(tmp_path / "scored")],
    )
    assert res.exit_code == 0, res.output
    res = runner.invoke(
        app,
        [
            "evaluate",
            "--data",
            str(tiny_store),
            "--methods",
            "static",
            "--out",
            str(tmp_path / "e"),
        ],
    )
    assert res.exit_code == 0, res.output
    blind = pd.read_csv(tmp_path / "scored" / "summary.csv")
    static = pd.read_csv(tmp_path / "e" / "summary.csv").set_index(["category", "part"])
    held = blind[blind["method"] == "held"].set_index(["category", "part"])
    np.testing.assert_allclose(held["rot_err_deg"], static["rot_err_deg"], atol=1e-9)
    np.testing.assert_allclose(held["iou_3d_pct"], static["iou_3d_pct"], atol=1e-9)
    assert held["median_ms"].isna().all()  # no time for predictions made elsewhere
    failures = pd.read_csv(tmp_path / "scored" / "failures.csv")
    reasons = dict(
        zip(failures["method"] + "|" + failures["video"], failures["reason"], strict=True)
    )
    assert "NaN" in reasons[f"broken|{vid}"]
    assert all(
        "no prediction file" in r
        for k, r in reasons.items()
        if k.startswith("broken|") and vid not in k
    )
    board = runner.invoke(
        app, ["leaderboard", str(tmp_path / "scored"), "--out", str(tmp_path / "b")]
    )
    assert board.exit_code == 0, board.output


def test_score_checks_the_request_before_writing_and_fails_an_unreadable_prediction(
    tiny_store, tmp_path
):
    """A bad stride or split is one sentence, exit status 2, and no results folder (or lock)
    left; a prediction file cut short or not an npz at all fails its video, as a NaN does."""
    runner = CliRunner()
    export = tmp_path / "blind.zarr"
    res = runner.invoke(app, ["export", "--data", str(tiny_store), "--out", str(export)])
    assert res.exit_code == 0, res.output
    root = _hold_predictions(export, tmp_path / "pred")
    out = tmp_path / "scored"
    base = ["score", "--data", str(tiny_store), "--predictions", str(tmp_path / "pred")]
    for extra, said in (
        (["--frame-stride", "0"], "--frame-stride must be at least 1"),
        (["--split", "tset"], "unknown split 'tset'; known: train, test"),
    ):
        res = runner.invoke(app, [*base, "--out", str(out), *extra])
        assert res.exit_code == 2 and said in res.output, res.output
        assert res.output.count("\n") == 1 and "Traceback" not in res.output
        assert not out.exists() and not list(tmp_path.glob("scored*"))
    strided = runner.invoke(app, [*base, "--out", str(tmp_path / "st2"), "--frame-stride", "2"])
    assert strided.exit_code == 0, strided.output  # predictions of every frame, scored at 2:
    assert "note: every video of held failed (the first: " in strided.output  # all fail, said
    (tmp_path / "pred" / ".hidden").mkdir()  # not a method: skipped
    (tmp_path / "pred" / "a,b").mkdir()
    res = runner.invoke(app, [*base, "--out", str(out)])
    assert res.exit_code == 2 and "a,b: a method folder's name may hold no comma" in res.output
    (tmp_path / "pred" / "a,b").rmdir()
    missing = ["score", "--data", str(tiny_store), "--predictions", str(tmp_path / "none")]
    res = runner.invoke(app, [*missing, "--out", str(out)])
    assert res.exit_code == 2 and "the predictions folder" in res.output, res.output
    assert "does not exist" in res.output and not out.exists()

    cut, text = root.attrs["videos"][:2]
    held = tmp_path / "pred" / "held"
    whole = (held / f"{cut}.npz").read_bytes()
    (held / f"{cut}.npz").write_bytes(whole[: len(whole) // 2])
    (held / f"{text}.npz").write_text("not an npz")
    res = runner.invoke(app, [*base, "--out", str(out)])
    assert res.exit_code == 0, res.output
    failures = pd.read_csv(out / "failures.csv").set_index("video")["reason"]
    assert failures[cut] == f"{cut}.npz is not a readable npz file"
    assert failures[text] == f"{text}.npz is not a readable npz file"
    assert len(failures) == 2  # the other videos' predictions are scored as they are
