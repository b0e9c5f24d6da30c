"""``make bench``: throughput figures, printed with the machine and written as JSON.

Generation: for each category of each dataset (PM-Videos, ReArt-Videos, RobotArm-Videos), a store
of four videos (two per worker at the default two workers) is generated from scratch with a warm
process pool; frames per second counts every frame written (kinematics, ray casting, sampling,
compression and writing together) over the wall time of the whole ``generate`` call.

Generation per stage: one video per category drawn again in this process on one ray-casting
thread (as a worker draws it), with the median ms of each stage of a frame (ray casting, sensor
noise, point sampling) and, per frame, the object's loading, the video's setup and its writing,
beside the measured ms per frame.

Metrics: every error function on 100,000 realistic frame-parts in this process.

Executors: the same generation and ``icp`` evaluation jobs on the local pool with 1 and 2
workers and on a local Ray cluster with 2 CPUs (start-up of the workers and their imports are
not counted). With 1 worker the jobs run in the driver's process, where ray casting may use both
cores.

Trackers: each baseline on two test videos per category, in a fresh process of its own (one
method at a time, nothing else competing for the cores): median and 95th-percentile ms per
``step`` and the process's peak resident memory.
"""

from __future__ import annotations

import functools
import json
import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from datasets.config import DATASETS, SplitPlan, profile_config
from datasets.generate import generate, plan_jobs
from datasets.part_names import category_part_names
from datasets.store import open_store, write_video
from datasets.video import FRAME_STAGES, draw_video, object_of, video_rng
from infra.executors import local_executor, single_threaded_worker
from infra.machine import describe_machine, machine_line
from infra.stage_clock import StageClock
from metrics.bench import bench_metrics
from trackers.methods import methods_in

TRACKERS = methods_in("bench")

SPEED_TARGETS_MS = {"eyeglasses": 120.0, "drawer": 160.0}
"""PPF-Tracker's per-frame targets (median); every other PM category: 70 ms (the paper's RTX 4090
figures, Table 1)."""

GOAL_RATIO_TO_ICP = 2.0
"""The speed goal for PPF-Tracker in every category: a median per frame at most this many times
``icp``'s of the same run. Categories with two parts also have to take at most half their
:data:`SPEED_TARGETS_MS` figure (35 ms)."""

GOAL_FRAMES_PER_S = 50.0
"""The speed goal for every generator, per category, at the bench's two workers."""


def _warm(executor) -> None:
    if executor is not None:
        list(executor.map(_import_pipeline, range(getattr(executor, "_max_workers", 2))))


def _import_pipeline(_: int) -> None:
    # import costs (open3d, SAPIEN, zarr) are paid once per worker, not by the first category
    import sapien  # noqa: F401

    import datasets.video  # noqa: F401

    time.sleep(0.5)  # hold this worker so that the next warm-up task starts the other one


def _generation_config(dataset: str, category: str, videos: int, frames: int):
    """A quick-profile configuration of ``videos`` train videos of one category (the robot has
    one instance, so its videos are several of that instance; the others, one per instance)."""
    plan = (
        SplitPlan(1, videos, frames)
        if dataset == "robotarm_videos"
        else SplitPlan(videos, 1, frames)
    )
    return profile_config(
        "quick", dataset, categories=(category,), train=plan, test=SplitPlan(0, 1, frames)
    )


def bench_generation(frames: int, workers: int, videos: int = 4) -> list[dict]:
    """Frames per second per dataset and category."""
    rows = []
    executor = local_executor(workers)
    try:
        _warm(executor)
        for dataset in DATASETS:
            for category in profile_config("quick", dataset).categories:
                cfg = _generation_config(dataset, category, videos, frames)
                with tempfile.TemporaryDirectory() as tmp:
                    out = Path(tmp) / "bench.zarr"
                    t0 = time.perf_counter()
                    generate(cfg, out, executor=executor, render_threads=1 if executor else 0)
                    wall = time.perf_counter() - t0
                rows.append(
                    {
                        "dataset": dataset,
                        "category": category,
                        "videos": videos,
                        "frames": videos * frames,
                        "workers": workers,
                        "wall_s": round(wall, 3),
                        "frames_per_s": round(videos * frames / wall, 1),
                        "meets_goal": videos * frames / wall >= GOAL_FRAMES_PER_S,
                    }
                )
                verdict = "meets" if rows[-1]["meets_goal"] else "misses"
                print(
                    f"  {dataset:<16} {category:<12} {rows[-1]['frames']:>5} frames  "
                    f"{wall:6.1f} s  {rows[-1]['frames_per_s']:6.1f} frames/s  "
                    f"({verdict} the goal of {GOAL_FRAMES_PER_S:.0f})"
                )
    finally:
        if executor is not None:
            executor.shutdown()
    return rows


def bench_generation_stages(frames: int) -> dict[str, dict[str, float]]:
    """Per dataset/category: median ms of each stage of a generated frame
    (``datasets.video.FRAME_STAGES``), then per frame of the video: loading the object (0 for
    a robot, loaded once per process), the video's setup (trajectories, placement, the
    renderer's scenes) and writing it (compression and checksums); their sum and the measured
    ms per frame. One video drawn again in this process on one ray-casting thread, as a worker
    draws it."""
    table = {}
    for dataset in DATASETS:
        for category in profile_config("quick", dataset).categories:
            cfg = _generation_config(dataset, category, 1, frames)
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "bench.zarr"
                generate(cfg, out)  # writes the instance's procedural object beside the video
                job = plan_jobs(cfg, out, render_threads=1)[1][0]
                t0 = time.perf_counter()
                obj, kin = object_of(job, cfg)
                t1 = time.perf_counter()
                rng = video_rng(cfg.seed, job.category, job.instance_id, job.video_index, 0)
                clock = StageClock(FRAME_STAGES)
                attrs, obs, gt = draw_video(job, cfg, obj, kin, rng, clock)
                t2 = time.perf_counter()
                write_video(out, job.video_id, attrs, obs, gt)  # over the same video
                t3 = time.perf_counter()
            ms = 1e3 / frames  # seconds of the video -> ms per frame
            row = {k: float(np.median([f[k] for f in clock.frames])) for k in FRAME_STAGES}
            timed = sum(sum(f.values()) for f in clock.frames) / 1e3
            row["loading"] = (t1 - t0) * ms
            row["setup"] = max(t2 - t1 - timed, 0.0) * ms
            row["writing"] = (t3 - t2) * ms
            row["sum_of_medians"] = float(sum(row.values()))
            row["measured_per_frame"] = (t3 - t0) * ms
            table[f"{dataset}/{category}"] = row
    return table


def print_generation_stages(table: dict[str, dict[str, float]]) -> None:
    """The generator's per-stage table: one row per dataset/category, ms per frame."""
    columns = (*FRAME_STAGES, "loading", "setup", "writing", "sum_of_medians")
    columns += ("measured_per_frame",)
    labels = ("render", "noise", "sampling", "loading", "setup", "writing", "sum", "measured")
    print(f"  {'dataset/category':<30}" + "".join(f"{c:>10}" for c in labels))
    for name, row in table.items():
        print(f"  {name:<30}" + "".join(f"{row[c]:10.1f}" for c in columns))


def _track_video(args: tuple[str, str, str]) -> tuple[str, np.ndarray, list[dict]]:
    """In a method's own process: one video; its category, step times (ns, frame 0's reset
    left out) and the tracker's per-stage times, if it keeps them."""
    from harness.episode import run_episode
    from trackers.methods import make_tracker

    store_path, method, video_id = args
    store = _bench_store(store_path)
    tracker = make_tracker(method)
    result = run_episode(tracker, store, video_id)
    stages = list(getattr(tracker, "stage_frames", []))
    return store.video(video_id).category, np.asarray(result.step_ns[1:]), stages


@functools.lru_cache(maxsize=1)
def _bench_store(path: str):
    """The bench's store, opened (and validated) once per method's process."""
    return open_store(path)


def _peak_rss_mib(_: object = None) -> float:
    """This process's peak resident memory since it started its program, MiB.

    Linux's ``VmHWM`` (``/proc/self/status``), the high-water mark of this program's own memory.
    ``getrusage``'s ``ru_maxrss`` is no measure in a spawned worker: Linux carries the forked
    parent's peak over the ``exec``, so every method's process reported the bench's own peak.
    Where there is no ``/proc`` (macOS), ``ru_maxrss`` (bytes there) is the fallback."""
    import resource
    import sys

    try:
        with open("/proc/self/status") as status:
            kib = next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))
        return kib / 1024
    except (OSError, StopIteration):
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / 2**20 if sys.platform == "darwin" else peak / 1024


def _summary_row(method: str, videos: list[tuple[str, np.ndarray, list[dict]]], peak: float):
    """One method's row: per category the step-time summary and the median of every stage."""
    from metrics import timing_summary

    by_category, stage_ms = {}, {}
    for category in sorted({c for c, _, _ in videos}):
        by_category[category] = timing_summary(
            np.concatenate([s for c, s, _ in videos if c == category])
        )
        frames = [f for c, _, fs in videos if c == category for f in fs]
        if frames:
            stage_ms[category] = {k: float(np.median([f[k] for f in frames])) for k in frames[0]}
            stage_ms[category]["sum_of_medians"] = float(sum(stage_ms[category].values()))
            stage_ms[category]["median_total"] = by_category[category]["median_ms"]
    row = {"method": method, "categories": by_category, "peak_rss_mib": round(peak, 1)}
    if stage_ms:
        row["stage_median_ms"] = stage_ms
    return row


def bench_trackers(methods: tuple[str, ...], frames: int) -> list[dict]:
    """Per method and category: median and p95 ms per step, peak memory.

    Each method runs in a process of its own (one thread for numpy and torch, as in the
    harness's workers), one video at a time and one method at a time, so nothing else competes
    for the cores; the methods take turns video by video (the order rotating), so a change in
    the shared machine's speed weighs on every method alike and the ratios of one run hold."""
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "bench.zarr"
        cfg = profile_config("quick", train=SplitPlan(0, 1, frames), test=SplitPlan(2, 1, frames))
        generate(cfg, store)
        video_ids = [v.video_id for v in open_store(store).videos(split="test")]
        ctx = multiprocessing.get_context("spawn")
        pools = {
            m: ProcessPoolExecutor(1, mp_context=ctx, initializer=single_threaded_worker)
            for m in methods
        }
        try:
            done: dict[str, list] = {m: [] for m in methods}
            for i, video_id in enumerate(video_ids):
                for m in methods[i % len(methods) :] + methods[: i % len(methods)]:
                    done[m].append(
                        pools[m].submit(_track_video, (str(store), m, video_id)).result()
                    )
            rows = [
                _summary_row(m, done[m], pools[m].submit(_peak_rss_mib).result()) for m in methods
            ]
        finally:
            for pool in pools.values():
                pool.shutdown()
    for row in rows:
        for category, t in row["categories"].items():
            print(
                f"  {row['method']:<20} {category:<12} median {t['median_ms']:7.1f} ms  "
                f"p95 {t['p95_ms']:7.1f} ms  peak {row['peak_rss_mib']:.0f} MiB"
            )
    return rows


def print_stage_profile(rows: list[dict], method: str = "ppf-tracker") -> None:
    """The per-stage table of ``method``: median ms of each stage per category, the sum of
    those medians and the measured median per-frame total (the harness's step time)."""
    row = next((r for r in rows if r["method"] == method and "stage_median_ms" in r), None)
    if row is None:
        return
    table = row["stage_median_ms"]
    categories = sorted(table)
    print(f"{method} per stage, median ms per frame (ppf_tracker/stage_clock.py):")
    print(f"  {'stage':<16}" + "".join(f"{c:>12}" for c in categories))
    for stage in next(iter(table.values())):
        label = {"sum_of_medians": "sum of medians", "median_total": "measured total"}.get(
            stage, stage
        )
        print(f"  {label:<16}" + "".join(f"{table[c][stage]:12.1f}" for c in categories))


def bench_isolation(frames: int) -> list[dict]:
    """The cost of running a tracker in a process of its own: ``static`` (which does nothing)
    in this process, in a tracker process, and in a sandboxed one; median ms per step (the
    round trip of one frame) and seconds to start the process and make the tracker."""
    from harness.episode import run_episode
    from harness.tracker_process import TrackerProcess, sandbox_available
    from metrics import timing_summary
    from trackers.methods import make_tracker

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "iso.zarr"
        cfg = profile_config(
            "quick",
            categories=("laptop",),
            train=SplitPlan(0, 1, frames),
            test=SplitPlan(1, 1, frames),
        )
        generate(cfg, path)
        store = open_store(path)
        vid = store.videos(split="test")[0].video_id
        modes = [("in this process", None), ("own process", False)]
        if sandbox_available()[0]:
            modes.append(("own process, sandboxed", True))
        rows = []
        for label, sandbox in modes:
            start = time.perf_counter()
            tracker = make_tracker("static") if sandbox is None else TrackerProcess(sandbox)
            if sandbox is not None:
                tracker.make("static")
            started = time.perf_counter() - start
            result = run_episode(tracker, store, vid)
            if sandbox is not None:
                tracker.close()
            t = timing_summary(result.step_ns[1:])
            rows.append({"mode": label, "start_s": round(started, 3), **t})
            print(
                f"  {label:<24} median {t['median_ms']:6.2f} ms per frame  "
                f"p95 {t['p95_ms']:6.2f} ms  start {started:5.2f} s"
            )
    return rows


def speed_ratios(rows: list[dict], method: str = "ppf-tracker", base: str = "icp") -> list[dict]:
    """Per category: ``method``'s median ms per frame, its ratio to ``base`` from the same run,
    its target (:data:`SPEED_TARGETS_MS`), the goal (:data:`GOAL_RATIO_TO_ICP`; ``goal_ms``:
    half the target for a category with two parts, else None) and whether it is met (None
    when ``base`` has no row for the category)."""
    by_method = {r["method"]: r["categories"] for r in rows}
    if method not in by_method or base not in by_method:
        return []
    out = []
    for category, t in by_method[method].items():
        b = by_method[base].get(category)
        target = SPEED_TARGETS_MS.get(category, 70.0)
        goal_ms = target / 2 if len(category_part_names(category)) == 2 else None
        ratio = t["median_ms"] / b["median_ms"] if b else None
        meets = None
        if ratio is not None:
            meets = ratio <= GOAL_RATIO_TO_ICP and (goal_ms is None or t["median_ms"] <= goal_ms)
        out.append(
            {
                "category": category,
                "median_ms": t["median_ms"],
                "p95_ms": t["p95_ms"],
                "ratio_to_icp": round(ratio, 2) if ratio is not None else None,
                "target_ms": target,
                "goal_ratio_to_icp": GOAL_RATIO_TO_ICP,
                "goal_ms": goal_ms,
                "meets_goal": meets,
            }
        )
    return out


def bench_executors(frames: int) -> list[dict]:
    """Generation and evaluation throughput of the local pool (1 and 2 workers) and of a local
    Ray cluster with 2 CPUs, on the same jobs: one test video per PM-Videos category."""
    from harness.runner import EvalConfig, evaluate
    from infra.executors import make_executor

    cfg = profile_config("quick", train=SplitPlan(0, 1, frames), test=SplitPlan(2, 1, frames))
    n_frames = len(cfg.categories) * 2 * frames
    rows = []
    for kind, workers in (("local", 1), ("local", 2), ("ray", 2)):
        executor = make_executor(kind, workers)
        try:
            _warm(executor)  # worker start-up and imports are not counted, for either kind
            with tempfile.TemporaryDirectory() as tmp:
                store = Path(tmp) / "s.zarr"
                t0 = time.perf_counter()
                generate(cfg, store, executor=executor, render_threads=1 if executor else 0)
                t_gen = time.perf_counter() - t0
                t0 = time.perf_counter()
                evaluate(
                    EvalConfig(store=str(store), methods=("icp",)),
                    Path(tmp) / "r",
                    executor=executor,
                )
                t_eval = time.perf_counter() - t0
        finally:
            if executor is not None:
                executor.shutdown()
        rows.append(
            {
                "executor": kind,
                "workers": workers,
                "frames": n_frames,
                "generation_frames_per_s": round(n_frames / t_gen, 1),
                "icp_evaluation_frames_per_s": round((n_frames - 10) / t_eval, 1),
            }
        )
        print(
            f"  {kind:<6} {workers} workers  generation {rows[-1]['generation_frames_per_s']:6.1f}"
            f" frames/s  icp evaluation {rows[-1]['icp_evaluation_frames_per_s']:6.1f} frames/s"
        )
    return rows


def run_bench(out: Path, frames: int = 100, workers: int = 2) -> dict:
    """Run every benchmark, print a table and write ``out/bench.json``."""
    machine = describe_machine()
    print(f"machine: {machine_line(machine)}")
    print(f"generation (quick-profile scenes, {frames} frames per video, {workers} workers):")
    result = {"machine": machine, "generation": bench_generation(frames, workers)}
    print(f"generation per stage (one video of {frames} frames each, one process, median ms):")
    result["generation_stage_median_ms"] = bench_generation_stages(frames)
    print_generation_stages(result["generation_stage_median_ms"])
    print("metrics (100,000 frame-parts, one process):")
    result["metrics"] = bench_metrics(100_000)
    for key, value in result["metrics"].items():
        if isinstance(value, dict):
            rate = value["frame_parts_per_second"]
            print(f"  {key:<22} {value['seconds']:7.3f} s  {rate:12,.0f} frame-parts/s")
    print(f"trackers (PM-Videos, 2 test videos per category, {frames} frames, one process each):")
    result["trackers"] = bench_trackers(TRACKERS, frames)
    result["ppf_tracker_speed"] = speed_ratios(result["trackers"])
    print("PPF-Tracker against icp (same run), median ms per frame:")
    for r in result["ppf_tracker_speed"]:
        verdict = "meets" if r["median_ms"] <= r["target_ms"] else "misses"
        goal = f"<= {GOAL_RATIO_TO_ICP:.0f} x icp"
        goal += f", <= {r['goal_ms']:.0f} ms" if r["goal_ms"] is not None else ""
        reached = {True: "meets", False: "misses", None: "cannot tell"}[r["meets_goal"]]
        ratio = "?" if r["ratio_to_icp"] is None else f"{r['ratio_to_icp']:.1f}"
        print(
            f"  {r['category']:<12} {r['median_ms']:7.1f} ms  = {ratio} x icp  "
            f"({verdict} the paper's {r['target_ms']:.0f} ms; {reached} the goal {goal})"
        )
    print_stage_profile(result["trackers"])
    print("tracker isolation (static, one laptop video; a frame of 3072 points and 640x480 depth):")
    result["isolation"] = bench_isolation(min(frames, 50))
    print(f"executors (10 videos of {frames} frames, all five categories; Ray started locally):")
    result["executors"] = bench_executors(frames)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {out / 'bench.json'}")
    return result


__all__ = ["run_bench", "bench_generation", "bench_generation_stages"]
