"""``ppfbench evaluate``: every method on every video of a split, into a results folder.

The driver checks the request, plans one :class:`EvalJob` per (method, video), hands the missing
ones to an executor, and only when all have finished writes ``per_frame.parquet``,
``summary.csv``, ``failures.csv`` and ``run.json`` (docs/RESULTS.md). Each job writes only its own
files, atomically, so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from datasets.store import Store, StoreError, open_store
from datasets.video_meta import VideoMeta
from harness.episode import run_episode
from harness.results_io import (
    is_results_folder,
    method_slug,
    out_folder_problem,
    read_json,
    read_npz,
    read_parquet,
    write_csv,
    write_json,
    write_npz,
    write_parquet,
)
from harness.scoring import score_episode
from harness.summary import summarise
from harness.tracker_process import (
    TrackerFailed,
    TrackerProcess,
    outermost,
    release,
    sandbox_available,
    tracker_for,
)
from infra.config_io import from_dict, to_dict, to_json
from infra.jobs import run_jobs
from infra.lock import LockedError, exclusive
from infra.provenance import provenance
from infra.storage import Location, output_problem
from trackers.methods import (
    UnknownMethodError,
    available,
    check_method,
    check_store_for,
    configuration_of,
)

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
        categories: evaluate only the split's videos of these categories (empty: all of them),
            e.g. to validate one category's retrained checkpoint.
        method_options: per method, options that change its row's (``make_tracker``'s
            overrides), e.g. ``{"ppf-tracker": {"checkpoints": "data/ckpt"}}``.
        external: methods of another environment (a methods file,
            :mod:`harness.external_methods`): name -> ``{"python", "method", "description"}``.
    """

    store: str
    methods: tuple[str, ...]
    split: str = "test"
    frame_stride: int = 1
    method_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    external: dict[str, dict[str, str]] = field(default_factory=dict)
    categories: tuple[str, ...] = ()


@dataclass(frozen=True)
class EvalJob:
    """One method on one video; writes ``videos/<method_slug>/<video>.{npz,json,parquet}``."""

    store: str
    video_id: str
    method: str
    out: str
    frame_stride: int
    options: dict[str, Any] = field(default_factory=dict)
    sandbox: bool = False
    python: str | None = None
    """Another environment's interpreter (an external method), else this one."""
    remote_method: str | None = None
    """The method's name in that environment."""
    hidden: tuple[str, ...] = ()
    """More local paths the sandbox covers besides the store and the results folder (see
    :func:`evaluate`)."""


def _video_paths(out: Location, method: str, video_id: str) -> dict[str, Location]:
    base = out / "videos" / method_slug(method)
    return {ext: base / f"{video_id}.{ext}" for ext in ("json", "npz", "parquet")}


class _Unmade:
    """Stands in for a tracker whose process could not make it: its ``reset`` fails."""

    uses: frozenset[str] = frozenset()

    def __init__(self, reason: str) -> None:
        self.reason = reason

    def reset(self, init) -> None:
        raise TrackerFailed(self.reason)


def run_eval_job(job: EvalJob) -> dict:
    """Run one method on one video, in a process of its own, and score it.

    A tracker's failure is recorded, not raised, and scored by PROTOCOL.md's rule (its last
    valid answer held, every part lost from there on).
    """
    store = open_store(job.store, check_videos=False)
    paths = _video_paths(Location.of(job.out), job.method, job.video_id)
    local = [Location.of(p) for p in (job.store, job.out, *job.hidden)]
    hide = outermost(str(p.path) for p in local if p.is_local)
    try:
        tracker = tracker_for(
            job.remote_method or job.method, job.options, job.sandbox, hide, job.python
        )
    except TrackerFailed as exc:
        tracker = _Unmade(f"the tracker could not be made: {exc}")
    try:
        result = run_episode(tracker, store, job.video_id, job.frame_stride)
    finally:
        if isinstance(tracker, TrackerProcess):
            release(tracker, job.options, job.sandbox, hide, job.python)
    write_npz(
        paths["npz"],
        frames=result.frames,
        poses=result.poses,
        extents=result.extents,
        step_ns=result.step_ns,
        reset_ns=np.array(result.reset_ns, dtype=np.int64),
        init_poses=result.init.poses,
        init_extents=result.init.extents,
        init_axis_directions=result.init.axis_directions,
        init_axis_points=result.init.axis_points,
    )
    rows = score_episode(store, job.video_id, job.method, bool(result.handed_out), result)
    write_parquet(paths["parquet"], rows)
    status = {
        "status": "ok" if result.failure is None else "failed",
        "method": job.method,
        "video": job.video_id,
        "privileged": bool(result.handed_out),
        "privileged_inputs": sorted(result.handed_out),
        "reset_ms": round(result.reset_ns / 1e6, 3),
    }
    if result.failure is not None:
        status["reason"] = result.failure
        status["failed_at_frame"] = int(result.frames[result.failed_at])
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
        if method in cfg.external:
            if cfg.method_options.get(method):
                raise EvaluationError(f"method {method!r} of the methods file takes no options")
            continue
        try:
            check_method(method, cfg.method_options.get(method, {}))
        except (UnknownMethodError, ValueError) as exc:
            raise EvaluationError(str(exc)) from None
    if len(set(cfg.methods)) != len(cfg.methods):
        raise EvaluationError("a method is named twice in --methods")
    configurations = {}
    for method in cfg.methods:
        same = method if method in cfg.external else configuration_of(method)
        other = configurations.setdefault(same, method)
        if other != method:
            raise EvaluationError(f"{other} and {method} are one configuration; name one of them")
    unused = set(cfg.method_options) - set(cfg.methods)
    if unused:
        raise EvaluationError(f"options for a method not evaluated: {', '.join(sorted(unused))}")
    metas = checked_videos(store, cfg)
    parts: dict[str, tuple[str, ...]] = {}
    for v in metas:  # every part name of the category's videos, in first-seen order
        parts[v.category] = tuple(dict.fromkeys((*parts.get(v.category, ()), *v.parts)))
    for method in cfg.methods:
        if method not in cfg.external:
            try:
                check_store_for(
                    method,
                    cfg.method_options.get(method, {}),
                    store.attrs["dataset"],
                    parts,
                    cfg.store,
                )
            except ValueError as exc:
                raise EvaluationError(f"{method}: {exc}") from None
    return [v.video_id for v in metas]


def checked_videos(store: Store, cfg: EvalConfig) -> list[VideoMeta]:
    """The videos of ``store`` that ``cfg`` scores (its split's, of its categories), once its
    split, frame stride and categories are checked.

    Raises:
        EvaluationError: an unknown split, a stride below 1, a split without videos, or a
            category the split has no video of.
    """
    if cfg.split not in SPLITS:
        raise EvaluationError(f"unknown split {cfg.split!r}; known: {', '.join(SPLITS)}")
    if cfg.frame_stride < 1:
        raise EvaluationError("--frame-stride must be at least 1")
    metas = store.videos(split=cfg.split)
    if not metas:
        raise EvaluationError(f"{cfg.store} has no {cfg.split} videos")
    present = sorted({v.category for v in metas})
    missing = sorted(set(cfg.categories) - set(present))
    if missing:
        raise EvaluationError(
            f"{cfg.store}'s {cfg.split} split has no {', '.join(missing)} videos; "
            f"its categories: {', '.join(present)}"
        )
    return selected_videos(metas, cfg)


def selected_videos(metas: list[VideoMeta], cfg: EvalConfig) -> list[VideoMeta]:
    """The videos of ``metas`` (one split's) that ``cfg`` evaluates: those of its categories."""
    return [v for v in metas if not cfg.categories or v.category in cfg.categories]


def _same_configuration(recorded: dict, cfg: EvalConfig) -> bool:
    """Whether a results folder's config.json is ``cfg``; a field added to :class:`EvalConfig`
    after the folder was written counts as its default there, so older folders still resume."""
    try:
        return to_json(from_dict(EvalConfig, recorded)) == to_json(cfg)
    except (TypeError, ValueError):  # keys this EvalConfig does not know
        return False


def prepare_out(
    out: Location,
    cfg: EvalConfig,
    overwrite: bool,
    inputs: Mapping[str, Location] | None = None,
) -> None:
    """Make (or check, to resume) a results folder for ``cfg``; ``overwrite`` empties it.

    Args:
        inputs: what else the run reads, by name, besides ``cfg.store`` (which ``out`` may not
            be, hold or lie inside either: ``infra.storage.output_problem``).

    Raises:
        EvaluationError: a folder of another configuration, or not a results folder, or one
            that overlaps an input (nothing is removed or written then).
    """
    reads = {"the store": Location.of(cfg.store), **(inputs or {})}
    problem = output_problem(out, reads.items(), overwrite, "results folder", is_results_folder)
    if problem:
        raise EvaluationError(problem)
    config_file = out / "config.json"
    if out.exists() and overwrite:
        out.remove()
    if out.exists():
        if not config_file.is_file():
            if out.children():
                raise EvaluationError(
                    f"{out} exists and is not a results folder; choose another output folder"
                )
        elif not _same_configuration(read_json(config_file), cfg):
            raise EvaluationError(
                f"{out} holds results of a different configuration; pass --overwrite to replace it"
            )
    out.mkdir()
    if not config_file.is_file():
        write_json(config_file, to_dict(cfg))


def results_beside(out: Location) -> tuple[str, ...]:
    """The other results folders (each with its config.json) in the folder of a local ``out``:
    the sandbox covers them too, for they hold the privileged rows' estimates (the release
    row's are the ground truth every 15 frames)."""
    if not out.is_local:
        return ()
    own = Path(out.path)
    return tuple(
        str(p) for p in sorted(own.parent.iterdir()) if p != own and (p / "config.json").is_file()
    )


def _finished(out: Location, job: EvalJob) -> bool:
    """Whether a job's files are all there (its ``.json`` is written last); a damaged
    prediction file is refused by name (``ResultsFileError``), as a damaged ``.json`` or
    ``.parquet`` is when the run is finalised."""
    paths = _video_paths(out, job.method, job.video_id)
    if not (paths["json"].is_file() and paths["npz"].is_file()):
        return False
    read_npz(paths["npz"])
    return True


def evaluate(
    cfg: EvalConfig,
    out: str | os.PathLike | Location,
    overwrite: bool = False,
    executor: Executor | None = None,
    progress: Callable[[Iterable, int], Iterable] | None = None,
    workers: int = 1,
    command: str | None = None,
    sandbox: bool | None = None,
    hidden: tuple[str, ...] = (),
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
        sandbox: run every tracker's process in namespaces of its own (``None``: where this
            machine allows it; ``True`` where it does not is an error).
        hidden: more absolute local paths the sandbox covers (other stores, other results
            folders; the results folders beside ``out`` are always covered). A worker keeps one
            tracker process per method (our rows of one adapter class share one,
            :func:`trackers.methods.process_host`) for every job with the same covered paths,
            so runs that name one set between them (``reproduce``: all its stores and its
            results folders) start each method's process once per worker, not once per run.

    Raises:
        EvaluationError: a request that cannot be carried out (nothing is written then).
    """
    out = Location.of(out)
    videos = check_request(cfg)
    can, why = sandbox_available()
    if sandbox and not can:
        raise EvaluationError(f"no sandbox on this machine: {why}")
    sandbox = can if sandbox is None else sandbox
    problem = out_folder_problem(out)
    if problem:
        raise EvaluationError(problem)
    try:
        with exclusive(out, "evaluation"):
            return _evaluate_locked(
                cfg, out, videos, overwrite, executor, progress, workers, command, sandbox, hidden
            )
    except LockedError as exc:
        raise EvaluationError(str(exc)) from None


def _evaluate_locked(
    cfg, out, videos, overwrite, executor, progress, workers, command, sandbox, hidden
):
    prepare_out(out, cfg, overwrite)
    beside = results_beside(out)
    jobs = [
        # absolute paths: workers (a Ray cluster's) may run in another directory
        EvalJob(
            str(Location.of(cfg.store)),
            vid,
            method,
            str(out),
            cfg.frame_stride,
            cfg.method_options.get(method, {}),
            sandbox,
            cfg.external.get(method, {}).get("python"),
            cfg.external.get(method, {}).get("method"),
            (*hidden, *beside),
        )
        for method in cfg.methods
        for vid in videos
    ]
    todo = [j for j in jobs if not _finished(out, j)]
    start = time.monotonic()
    run_jobs(run_eval_job, todo, executor, progress)
    wall = {
        "wall_s": round(time.monotonic() - start, 1),
        "jobs_run": len(todo),
        "sandbox": sandbox,
    }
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
    frames, failures, privileged = [], [], dict.fromkeys(cfg.methods, False)
    for job in jobs:
        paths = _video_paths(out, job.method, job.video_id)
        status = read_json(paths["json"])
        privileged[job.method] |= bool(status.get("privileged"))  # what was handed out
        if paths["parquet"].is_file():  # a failed video is scored too (held answers, lost)
            frames.append(read_parquet(paths["parquet"]))
        if status["status"] != "ok":
            failures.append(
                {"method": job.method, "video": job.video_id, "reason": status["reason"]}
            )
    per_frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    failures_df = pd.DataFrame(failures, columns=["method", "video", "reason"])
    store = open_store(cfg.store, check_videos=False)
    video_meta = {v.video_id: v for v in selected_videos(store.videos(split=cfg.split), cfg)}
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
