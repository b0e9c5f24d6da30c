"""``make bench``: throughput figures, printed with the machine and written as JSON.

Generation: for each PM-Videos category, a store of four videos (two per worker at the default
two workers) is generated from scratch with a warm process pool; frames per second counts every
frame written (kinematics, ray casting, sampling, compression and writing together) over the
wall time of the whole ``generate`` call.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from datasets.config import PM_CATEGORIES, SplitPlan, profile_config
from datasets.generate import generate
from leaderboards.machine import describe_machine, machine_line
from ppfbench.executors import local_executor


def _warm(executor) -> None:
    if executor is not None:
        list(executor.map(_import_pipeline, range(getattr(executor, "_max_workers", 2))))


def _import_pipeline(_: int) -> None:
    # import costs (open3d, SAPIEN, zarr) are paid once per worker, not by the first category
    import sapien  # noqa: F401

    import datasets.video  # noqa: F401

    time.sleep(0.5)  # hold this worker so that the next warm-up task starts the other one


def bench_generation(frames: int, workers: int, videos: int = 4) -> list[dict]:
    """Frames per second per category."""
    rows = []
    executor = local_executor(workers)
    try:
        _warm(executor)
        for category in PM_CATEGORIES:
            cfg = profile_config(
                "quick",
                categories=(category,),
                train=SplitPlan(videos, 1, frames),
                test=SplitPlan(0, 1, frames),
            )
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "bench.zarr"
                t0 = time.perf_counter()
                generate(cfg, out, executor=executor, render_threads=1 if executor else 0)
                wall = time.perf_counter() - t0
            rows.append(
                {
                    "dataset": "pm_videos",
                    "category": category,
                    "videos": videos,
                    "frames": videos * frames,
                    "workers": workers,
                    "wall_s": round(wall, 3),
                    "frames_per_s": round(videos * frames / wall, 1),
                }
            )
            print(
                f"  {category:<12} {rows[-1]['frames']:>5} frames  {wall:6.1f} s  "
                f"{rows[-1]['frames_per_s']:6.1f} frames/s"
            )
    finally:
        if executor is not None:
            executor.shutdown()
    return rows


def run_bench(out: Path, frames: int = 60, workers: int = 2) -> dict:
    """Run every benchmark, print a table and write ``out/bench.json``."""
    machine = describe_machine()
    print(f"machine: {machine_line(machine)}")
    print(f"generation (PM-Videos, 640x480 ray casting, {workers} workers):")
    result = {"machine": machine, "generation": bench_generation(frames, workers)}
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {out / 'bench.json'}")
    return result


__all__ = ["run_bench", "bench_generation"]
