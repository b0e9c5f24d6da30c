"""Training on frames drawn afresh: the draws come from train instances only and are
deterministic, the learning-rate schedule is closed-form, and a run resumes from its checkpoint
with its validation curve, targets and PNG beside it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from datasets.store import open_store
from datasets.training_frames import FrameSource, FrameSourceError
from ppf_tracker.training import (
    TrainConfig,
    TrainingError,
    learning_rate,
    load_training_data,
    state_path,
    targets_met,
    train_category,
    validate_checkpoints,
)

TINY = TrainConfig(
    steps=6,
    batch=2,
    points=128,
    pairs_per_part=32,
    fresh_per_step=1,
    frames_per_draw=2,
    ring_frames=8,
    validation_draws=1,
    validate_every=3,
    warmup_steps=2,
)


def test_draws_are_train_instances_and_deterministic(tiny_store) -> None:
    attrs = open_store(tiny_store).attrs
    train_ids = attrs["splits"]["laptop"]["train"]
    source = FrameSource(attrs, "laptop")
    assert source.instances == sorted(train_ids)
    assert not set(source.instances) & set(attrs["splits"]["laptop"]["test"])
    a, b = source.draw(3, 7, 2), FrameSource(attrs, "laptop").draw(3, 7, 2)
    assert a.instance_id == b.instance_id and a.instance_id in train_ids
    assert np.array_equal(a.points, b.points) and np.array_equal(a.poses, b.poses)
    other = source.draw(3, 8, 2)
    assert not np.array_equal(a.points, other.points)
    assert a.points.shape == (2, 512, 3) and a.poses.shape == (2, 2, 4, 4)
    test_id = attrs["splits"]["laptop"]["test"][0]
    with pytest.raises(FrameSourceError, match="not in the train split"):
        FrameSource(attrs, "laptop", [test_id])
    with pytest.raises(FrameSourceError, match="not made by ppfbench"):
        FrameSource({"dataset": "x"}, "laptop")


def test_learning_rate_warms_up_then_decays_to_five_percent() -> None:
    cfg = TrainConfig(steps=100, warmup_steps=10, lr=1.0)
    rates = [learning_rate(cfg, s) for s in range(100)]
    assert rates[0] == pytest.approx(0.1) and rates[9] == pytest.approx(1.0)
    assert all(a >= b for a, b in zip(rates[9:], rates[10:], strict=False))
    assert learning_rate(cfg, 100) == pytest.approx(0.05)


def test_targets_met_reads_errors_as_maxima_and_accuracy_as_minimum() -> None:
    good = {"rotation_error_deg": 1.5, "centre_error_m": 0.009, "mask_accuracy": 0.96}
    assert all(targets_met(good, "pm_videos").values())
    bad = dict(good, mask_accuracy=0.9, centre_error_m=0.02)
    met = targets_met(bad, "pm_videos")
    assert met == {"rotation_error_deg": True, "centre_error_m": False, "mask_accuracy": False}
    assert set(targets_met(good, "robotarm_videos")) == {"rotation_error_deg", "mask_accuracy"}


def test_stream_training_resumes_with_its_curve(tiny_store, tmp_path) -> None:
    store = open_store(tiny_store)
    data = load_training_data(store, "laptop", TINY)
    assert data.stream is not None and not data.train and len(data.validation) == 2
    out = tmp_path / "pm_videos" / "laptop.pt"
    entry = train_category(store, "laptop", out, TINY, provenance={"command": "first"})
    assert entry["steps"] == 6 and [p["step"] for p in entry["curve"]] == [3, 6]
    assert entry["source"] == "stream" and entry["draws"] > 0
    assert set(entry["targets_met"]) == {"rotation_error_deg", "centre_error_m", "mask_accuracy"}
    assert out.with_suffix(".curve.png").stat().st_size > 1000 and state_path(out).is_file()
    longer = TrainConfig(**{**TINY.__dict__, "steps": 9})
    again = train_category(
        store, "laptop", out, longer, provenance={"command": "second"}, resume=True
    )
    assert again["steps"] == 9 and [p["step"] for p in again["curve"]] == [3, 6, 9]
    assert again["draws"] > entry["draws"]
    assert again["commands"] == ["first", "second"] and again["command"] == "second"
    manifest = json.loads((out.parent / "manifest.json").read_text())
    assert manifest["pm_videos/laptop"]["steps"] == 9
    # Replacing (not resuming) records the replaced checkpoint's figures on the same frames.
    fresh = train_category(store, "laptop", out, TINY)
    assert fresh["steps"] == 6 and fresh["replaced_validation"]["frames"] == 2
    # The same frames scored again (`ppfbench validate-checkpoint`): the manifest's figures.
    (again_figures,) = validate_checkpoints(store, "laptop", [out], TINY)
    for name in ("rotation_error_deg", "centre_error_m", "mask_accuracy"):
        assert again_figures[name] == fresh["validation"][name]


def test_train_command_refuses_bad_options(tiny_store) -> None:
    from ppfbench.cli import app

    args = ["train", "--data", str(tiny_store), "--category", "laptop"]
    for bad, message in (
        (["--source", "cache"], "unknown --source"),
        (["--device", "tpu"], "unknown --device"),
        (["--data-workers", "0"], "must be positive"),
    ):
        result = CliRunner().invoke(app, [*args, *bad])
        assert result.exit_code == 2 and message in result.output, result.output


def test_cuda_without_a_gpu_is_one_sentence(tiny_store, tmp_path) -> None:
    import torch

    if torch.cuda.is_available():
        pytest.skip("a CUDA device is present")
    cfg = TrainConfig(**{**TINY.__dict__, "device": "cuda", "source": "store"})
    with pytest.raises(TrainingError, match="no CUDA device"):
        train_category(open_store(tiny_store), "laptop", tmp_path / "x.pt", cfg)


def test_render_workers_die_with_a_killed_training(tiny_store, tmp_path) -> None:
    """kill -9 of the training process ends its render workers too (they used to render on).
    Their object folders, which no killed process can remove, go under ``tmp_path``."""
    import os
    import subprocess
    import sys
    import time

    import psutil

    script = (
        "import sys, time\n"
        "from datasets.store import open_store\n"
        "from datasets.training_frames import FrameSource\n"
        "from ppf_tracker.training_stream import SampleStream\n"
        "attrs = open_store(sys.argv[1]).attrs\n"
        "ids = attrs['splits']['laptop']['train']\n"
        "parts = tuple(FrameSource(attrs, 'laptop').draw(0, 0, 1).parts)\n"
        "stream = SampleStream(attrs, 'laptop', ids, parts, 0, 2, workers=2)\n"
        "stream.take(1)\n"
        "print('ready', flush=True)\n"
        "time.sleep(120)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script, str(tiny_store)],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "TMPDIR": str(tmp_path)},
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        kids = psutil.Process(proc.pid).children(recursive=True)
        workers = [k for k in kids if "spawn_main" in " ".join(k.cmdline())]
        assert len(workers) >= 2, [k.cmdline() for k in kids]
    finally:
        proc.kill()
        proc.wait()
    t0 = time.monotonic()
    _, alive = psutil.wait_procs(workers, timeout=15)
    waited = time.monotonic() - t0
    assert not alive, f"{[p.cmdline() for p in alive]} outlived the training by {waited:.0f} s"
