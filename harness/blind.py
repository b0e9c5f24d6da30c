"""Blind evaluation: a split handed out without its ground truth, and predictions made anywhere
scored like ``evaluate``'s (docs/RESULTS.md "Blind evaluation").

``export_observations`` writes an observations-only Zarr store: per video exactly what a tracker
gets (the observation arrays, the perturbed initial state, the perturbed joint axes, the
kinematic tree's structure, the camera), and no ground truth, generator configuration or seed.
``score_predictions`` reads per-video ``.npz`` predictions (``frames``, ``poses``, ``extents``, as
in a results folder), checks them as the harness checks a tracker's answers and writes a results
folder that ``leaderboard`` reads.
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import numpy as np
import zarr

from datasets.store import Store, StoreError, open_store
from harness.episode import EpisodeResult, InvalidOutput, check_estimates, initial_state
from harness.results_io import (
    ResultsFileError,
    method_slug,
    out_folder_problem,
    read_npz,
    write_json,
    write_npz,
    write_parquet,
)
from harness.runner import (
    EvalConfig,
    EvalJob,
    EvaluationError,
    checked_videos,
    finalise,
    prepare_out,
)
from harness.scoring import score_episode
from infra.lock import LockedError, exclusive
from infra.storage import Location
from trackers.protocol import PartEstimates

EXPORT_SCHEMA = 1
"""Version of the observations-only layout (root attribute ``ppfbench_observations``)."""


def export_observations(store_path: str | os.PathLike, split: str, out: str | os.PathLike) -> int:
    """Write the observations-only copy of a split; returns the number of videos.

    Raises:
        EvaluationError: a store that cannot be read, an unknown split, an existing ``out``.
    """
    try:
        store = open_store(store_path)
    except StoreError as exc:
        raise EvaluationError(str(exc)) from None
    videos = store.videos(split=split)
    if not videos:
        raise EvaluationError(f"{store_path} has no {split} videos")
    out = Path(out)
    if out.exists():
        raise EvaluationError(f"{out} exists; remove it or choose another folder")
    partial = out.with_name(out.name + ".partial")
    shutil.rmtree(partial, ignore_errors=True)
    root = zarr.open_group(str(partial), mode="w", zarr_format=3)
    root.attrs.update(
        {
            "ppfbench_observations": EXPORT_SCHEMA,
            "dataset": store.attrs["dataset"],
            "split": split,
            "videos": [v.video_id for v in videos],
        }
    )
    for meta in videos:
        vid = meta.video_id
        group = root.create_group(f"videos/{vid}")
        group.attrs.update(
            {
                "video_id": vid,
                "category": meta.category,
                "n_frames": meta.n_frames,
                "fps": meta.fps,
                "parts": list(meta.parts),
                "joints": [
                    {"name": j.name, "type": j.type, "parent": j.parent, "child": j.child}
                    for j in meta.joints
                ],
                "intrinsics": meta.intrinsics.to_dict(),
                "depth_unit_m": meta.depth_unit_m,
            }
        )
        for name in ("points", "depth", "mask", "timestamps"):
            data = store.read(vid, f"obs/{name}")
            group.create_array(f"obs/{name}", data=data)
        init = initial_state(store, vid)
        for name, data in (
            ("poses", init.poses),
            ("extents", init.extents),
            ("axis_directions", init.axis_directions),
            ("axis_points", init.axis_points),
        ):
            group.create_array(f"init/{name}", data=np.ascontiguousarray(data))
    partial.rename(out)
    return len(videos)


def _read_predictions(path: Path) -> tuple[dict | None, str | None]:
    """One video's prediction arrays, or ``None`` and why there are none: no file, or a file
    that is not an ``.npz`` of plain arrays (cut short, not a zip, pickled objects)."""
    if not path.is_file():
        return None, "no prediction file"
    try:
        return read_npz(path), None
    except ResultsFileError:  # named, not with this machine's path (failures.csv is shown)
        return None, f"{path.name} is not a readable npz file"


def _predicted(
    store: Store, vid: str, pred: dict | None, frame_stride: int, missing: str | None = None
) -> EpisodeResult:
    """An EpisodeResult from one video's predictions (``None``: none, for the reason
    ``missing``), checked as a tracker's answers are; from an invalid frame on, the last valid
    answer is held and the video failed (PROTOCOL.md "Failures")."""
    meta = store.video(vid)
    init = initial_state(store, vid)
    frames = np.arange(0, meta.n_frames, frame_stride, dtype=np.int64)
    poses = np.empty((len(frames), meta.n_parts, 4, 4))
    extents = np.empty((len(frames), meta.n_parts, 3))
    poses[:], extents[:] = init.poses, init.extents
    failed_at, failure = None, None
    if pred is None:
        failed_at, failure = 1, missing or "no prediction file"
    elif any(key not in pred for key in ("frames", "poses", "extents")):
        failed_at, failure = 1, "the predictions lack frames, poses or extents"
    elif not np.array_equal(np.asarray(pred["frames"]), frames):
        failed_at, failure = 1, f"frames must be 0, {frame_stride}, ... up to {meta.n_frames - 1}"
    else:
        for i in range(1, len(frames)):
            try:
                est = PartEstimates(np.asarray(pred["poses"][i]), np.asarray(pred["extents"][i]))
                poses[i], extents[i] = check_estimates(est, meta.n_parts)
            except (InvalidOutput, IndexError, ValueError) as exc:
                failed_at, failure = i, f"frame {frames[i]}: {type(exc).__name__}: {exc}"
                poses[i:], extents[i:] = poses[i - 1], extents[i - 1]
                break
    step_ns = np.zeros(len(frames), dtype=np.int64)
    return EpisodeResult(
        frames, poses, extents, step_ns, init, 0, frozenset(), failed_at, failure, timed=False
    )


def score_predictions(
    store_path: str | os.PathLike,
    predictions: str | os.PathLike,
    out: str | os.PathLike,
    split: str = "test",
    frame_stride: int = 1,
    overwrite: bool = False,
) -> None:
    """Score ``predictions/<method_slug>/<video>.npz`` for every method folder found.

    A video without a readable prediction file is a failed video (its initial state held,
    every part lost), as in ``evaluate``. The request is checked, and every prediction read
    and checked, before anything is written; a folder this call made is removed again if it
    fails.

    Raises:
        EvaluationError: a store or predictions folder that cannot be used, an unknown split
            or one without videos, a stride below 1, an ``out`` that cannot be a folder.
    """
    try:
        store = open_store(store_path)
    except StoreError as exc:
        raise EvaluationError(str(exc)) from None
    pred_dir = Path(predictions)
    if not pred_dir.is_dir():
        what = "is not a folder" if pred_dir.exists() else "does not exist"
        raise EvaluationError(f"the predictions folder {predictions} {what}")
    # a hidden folder (.git, .ipynb_checkpoints) is no method's
    methods = sorted(p.name for p in pred_dir.iterdir() if p.is_dir() and p.name[0] != ".")
    commas = [m for m in methods if "," in m]
    if commas:
        raise EvaluationError(
            f"{pred_dir / commas[0]}: a method folder's name may hold no comma (method lists "
            "are split at commas)"
        )
    if not methods:
        raise EvaluationError(f"{predictions} holds no method folder (METHOD/VIDEO.npz)")
    cfg = EvalConfig(
        store=str(Location.of(store_path)),
        methods=tuple(m.replace("__", "/") for m in methods),
        split=split,
        frame_stride=frame_stride,
    )
    videos = [v.video_id for v in checked_videos(store, cfg)]
    out = Location.of(out)
    problem = out_folder_problem(out)
    if problem:
        raise EvaluationError(problem)
    try:
        with exclusive(out, "scoring"):
            _score_locked(store, cfg, pred_dir, videos, out, overwrite)
    except LockedError as exc:
        raise EvaluationError(str(exc)) from None


def _score_locked(store, cfg, pred_dir, videos, out, overwrite) -> None:
    start = time.monotonic()
    results = {}  # every prediction read and checked before the folder is touched
    for method in cfg.methods:
        for vid in videos:
            pred, missing = _read_predictions(pred_dir / method_slug(method) / f"{vid}.npz")
            results[method, vid] = _predicted(store, vid, pred, cfg.frame_stride, missing)
    made = not out.exists()
    try:
        prepare_out(out, cfg, overwrite, {"the predictions folder": Location.of(pred_dir)})
        jobs = [_write_scored(store, cfg, out, m, vid, r) for (m, vid), r in results.items()]
        wall = {"wall_s": round(time.monotonic() - start, 1)}
        finalise(out, cfg, jobs, 1, "ppfbench score", wall)
    except BaseException:
        if made:  # no half-written folder of this call's left behind
            out.remove()
        raise


def _write_scored(
    store: Store, cfg: EvalConfig, out: Location, method: str, vid: str, result: EpisodeResult
) -> EvalJob:
    """Write one video's files of a results folder (``videos/<method_slug>/<video>.*``) as an
    evaluation job would; return that job."""
    base = out / "videos" / method_slug(method)
    write_npz(
        base / f"{vid}.npz",
        frames=result.frames,
        poses=result.poses,
        extents=result.extents,
        step_ns=result.step_ns,
    )
    write_parquet(base / f"{vid}.parquet", score_episode(store, vid, method, False, result))
    status = {
        "status": "ok" if result.failure is None else "failed",
        "method": method,
        "video": vid,
        "privileged": False,
        "reset_ms": 0.0,
    }
    if result.failure is not None:
        status["reason"] = result.failure
        status["failed_at_frame"] = int(result.frames[result.failed_at])
    write_json(base / f"{vid}.json", status)
    return EvalJob(cfg.store, vid, method, str(out), cfg.frame_stride)
