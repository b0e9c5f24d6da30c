"""``make bench``'s configurations and its PPF-Tracker-to-icp ratios (no timing here)."""

from __future__ import annotations

import pytest

from datasets.config import DATASETS, profile_config
from datasets.generate import plan_jobs
from ppfbench.bench import _generation_config, speed_ratios


@pytest.mark.parametrize("dataset", DATASETS)
def test_generation_config_has_four_train_videos_of_each_category(dataset, tmp_path):
    for category in profile_config("quick", dataset).categories:
        _, jobs = plan_jobs(_generation_config(dataset, category, 4, 7), tmp_path / "b.zarr")
        assert len(jobs) == 4
        assert {j.category for j in jobs} == {category}
        assert {j.split for j in jobs} == {"train"}
        assert {j.n_frames for j in jobs} == {7}
        assert len({j.video_id for j in jobs}) == 4


def test_speed_ratios_against_icp_of_the_same_run():
    rows = [
        {
            "method": "icp",
            "categories": {
                "laptop": {"median_ms": 20.0, "p95_ms": 30.0},
                "dishwasher": {"median_ms": 20.0, "p95_ms": 30.0},
                "eyeglasses": {"median_ms": 30.0, "p95_ms": 40.0},
            },
        },
        {
            "method": "ppf-tracker",
            "categories": {
                "laptop": {"median_ms": 50.0, "p95_ms": 60.0},
                "dishwasher": {"median_ms": 36.0, "p95_ms": 40.0},
                "eyeglasses": {"median_ms": 55.0, "p95_ms": 60.0},
                "drawer": {"median_ms": 150.0, "p95_ms": 170.0},
            },
        },
    ]
    out = {r["category"]: r for r in speed_ratios(rows)}
    assert out["laptop"]["ratio_to_icp"] == 2.5
    assert out["laptop"]["target_ms"] == 70.0
    assert out["laptop"]["goal_ms"] == 35.0  # two parts: half the paper's figure
    assert out["laptop"]["meets_goal"] is False  # 2.5 x icp
    assert out["dishwasher"]["meets_goal"] is False  # 1.8 x icp, but 36 ms > 35
    assert out["eyeglasses"]["goal_ms"] is None  # three parts: the ratio alone
    assert out["eyeglasses"]["meets_goal"] is True  # 1.83 x icp
    assert out["drawer"]["ratio_to_icp"] is None  # icp has no drawer in this run
    assert out["drawer"]["meets_goal"] is None
    assert out["drawer"]["target_ms"] == 160.0
    assert speed_ratios(rows[:1]) == []


def test_ppf_tracker_stage_times_cover_each_frame_within_its_step(tiny_store, capsys):
    from datasets.store import open_store
    from harness.episode import run_episode
    from ppf_tracker.stage_clock import STAGES
    from ppfbench.bench import print_stage_profile
    from trackers.methods import make_tracker

    store = open_store(tiny_store)
    video = store.videos(split="test", category="laptop")[0]
    tracker = make_tracker("ppf-tracker")
    result = run_episode(tracker, store, video.video_id)
    frames = tracker.stage_frames
    assert len(frames) == video.n_frames - 1 and all(tuple(f) == STAGES for f in frames)
    for f, ns in zip(frames, result.step_ns[1:], strict=True):
        assert 0 < sum(f.values()) <= ns / 1e6  # the stages run inside the step
        assert f["encoder"] > 0 and f["refinement"] > 0
    rows = [
        {
            "method": "ppf-tracker",
            "stage_median_ms": {
                "laptop": {**frames[0], "sum_of_medians": 1.0, "median_total": 2.0}
            },
        }
    ]
    print_stage_profile(rows)
    out = capsys.readouterr().out
    assert "measured total" in out and "icp_align" in out


def test_generation_stage_times_cover_each_frame_and_change_nothing(tmp_path, capsys):
    import numpy as np

    from datasets.generate import generate
    from datasets.store import open_store
    from datasets.video import FRAME_STAGES, draw_video, object_of, video_rng
    from infra.stage_clock import StageClock
    from ppfbench.bench import print_generation_stages

    cfg = _generation_config("reart_videos", "stapler", 1, 5)  # with sensor noise
    out = tmp_path / "s.zarr"
    generate(cfg, out)
    job = plan_jobs(cfg, out, render_threads=1)[1][0]
    obj, kin = object_of(job, cfg)
    clock = StageClock(FRAME_STAGES)
    rng = video_rng(cfg.seed, job.category, job.instance_id, job.video_index, 0)
    _, obs, _ = draw_video(job, cfg, obj, kin, rng, clock)
    assert len(clock.frames) == 5
    assert all(
        f["render"] > 0 and f["sensor_noise"] > 0 and f["sampling"] > 0 for f in clock.frames
    )
    written = open_store(out).read(job.video_id, "obs/points")
    assert np.array_equal(obs["points"], written)  # the clock changes no result
    row = {**dict.fromkeys((*FRAME_STAGES, "loading", "setup", "writing"), 1.0)}
    row["sum_of_medians"] = 6.0
    print_generation_stages({"reart_videos/stapler": {**row, "measured_per_frame": 4.0}})
    out = capsys.readouterr().out
    assert "reart_videos/stapler" in out and "noise" in out and "measured" in out


def test_peak_memory_of_a_spawned_process_is_its_own():
    """A method's process reports its own peak, not the bench's (which it was forked from)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ppfbench.bench import _peak_rss_mib

    ballast = bytearray(300 * 2**20)
    ballast[::4096] = b"\1" * len(ballast[::4096])  # touch every page: resident
    parent = _peak_rss_mib()
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        child = pool.submit(_peak_rss_mib).result()
    del ballast
    assert parent > 300
    assert 0 < child < parent - 250
