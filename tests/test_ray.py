"""Generation and evaluation on a real local Ray cluster: same bytes, retries, one driver."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest

from datasets.config import SplitPlan, profile_config
from datasets.generate import GenerationError, generate
from datasets.store import open_store
from harness.runner import EvalConfig, evaluate
from infra.executors import RayExecutor
from infra.lock import lock_path
from tests.test_generate import _tree_digest


@pytest.fixture(scope="module")
def ray_executor():
    executor = RayExecutor(num_cpus=2)
    yield executor
    executor.shutdown()


def _cfg(frames: int = 4):
    return profile_config(
        "quick",
        categories=("laptop", "scissors"),
        train=SplitPlan(1, 1, frames),
        test=SplitPlan(1, 1, frames),
        n_points=256,
    )


def test_ray_writes_the_same_bytes_as_the_local_executor(tmp_path, ray_executor):
    generate(_cfg(), tmp_path / "local.zarr")
    generate(_cfg(), tmp_path / "ray.zarr", executor=ray_executor, render_threads=1)
    assert _tree_digest(tmp_path / "local.zarr") == _tree_digest(tmp_path / "ray.zarr")
    open_store(tmp_path / "ray.zarr")


def test_ray_evaluation_gives_the_same_errors(tmp_path, ray_executor, tiny_store):
    cfg = EvalConfig(store=str(tiny_store), methods=("static", "icp"))
    local = evaluate(cfg, tmp_path / "local")
    remote = evaluate(cfg, tmp_path / "ray", executor=ray_executor)
    cols = ["method", "category", "part", "rot_err_deg", "trans_err_m", "iou_3d_pct"]
    pd.testing.assert_frame_equal(local[cols], remote[cols])


def _kill_first_video_task(stop: threading.Event, killed: list[int]) -> None:
    """SIGKILL the first Ray worker seen running a video job (a worker dying mid-video)."""
    while not stop.is_set() and not killed:
        for proc in psutil.process_iter(["pid", "name"]):
            if proc.info["name"] == "ray::run_video_job":
                os.kill(proc.info["pid"], signal.SIGKILL)
                killed.append(proc.info["pid"])
                return
        time.sleep(0.02)


def test_a_worker_killed_mid_video_is_retried_and_the_store_stays_valid(tmp_path, ray_executor):
    cfg = _cfg(frames=40)
    generate(cfg, tmp_path / "reference.zarr")
    stop, killed = threading.Event(), []
    killer = threading.Thread(target=_kill_first_video_task, args=(stop, killed))
    killer.start()
    try:
        generate(cfg, tmp_path / "ray.zarr", executor=ray_executor, render_threads=1)
    finally:
        stop.set()
        killer.join()
    assert killed, "no video task was caught running"
    open_store(tmp_path / "ray.zarr")
    assert _tree_digest(tmp_path / "ray.zarr") == _tree_digest(tmp_path / "reference.zarr")


def test_a_second_driver_on_the_same_store_refuses(tmp_path):
    out = tmp_path / "s.zarr"
    lock = Path(lock_path(out).path)
    lock.write_text(f'{{"host": "{os.uname().nodename}", "pid": {os.getpid()}, "since": "now"}}')
    with pytest.raises(GenerationError, match=r"s.zarr is locked by another ppfbench generation"):
        generate(_cfg(), out)
    assert not out.exists()
    # a lock left by a driver that died is stale and taken over
    dead = psutil.Popen(["true"])
    dead.wait()
    lock.write_text(f'{{"host": "{os.uname().nodename}", "pid": {dead.pid}, "since": "then"}}')
    generate(_cfg(), out)
    assert not lock.exists()
    open_store(out)
