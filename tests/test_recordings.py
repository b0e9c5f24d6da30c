"""``ppfbench inspect``'s Rerun recordings: choice of videos, content, and a valid file."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from leaderboards.recordings import (
    inspect,
    record_video,
    record_worst_of_each,
    recording_name,
    select_worst,
    verify_recording,
)

VIDEO = "laptop-0006-00"


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """A results folder of the static method on one 4-frame laptop test video."""
    from datasets.config import SplitPlan, profile_config
    from datasets.generate import generate
    from harness.runner import EvalConfig, evaluate

    base = tmp_path_factory.mktemp("recordings")
    cfg = profile_config(
        "quick",
        categories=("laptop",),
        train=SplitPlan(0, 1, 4),
        test=SplitPlan(1, 1, 4),
        n_points=256,
    )
    generate(cfg, base / "store.zarr")
    out = base / "results"
    evaluate(EvalConfig(store=str(base / "store.zarr"), methods=("static",)), out)
    return out


@pytest.fixture(scope="module")
def recording(results, tmp_path_factory) -> Path:
    return record_video(results, "static", VIDEO, tmp_path_factory.mktemp("rrd"))


def _per_frame(rows: list[tuple[str, str, float]]) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {"method": m, "video": v, "frame": f, "part": p, "rot_err_deg": e}
            for m, v, e in rows
            for f in (1, 2)
            for p in (0, 1)
        ]
    )


def test_select_worst_orders_distinct_videos_by_mean_rotation_error_with_ties_by_name():
    per_frame = _per_frame(
        [
            ("icp", "b", 5.0),
            ("icp", "a", 20.0),
            ("static", "a", 20.0),
            ("static", "c", 1.0),
            ("ppf/kf", "d", float("nan")),
        ]
    )
    # one frame with a large error lifts icp/b's mean above 20
    per_frame.loc[(per_frame.video == "b") & (per_frame.frame == 2), "rot_err_deg"] = 60.0
    # video a once, with its first method by name among the tied worst
    assert select_worst(per_frame, 3) == [("icp", "b"), ("icp", "a"), ("static", "c")]
    assert select_worst(per_frame, 10)[-1] == ("ppf/kf", "d")  # NaN means come last
    assert select_worst(per_frame, 2, method="static") == [("static", "a"), ("static", "c")]
    assert select_worst(per_frame, 0) == []
    assert select_worst(per_frame, 2, method="nobody") == []


def test_recording_is_named_after_method_slug_and_video():
    assert recording_name("ppf-tracker/kf-none", "laptop-0001-00") == (
        "ppf-tracker__kf-none__laptop-0001-00.rrd"
    )


def test_recording_passes_rerun_verify(recording):
    assert recording.name == f"static__{VIDEO}.rrd"
    assert recording.stat().st_size > 0
    rerun = Path(sys.executable).with_name("rerun")
    proc = subprocess.run(
        [str(rerun), "rrd", "verify", str(recording)], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    verify_recording(recording)  # the same check through the module
    assert not [p for p in recording.parent.iterdir() if p.name.startswith(".")]  # no temp left


def test_recording_holds_the_expected_entities_timeline_and_blueprint(recording):
    from rerun.chunk import RrdReader

    reader = RrdReader(recording)
    (entry,) = reader.recordings()
    assert entry.application_id == "ppfbench"
    assert len(reader.blueprints()) == 1
    chunks = reader.stream().to_chunks()
    entities = {c.entity_path for c in chunks}
    expected = {
        "/world",
        "/world/camera",
        "/world/camera/depth",
        "/world/points",
        "/world/gt/base",
        "/world/gt/lid",
        "/world/pred/base",
        "/world/pred/lid",
        "/world/joints/lid_hinge",
        "/errors/rot_deg/base",
        "/errors/rot_deg/lid",
        "/errors/trans_cm/base",
        "/errors/trans_cm/lid",
    }
    assert expected <= entities
    timelines = {name for c in chunks if not c.is_static for name in c.timeline_names}
    assert timelines == {"frame"}
    rows = {
        path: sum(c.num_rows for c in chunks if c.entity_path == path and not c.is_static)
        for path in ("/world/points", "/world/pred/lid", "/errors/rot_deg/lid")
    }
    assert rows == {"/world/points": 4, "/world/pred/lid": 4, "/errors/rot_deg/lid": 3}


def test_inspect_writes_worst_and_one_video(results, tmp_path):
    paths = inspect(results, tmp_path / "worst", worst=5)
    assert [p.name for p in paths] == [f"static__{VIDEO}.rrd"]  # only one pair exists
    paths = inspect(results, tmp_path / "one", video=VIDEO, method="static")
    assert [p.name for p in paths] == [f"static__{VIDEO}.rrd"]


def test_record_worst_of_each_records_the_inspected_methods_present(results, tmp_path):
    # the folder holds static only: the inspected methods (ppf-tracker, icp) are not in it
    assert record_worst_of_each(results, tmp_path / "default", worst=2) == []
    methods = ("ppf-tracker", "icp", "static")
    paths = record_worst_of_each(results, tmp_path / "each", worst=2, methods=methods)
    assert [p.name for p in paths] == [f"static__{VIDEO}.rrd"]
    verify_recording(paths[0])
    assert record_worst_of_each(results, tmp_path / "none", methods=("icp",)) == []
    with pytest.raises(ValueError, match="at least 1"):
        record_worst_of_each(results, tmp_path, worst=0)
    with pytest.raises(ValueError, match="not a results folder"):
        record_worst_of_each(tmp_path, tmp_path / "out")


def test_inspect_refuses_unknown_video_method_and_folder(results, tmp_path):
    with pytest.raises(ValueError, match="unknown video"):
        inspect(results, tmp_path, video="toaster-0000-00")
    with pytest.raises(ValueError, match="unknown method"):
        inspect(results, tmp_path, method="nope")
    with pytest.raises(ValueError, match="not a results folder"):
        inspect(tmp_path, tmp_path / "out")
    with pytest.raises(ValueError, match="at least 1"):
        inspect(results, tmp_path, worst=0)
    assert not list(tmp_path.glob("*.rrd"))


def test_recordings_are_never_written_into_the_store_or_a_results_folder(results):
    store = results.parent / "store.zarr"
    for out, said in [
        (store / "videos", "lies inside the ppfbench store"),
        (results / "rrd", "lies inside the results folder"),
    ]:
        with pytest.raises(ValueError, match=f"the output {out} {said}"):
            inspect(results, out, video=VIDEO, method="static")
        assert not list(out.glob("*.rrd")) and not (results / "rrd").exists()


def test_verify_recording_raises_on_a_broken_file(tmp_path):
    broken = tmp_path / "broken.rrd"
    broken.write_bytes(b"not an rrd file at all" * 10)
    with pytest.raises(RuntimeError, match="rerun rrd verify failed"):
        verify_recording(broken)
