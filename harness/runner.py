"""``ppfbench evaluate``: every method on every video of a split, into a results folder.

The driver checks the request, plans one :class:`EvalJob` per (method, video), hands the missing
ones to an executor, and only when all have finished writes ``per_frame.parquet``,
``summary.csv``, ``failures.csv`` and ``run.json`` (docs/RESULTS.md). Each job writes only its own
files, atomically, so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from datasets.store import StoreError, open_store
from harness.episode import run_episode
from harness.results_io import (
    method_slug,
    read_json,
    read_parquet,
    write_csv,
    write_json,
    write_npz,
    write_parquet,
)
from harness.scoring import score_episode
from harness.summary import summarise
from infra.config_io import to_dict, to_json
from infra.jobs import run_jobs
from infra.lock import LockedError, exclusive
from infra.provenance import provenance
from infra.storage import Location
from trackers.methods import UnknownMethodError, available, configuration_of, make_tracker

SPLITS = ("train", "test")


class EvaluationError(ValueError):
    """An evaluation request that cannot be carried out; the message is one sentence."""


@dataclass(frozen=True)
class EvalConfig:
    """What an evaluation run measures.

    Attributes:
        store: the store's path.
        methods: method names (rows of the methods table or entry points).
        split: ``test`` (default) or ``train``.
        frame_stride: evaluate every S-th frame (larger inter-frame motion without new data).
        method_options: per method, options that change its row's (``make_tracker``'s
            overrides), e.g. ``{"ppf-tracker": {"checkpoints": "data/ckpt"}}``.
    """

    store: str
    methods: tuple[str, ...]
    split: str = "test"
    frame_stride: int = 1
    method_options: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class EvalJob:
    """One method on one video; writes ``videos/<method_slug>/<video>.{npz,json,parquet}``."""

    store: str
    video_id: str
    method: str
    out: str
    frame_stride: int
    options: dict[str, Any] = field(default_factory=dict)


def _video_paths(out: Location, method: str, video_id: str) -> dict[str, Location]:
    base = out / "videos" / method_slug(method)
    return {ext: base / f"{video_id}.{ext}" for ext in ("json", "npz", "parquet")}


def _record_failure(paths: dict[str, Location], job: EvalJob, exc: Exception) -> dict:
    status = {
        "status": "failed",
        "method": job.method,
        "video": job.video_id,
        "reason": f"{type(exc).__name__}: {exc}".splitlines()[0][:500],
        "traceback": traceback.format_exc(limit=5),
    }
    write_json(paths["json"], status)
    return status


def run_eval_job(job: EvalJob) -> dict:
    """Run one method on one video and score it. A tracker's failure is recorded, not raised."""
    store = open_store(job.store, check_videos=False)
    paths = _video_paths(Location.of(job.out), job.method, job.video_id)
    tracker = make_tracker(job.method, **job.options)
    privileged = bool(getattr(tracker, "uses", frozenset()))
    try:
        result = run_episode(tracker, store, job.video_id, job.frame_stride)
    except Exception as exc:  # a tracker's bug must not stop the run: record it
        return _record_failure(paths, job, exc)
    write_npz(
        paths["npz"],
        frames=result.frames,
        poses=result.poses,
        extents=result.extents,
        step_ns=result.step_ns,
        init_poses=result.init.poses,
        init_extents=result.init.extents,
    )
    rows = score_episode(store, job.video_id, job.method, privileged, result)
    write_parquet(paths["parquet"], rows)
    status = {"status": "ok", "method": job.method, "video": job.video_id, "privileged": privileged}
    write_json(paths["json"], status)
    return status


def check_request(cfg: EvalConfig) -> list[str]:
    """Validate the store, the methods, the split and the stride; return the video ids.

    Raises:
        EvaluationError: with one sentence.
    """
    try:
        store = open_store(cfg.store)
    except StoreError as exc:
        raise EvaluationError(str(exc)) from None
    if not cfg.methods:
        raise EvaluationError(f"no method given; known: {', '.join(available())}")
    for method in cfg.methods:
        try:
            make_tracker(method, **cfg.method_options.get(method, {}))
        except (UnknownMethodError, TypeError, ValueError) as exc:
            raise EvaluationError(str(exc)) from None
    if len(set(cfg.methods)) != len(cfg.methods):
        raise EvaluationError("a method is named twice in --methods")
    configurations = {}
    for method in cfg.methods:
        other = configurations.setdefault(configuration_of(method), method)
        if other != method:
            raise EvaluationError(f"{other} and {method} are one configuration; name one of them")
    unused = set(cfg.method_options) - set(cfg.methods)
    if unused:
        raise EvaluationError(f"options for a method not evaluated: {', '.join(sorted(unused))}")
    if cfg.split not in SPLITS:
        raise EvaluationError(f"unknown split {cfg.split!r}; known: {', '.join(SPLITS)}")
    if cfg.frame_stride < 1:
        raise EvaluationError("--frame-stride must be at least 1")
    videos = [v.video_id for v in store.videos(split=cfg.split)]
    if not videos:
        raise EvaluationError(f"{cfg.store} has no {cfg.split} videos")
    return videos


def _prepare_out(out: Location, cfg: EvalConfig, overwrite: bool) -> None:
    config_file = out / "config.json"
    if out.exists() and overwrite:
        out.remove()
    if out.exists():
        if not config_file.is_file():
            if out.children():
                raise EvaluationError(
                    f"{out} exists and is not a results folder; pass --overwrite to replace it"
                )
        elif read_json(config_file) != json.loads(to_json(cfg)):
            raise EvaluationError(
                f"{out} holds results of a different configuration; pass --overwrite to replace it"
            )
    out.mkdir()
    if not config_file.is_file():
        write_json(config_file, to_dict(cfg))


def _finished(out: Location, job: EvalJob) -> bool:
    path = _video_paths(out, job.method, job.video_id)["json"]
    return path.is_file()


def evaluate(
    cfg: EvalConfig,
    out: str | os.PathLike | Location,
    overwrite: bool = False,
    executor: Executor | None = None,
    progress: Callable[[Iterable, int], Iterable] | None = None,
    workers: int = 1,
    command: str | None = None,
) -> pd.DataFrame:
    """Run (or finish) an evaluation; returns the summary table.

    Args:
        cfg: what to measure.
        out: the results folder; an existing one with the same configuration is resumed, one
            with another configuration is an error unless ``overwrite``.
        executor: runs the jobs (``None``: in this process).
        progress: wraps the iterator of finished jobs; gets (iterable, total).
        workers: recorded in run.json.
        command: the command line that asked for the run, recorded in run.json.

    Raises:
        EvaluationError: a request that cannot be carried out (nothing is written then).
    """
    out = Location.of(out)
    videos = check_request(cfg)
    if out.exists() and not out.is_dir():
        raise EvaluationError(f"{out} exists and is not a directory")
    if out.is_local and not out.parent.is_dir():
        raise EvaluationError(f"cannot write {out}: {out.parent} is not a directory")
    try:
        with exclusive(out, "evaluation"):
            return _evaluate_locked(
                cfg, out, videos, overwrite, executor, progress, workers, command
            )
    except LockedError as exc:
        raise EvaluationError(str(exc)) from None


def _evaluate_locked(cfg, out, videos, overwrite, executor, progress, workers, command):
    _prepare_out(out, cfg, overwrite)
    jobs = [
        # absolute paths: workers (a Ray cluster's) may run in another directory
        EvalJob(
            str(Location.of(cfg.store)),
            vid,
            method,
            str(out),
            cfg.frame_stride,
            cfg.method_options.get(method, {}),
        )
        for method in cfg.methods
        for vid in videos
    ]
    todo = [j for j in jobs if not _finished(out, j)]
    start = time.monotonic()
    run_jobs(run_eval_job, todo, executor, progress)
    wall = {"wall_s": round(time.monotonic() - start, 1), "jobs_run": len(todo)}
    return finalise(out, cfg, jobs, workers, command, wall)


def finalise(
    out: Location,
    cfg: EvalConfig,
    jobs: list[EvalJob],
    workers: int,
    command: str | None = None,
    wall: dict | None = None,
) -> pd.DataFrame:
    """Concatenate the per-video files and write the run's tables and record.

    ``wall`` (``wall_s``, ``jobs_run``): the wall time of this invocation's jobs, recorded in
    run.json (a resumed run records only the jobs it ran itself).
    """
    frames, failures = [], []
    for job in jobs:
        paths = _video_paths(out, job.method, job.video_id)
        status = read_json(paths["json"])
        if status["status"] == "ok":
            frames.append(read_parquet(paths["parquet"]))
        else:
            failures.append(
                {"method": job.method, "video": job.video_id, "reason": status["reason"]}
            )
    per_frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    failures_df = pd.DataFrame(failures, columns=["method", "video", "reason"])
    store = open_store(cfg.store, check_videos=False)
    video_meta = {v.video_id: v for v in store.videos(split=cfg.split)}
    privileged = {
        m: bool(make_tracker(m, **cfg.method_options.get(m, {})).uses) for m in cfg.methods
    }
    summary = summarise(
        per_frame, failures_df, video_meta, list(cfg.methods), privileged, store.attrs["dataset"]
    )
    write_parquet(out / "per_frame.parquet", per_frame)
    write_csv(out / "summary.csv", summary)
    write_csv(out / "failures.csv", failures_df)
    store_attrs = {k: v for k, v in store.attrs.items() if k != "videos_planned"}
    write_json(
        out / "run.json",
        {
            "config": to_dict(cfg),
            "command": command,
            "store_attrs": store_attrs,
            "n_jobs": len(jobs),
            "n_failed": len(failures),
            **(wall or {}),
            **provenance(workers),
        },
    )
    return summary
