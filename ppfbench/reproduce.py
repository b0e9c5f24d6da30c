"""``ppfbench reproduce``: the main job, every stage that exists, resumable stage by stage.

Stages: generate PM-Videos at the profile, evaluate every registered baseline on its test split,
write the leaderboards, record the worst videos for the rerun viewer. Each stage resumes what an
interrupted run left (stores and results folders resume by themselves).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from datasets.config import profile_config
from datasets.generate import generate
from datasets.store import open_store
from datasets.store_info import summarise
from leaderboards.build import write_leaderboards
from leaderboards.recordings import inspect
from leaderboards.runner import EvalConfig, evaluate

BASELINES = ("static", "icp", "icp-oracle-seg")


def reproduce(
    profile: str,
    data: Path,
    boards: Path,
    executor,
    workers: int,
    progress: Callable[[str], Callable],
    echo: Callable[[str], None] = print,
    overwrite: bool = False,
) -> None:
    """Run every stage; ``progress(desc)`` returns a wrapper for an iterator of finished jobs."""
    t0 = time.perf_counter()
    store = data / profile / "pm_videos.zarr"
    results = data / profile / "results" / "pm_videos"
    stages = 4

    def stage(i: int, text: str) -> None:
        echo(f"[{i}/{stages}] {text}  (elapsed {time.perf_counter() - t0:.0f} s)")

    results.parent.mkdir(parents=True, exist_ok=True)
    stage(1, f"generate PM-Videos ({profile}) -> {store}")
    generate(
        profile_config(profile),
        store,
        overwrite=overwrite,
        executor=executor,
        progress=progress("generate"),
        render_threads=1 if executor is not None else 0,
    )
    echo(summarise(open_store(store)))
    stage(2, f"evaluate {', '.join(BASELINES)} on the test split -> {results}")
    evaluate(
        EvalConfig(store=str(store.resolve()), methods=BASELINES),
        results,
        overwrite=overwrite,
        executor=executor,
        progress=progress("evaluate"),
        workers=workers,
    )
    stage(3, f"leaderboards -> {boards}")
    for path in write_leaderboards([results], boards):
        echo(f"  {path}")
    recordings = data / profile / "recordings"
    stage(4, f"rerun recordings of the 3 worst videos -> {recordings}")
    for path in inspect(results, recordings, worst=3):
        echo(f"  {path}")
    echo(f"done in {time.perf_counter() - t0:.0f} s")
