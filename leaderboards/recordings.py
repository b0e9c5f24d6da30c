"""``ppfbench inspect``: Rerun recordings of scored videos, for looking at what went wrong.

One ``.rrd`` file per (method, video), named ``<method_slug>__<video>.rrd``. On the timeline
``frame`` (the frames the method was run on, so a ``--frame-stride`` run shows every S-th frame)
it holds, in the camera frame (the 3D view's world is the camera: OpenCV axes, x right, y down,
z forward)::

    world                      view coordinates (RDF), static
    world/camera               Pinhole at the origin (the store's intrinsics), static
    world/camera/depth         DepthImage, metres (meter=1.0)
    world/points               the observed point cloud, coloured by ground-truth part
    world/gt/<part>            ground-truth oriented box of a part (green)
    world/pred/<part>          the method's oriented box of a part (red)
    world/joints/<joint>       the ground-truth joint axis (an arrow through the axis point)
    errors/rot_deg/<part>      rotation error of a part, degrees (per_frame.parquet)
    errors/trans_cm/<part>     translation error of a part, centimetres

The part labels colour the points only here, after scoring: they are never a tracker's input.
A default blueprint puts the 3D view beside the error curves and the depth image.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

from datasets.store import Store, StoreError, open_store
from geometry.joints import part_joint_groups
from harness.results_io import (
    method_slug,
    read_json,
    read_npz,
    read_parquet,
    report_folder_problem,
)
from infra.storage import Location
from leaderboards.worst_videos import inspected_methods, select_worst, worst_of_each

APP_ID = "ppfbench"
TIMELINE = "frame"
GT_COLOR = (40, 200, 80)
PRED_COLOR = (230, 50, 50)
JOINT_COLOR = (250, 200, 30)
# Point and curve colours per part: no pure green or red, which mark the boxes.
PART_PALETTE = (
    (31, 119, 180),
    (255, 127, 14),
    (148, 103, 189),
    (23, 190, 207),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (127, 127, 127),
)
OTHER_COLOR = (90, 90, 90)


def _part_color(k: int) -> tuple[int, int, int]:
    return PART_PALETTE[k % len(PART_PALETTE)]


def recording_name(method: str, video: str) -> str:
    """The file name of the recording of one method on one video."""
    return f"{method_slug(method)}__{video}.rrd"


def _entity_names(names: list[str]) -> list[str]:
    """Entity path parts for part or joint names: safe characters, unique."""
    safe = [re.sub(r"[^A-Za-z0-9_-]+", "_", n) or "part" for n in names]
    return [s if safe.count(s) == 1 else f"{s}_{i}" for i, s in enumerate(safe)]


def _boxes(poses: np.ndarray, extents: np.ndarray) -> tuple[np.ndarray, ...]:
    """Centres, half sizes and xyzw quaternions (float32) of posed boxes; a mask of finite ones."""
    finite = np.isfinite(poses).all(axis=(-2, -1)) & np.isfinite(extents).all(axis=-1)
    centers = np.zeros((len(poses), 3), np.float32)
    quats = np.tile(np.array([0, 0, 0, 1], np.float32), (len(poses), 1))
    if finite.any():
        centers[finite] = poses[finite, :3, 3]
        quats[finite] = Rotation.from_matrix(poses[finite, :3, :3]).as_quat()
    half = (np.abs(np.where(finite[:, None], extents, 0.0)) / 2.0).astype(np.float32)
    return centers, half, quats, finite


def _log_boxes(
    rec: rr.RecordingStream,
    base: str,
    names: list[str],
    labels: list[str],
    poses: np.ndarray,
    extents: np.ndarray,
    color: tuple[int, int, int],
) -> None:
    centers, half, quats, finite = _boxes(poses, extents)
    for k, name in enumerate(names):
        if not finite[k]:
            rec.log(f"{base}/{name}", rr.Clear(recursive=False))
            continue
        rec.log(
            f"{base}/{name}",
            rr.Boxes3D(
                centers=centers[k : k + 1],
                half_sizes=half[k : k + 1],
                quaternions=[rr.Quaternion(xyzw=quats[k])],
                colors=[color],
                labels=[labels[k]],
                radii=[0.002],
            ),
        )


def _blueprint(fps: float | None) -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="camera frame",
                origin="/world",
                contents=["+ /world/**", "- /world/camera/depth"],
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(name="rotation error (deg)", origin="/errors/rot_deg"),
                rrb.TimeSeriesView(name="translation error (cm)", origin="/errors/trans_cm"),
                rrb.Spatial2DView(name="depth", origin="/world/camera"),
                row_shares=[1.0, 1.0, 1.2],
            ),
            column_shares=[3.0, 2.0],
        ),
        rrb.TimePanel(timeline=TIMELINE, fps=fps),
        collapse_panels=False,
    )


def _results_store(results: Location) -> Store:
    """The store of a results folder (the path in ``run.json``'s ``config.store``)."""
    try:
        store_path = read_json(results / "run.json")["config"]["store"]
    except (OSError, ValueError, KeyError, TypeError):
        raise ValueError(f"{results} has no readable run.json naming its store") from None
    try:
        return open_store(store_path, check_videos=False)
    except StoreError as exc:
        raise ValueError(f"the store of {results} cannot be opened: {exc}") from None


def _check_results(results: Location) -> None:
    if not results.is_dir():
        raise ValueError(f"{results} is not a directory")
    for name in ("run.json", "per_frame.parquet", "videos"):
        if not (results / name).exists():
            raise ValueError(
                f"{results} is not a results folder (it has no {name}; "
                "make one with ppfbench evaluate)"
            )


def record_video(results: Path, method: str, video: str, out: Path) -> Path:
    """Write the recording of one method on one video of a results folder; return its path.

    Raises:
        ValueError: the folder is not a results folder, or holds no predictions of the method
            on the video; ``out`` cannot be a folder.
    """
    results, out = Location.of(results), Path(out)
    _check_results(results)
    problem = report_folder_problem(out, [results])
    if problem:
        raise ValueError(problem)
    npz_path = results / "videos" / method_slug(method) / f"{video}.npz"
    if not npz_path.is_file():
        raise ValueError(f"{results} holds no predictions of {method} on {video}")
    store = _results_store(results)
    if video not in store.video_ids:
        raise ValueError(f"video {video} is not in the store {store.path}")
    per_frame = read_parquet(results / "per_frame.parquet")
    if not per_frame.empty:
        per_frame = per_frame[(per_frame["method"] == method) & (per_frame["video"] == video)]
    npz = read_npz(npz_path)
    frames = npz["frames"].astype(np.int64)
    pred_poses = npz["poses"]
    pred_extents = npz["extents"]

    meta = store.video(video)
    parts = list(meta.parts)
    joints = list(meta.joints)
    intr = meta.intrinsics
    part_ents = _entity_names(parts)
    joint_ents = _entity_names([j.name for j in joints])
    obs, gt = store.observations(video), store.ground_truth(video)
    gt_poses, gt_extents, labels_all = gt["poses"][:], gt["extents"][:], gt["part_labels"]
    gt_states = gt["joint_states"][:]
    groups = part_joint_groups([j.child for j in joints])
    slide_of = {turn: slide for slide, turn in (g for g in groups if len(g) == 2)}
    points_all = obs["points"]

    out.mkdir(parents=True, exist_ok=True)
    final = out / recording_name(method, video)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{final.stem}.", suffix=".rrd", dir=out)
    os.close(fd)
    tmp = Path(tmp_name)
    rec = rr.RecordingStream(APP_ID, recording_id=f"{method_slug(method)}__{video}")
    try:
        rec.set_log_time_enabled(False)  # one timeline, "frame": the files do not depend on when
        rec.save(tmp, default_blueprint=_blueprint(float(meta.fps or 0) or None))
        rec.send_recording_name(f"{method} on {video}")

        rec.log("world", rr.ViewCoordinates.RDF, static=True)
        rec.log(
            "world/camera",
            rr.Pinhole(
                focal_length=np.array([intr.fx, intr.fy], np.float32),
                principal_point=np.array([intr.cx, intr.cy], np.float32),
                width=int(intr.width),
                height=int(intr.height),
                camera_xyz=rr.ViewCoordinates.RDF,
                image_plane_distance=0.3,
            ),
            static=True,
        )
        for kind, unit_name in (("rot_deg", "deg"), ("trans_cm", "cm")):
            for k, ent in enumerate(part_ents):
                rec.log(
                    f"errors/{kind}/{ent}",
                    rr.SeriesLines(
                        colors=[_part_color(k)], names=[f"{parts[k]} ({unit_name})"], widths=[2.0]
                    ),
                    static=True,
                )
        arrow_len = float(max(np.nanmax(gt_extents[0]), 0.05))

        errors: dict[tuple[int, int], tuple[float, float]] = {}
        for row in per_frame[["frame", "part", "rot_err_deg", "trans_err_m"]].itertuples(
            index=False
        ):
            errors[(int(row.frame), int(row.part))] = (row.rot_err_deg, row.trans_err_m * 100.0)

        for i, t in enumerate(frames):
            t = int(t)
            rec.set_time(TIMELINE, sequence=t)
            points = np.asarray(points_all[t], np.float32)
            labels = np.asarray(labels_all[t], np.int64)
            colors = np.array(
                [_part_color(k) for k in range(len(parts))] + [OTHER_COLOR], np.uint8
            )[np.clip(labels, 0, len(parts))]
            rec.log("world/points", rr.Points3D(points, colors=colors, radii=[0.0015]))
            rec.log("world/camera/depth", rr.DepthImage(store.depth_m(video, t), meter=1.0))
            _log_boxes(rec, "world/gt", part_ents, parts, gt_poses[t], gt_extents[t], GT_COLOR)
            _log_boxes(
                rec,
                "world/pred",
                part_ents,
                [f"{p} (pred)" for p in parts],
                pred_poses[i],
                pred_extents[i],
                PRED_COLOR,
            )
            for j, (joint, ent) in enumerate(zip(joints, joint_ents, strict=True)):
                parent = gt_poses[t, int(joint.parent)]
                point = np.asarray(joint.axis_point, float)
                if j in slide_of:  # a slider+ part's turn: its point is given at the slide's rest
                    slide = joints[slide_of[j]]
                    q = gt_states[t, slide_of[j]] - np.clip(0.0, slide.lower, slide.upper)
                    point = point + q * np.asarray(slide.axis_direction, float)
                point = parent[:3, :3] @ point + parent[:3, 3]
                direction = parent[:3, :3] @ np.asarray(joint.axis_direction, float)
                direction = direction / max(np.linalg.norm(direction), 1e-12) * arrow_len
                rec.log(
                    f"world/joints/{ent}",
                    rr.Arrows3D(
                        origins=np.asarray([point - direction / 2], np.float32),
                        vectors=np.asarray([direction], np.float32),
                        colors=[JOINT_COLOR],
                        labels=[f"{joint.name} ({joint.type})"],
                        radii=[0.003],
                    ),
                )
            for k, ent in enumerate(part_ents):
                if (t, k) in errors:
                    rot, trans_cm = errors[(t, k)]
                    rec.log(f"errors/rot_deg/{ent}", rr.Scalars([float(rot)]))
                    rec.log(f"errors/trans_cm/{ent}", rr.Scalars([float(trans_cm)]))
        rec.flush()
        rec.disconnect()
        os.replace(tmp, final)
    except BaseException:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise
    return final


def inspect(
    results: Path,
    out: Path,
    worst: int = 3,
    video: str | None = None,
    method: str | None = None,
) -> list[Path]:
    """Write recordings of a results folder; return their paths.

    Without ``video``: the ``worst`` (method, video) pairs by mean rotation error (of ``method``
    only, when given). With ``video``: that video for every method that has predictions on it
    (or for ``method`` only).

    Raises:
        ValueError: with one sentence, for a folder that is not a results folder, an unknown
            method or video, or ``worst`` below 1.
    """
    results, out = Location.of(results), Path(out)
    _check_results(results)
    try:
        per_frame = read_parquet(results / "per_frame.parquet")
        config = read_json(results / "run.json")["config"]
    except (OSError, ValueError, KeyError, TypeError):
        raise ValueError(f"{results} is not a readable results folder") from None
    methods = [str(m) for m in config.get("methods", [])]
    if not methods and not per_frame.empty:
        methods = sorted(per_frame["method"].unique())
    if method is not None and method not in methods:
        raise ValueError(
            f"unknown method {method!r}; {results} holds {', '.join(methods) or 'no method'}"
        )
    chosen = [method] if method is not None else methods
    if video is None:
        if worst < 1:
            raise ValueError("--worst must be at least 1")
        pairs = select_worst(per_frame, worst, method)
        if not pairs:
            raise ValueError(f"{results} holds no scored video to record")
    else:
        have = {m: (results / "videos" / method_slug(m) / f"{video}.npz").is_file() for m in chosen}
        if not any(have.values()):
            known = sorted(per_frame["video"].unique()) if not per_frame.empty else []
            if method is not None and video in known:
                raise ValueError(f"{method} has no predictions on {video} (it failed there)")
            raise ValueError(
                f"unknown video {video!r}; {results} holds "
                f"{', '.join(known[:10]) or 'no video'}{' ...' if len(known) > 10 else ''}"
            )
        pairs = [(m, video) for m in chosen if have[m]]
    return [record_video(results, m, v, out) for m, v in pairs]


def record_worst_of_each(
    results: Path, out: Path, worst: int = 2, methods: tuple[str, ...] | None = None
) -> list[Path]:
    """Record the ``worst`` videos (by mean rotation error) of each method; return the paths.

    Args:
        results: a results folder.
        out: where the ``.rrd`` files go.
        worst: videos per method.
        methods: in recording order; ``None``: :func:`~leaderboards.worst_videos.inspected_methods`
            (the full configuration of each tracker in the methods table, PPF-Tracker first).
            Methods without scored videos in the folder are skipped.

    Raises:
        ValueError: ``results`` is not a results folder, or ``worst`` is below 1.
    """
    results, out = Location.of(results), Path(out)
    _check_results(results)
    if worst < 1:
        raise ValueError("--worst must be at least 1")
    per_frame = read_parquet(results / "per_frame.parquet")
    chosen = inspected_methods() if methods is None else methods
    pairs = worst_of_each(per_frame, chosen, worst)
    return [record_video(results, m, v, out) for m, v in pairs]


def _rerun_cli() -> list[str]:
    exe = Path(sys.executable).with_name("rerun")
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "rerun"]


def verify_recording(path: Path) -> None:
    """Check a recording with ``rerun rrd verify``.

    Raises:
        RuntimeError: the check fails; the message holds its output.
    """
    proc = subprocess.run(
        [*_rerun_cli(), "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "NO_COLOR": "1", "RUST_LOG_STYLE": "never"},
    )
    if proc.returncode != 0:
        output = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr).strip()
        raise RuntimeError(f"rerun rrd verify failed on {path}: {output}")
