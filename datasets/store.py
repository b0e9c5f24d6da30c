"""The Zarr (format 3) store: schema, atomic per-video writes, and a validating reader.

Layout::

    STORE/zarr.json                   root attributes: schema version, dataset, configuration,
                                      seed, package version, instance splits, planned videos
    STORE/videos/<video_id>/          one group per complete video (attributes: the object's
        obs/points     (T, N, 3) f4   kinematic description, camera, split, ...)
        obs/depth      (T, H, W) u2   depth in units of ``depth_unit_m`` (0 = no return)
        obs/mask       (T, H, W) b1   the object's instance mask
        obs/timestamps (T,)      f8   seconds
        gt/part_labels    (T, N)       u1  part index of every point
        gt/part_id_image  (T, H, W)    i1  part index per pixel, -1 background, K the support
        gt/poses          (T, K, 4, 4) f8  camera_from_part (PROTOCOL.md part frames)
        gt/extents        (T, K, 3)    f8  metres
        gt/joint_states   (T, J)       f8  radians or metres
        gt/camera_poses   (T, 4, 4)    f8  world_from_camera
        gt/object_pose    (4, 4)       f8  world_from_object
        gt/canonical_points (K, M, 3) f4  optional: part-frame surface points (``canonical_parts``)
    STORE/partial/<video_id>/         a video being written; renamed into videos/ when complete
    STORE/objects/<category>/<id>/    the PartNet-Mobility directories the videos were made from

Observation arrays (``obs``) and ground truth (``gt``) are separate groups, so a harness can hand
out the first without ever opening the second.
"""

from __future__ import annotations

import json
import os

import numpy as np
import zarr
from zarr.codecs import ZstdCodec

from datasets.checksums import (
    ALGORITHM_ATTRIBUTE,
    ALGORITHMS,
    ATTRIBUTE,
    CURRENT,
    ChecksumMismatch,
    verify,
    video_checksums,
)
from datasets.video_meta import VideoMeta
from infra.lock import lock_path
from infra.storage import Location

SCHEMA_VERSION = 2
"""2: every video carries a completion mark (VIDEO_COMPLETE); 1 had none."""
READABLE_VERSIONS = (1, 2)
"""Version 1 stores (local paths only, where the rename into videos/ was the only mark of a
complete video) are still read; new stores are written as version 2."""
DEPTH_UNIT_M = 1e-4
"""Stored depth is uint16 in tenths of a millimetre: 0.05 mm rounding, 6.5535 m range."""

# name -> (dtype, shape in terms of T, N, H, W, K, J)
OBS_ARRAYS = {
    "points": ("float32", ("T", "N", 3)),
    "depth": ("uint16", ("T", "H", "W")),
    "mask": ("bool", ("T", "H", "W")),
    "timestamps": ("float64", ("T",)),
}
OPTIONAL_GT_ARRAYS = {
    # per part, ground-truth surface points in the part frame (the privileged input
    # canonical_parts); stores written before it existed, and imported ones, lack it
    "canonical_points": ("float32", ("K", "M", 3)),
}
GT_ARRAYS = {
    "part_labels": ("uint8", ("T", "N")),
    "part_id_image": ("int8", ("T", "H", "W")),
    "poses": ("float64", ("T", "K", 4, 4)),
    "extents": ("float64", ("T", "K", 3)),
    "joint_states": ("float64", ("T", "J")),
    "camera_poses": ("float64", ("T", 4, 4)),
    "object_pose": ("float64", (4, 4)),
}
VIDEO_ATTRS = (
    "video_id",
    "category",
    "instance_id",
    "split",
    "n_frames",
    "n_points",
    "parts",
    "joints",
    "intrinsics",
    "fps",
    "depth_unit_m",
)


class StoreError(ValueError):
    """A store that cannot be used; the message is one sentence."""


COMPRESSORS = (ZstdCodec(level=1),)
"""How every array of a video is compressed: Zstandard at level 1 instead of zarr's default 3.
Writing a 100-frame video (every array and its checksums) takes 8.3 instead of 10.7 ms a frame
for ReArt-Videos, 6.5 instead of 7.0 for PM-Videos and 8.1 instead of 11.2 for RobotArm-Videos;
the video grows by 16%, 4% and 29% (median of 5 alternating writes of one quick-profile video
each, a 2-core AMD EPYC, 2026-12-21). The arrays read back are the same; readers decode whatever
codec a store names, so older stores stay readable."""


def _chunks(name: str, shape: tuple[int, ...]) -> tuple[int, ...]:
    # Ten frames per chunk: a third less write time than one image per chunk (fewer files), and
    # readers load a whole video's observations at once anyway.
    if name in ("points", "part_labels", "depth", "mask", "part_id_image"):
        return (min(shape[0], 10), *shape[1:])
    return shape


VIDEO_COMPLETE = "ppfbench_video_complete"
"""Attribute set on a video group once it is in place under ``videos/``. Locally the rename that
puts it there is atomic already; on object storage (where a rename is a copy) this mark, written
after the copy, is what tells a whole video from a half-copied one."""


def create_store(where: str | os.PathLike | Location, root_attrs: dict) -> zarr.Group:
    """Create a new, empty store (the location must not hold one)."""
    loc = Location.of(where)
    root = zarr.open_group(store=loc.zarr_store(), mode="w-", zarr_format=3)
    root.create_group("videos")
    root.create_group("partial")
    root.attrs.update({"ppfbench_schema": SCHEMA_VERSION, "complete": False, **root_attrs})
    return root


def clear_partial(where: str | os.PathLike | Location) -> None:
    """Remove every half-written video (left by an interrupted run), and every video group
    under ``videos/`` that lacks its completion mark (a copy interrupted on object storage)."""
    loc = Location.of(where)
    for child in (loc / "partial").children():
        if child.is_dir():
            child.remove()
    done = completed_videos(loc)
    for child in (loc / "videos").children():
        if child.is_dir() and child.name not in done:
            child.remove()


def write_video(
    where: str | os.PathLike | Location, video_id: str, attrs: dict, obs: dict, gt: dict
) -> None:
    """Write one video under ``partial/``, move it into ``videos/`` when complete, mark it.

    Args:
        where: the store.
        video_id: the group name.
        attrs: the video's attributes (JSON-serialisable).
        obs, gt: arrays by name, as in :data:`OBS_ARRAYS` and :data:`GT_ARRAYS`.
    """
    loc = Location.of(where)
    partial = loc / "partial" / video_id
    partial.remove()
    group = zarr.open_group(store=partial.zarr_store(), mode="w", zarr_format=3)
    optional = {n: spec for n, spec in OPTIONAL_GT_ARRAYS.items() if n in gt}
    typed = {
        sub: {name: np.asarray(arrays[name], dtype=dtype) for name, (dtype, _) in spec.items()}
        for sub, arrays, spec in (
            ("obs", obs, OBS_ARRAYS),
            ("gt", gt, {**GT_ARRAYS, **optional}),
        )
    }
    for sub, arrays in typed.items():
        g = group.create_group(sub)
        for name, data in arrays.items():
            dtype = data.dtype
            arr = g.create_array(
                name,
                shape=data.shape,
                chunks=_chunks(name, data.shape),
                dtype=dtype,
                fill_value=0,
                compressors=COMPRESSORS,
            )
            arr[...] = data
    sums = video_checksums(typed["obs"], typed["gt"], CURRENT)
    group.attrs.update({**attrs, ATTRIBUTE: sums, ALGORITHM_ATTRIBUTE: CURRENT})
    final = loc / "videos" / video_id
    final.remove()
    partial.move_to(final)
    zarr.open_group(store=final.zarr_store(), mode="r+", zarr_format=3).attrs[VIDEO_COMPLETE] = True


def is_ppfbench_store(where: str | os.PathLike | Location) -> bool:
    """Whether ``where`` holds a ppfbench store of any schema version (its root ``zarr.json``
    names one), complete or not: what ``--overwrite`` may replace."""
    root_meta = Location.of(where) / "zarr.json"
    if not root_meta.is_file():
        return False
    try:
        attrs = json.loads(root_meta.read_text()).get("attributes", {})
    except (ValueError, AttributeError):
        return False
    return isinstance(attrs, dict) and "ppfbench_schema" in attrs


def completed_videos(where: str | os.PathLike | Location) -> set[str]:
    """Names of the complete video groups of a store (those with their completion mark; in a
    version 1 store, every group under ``videos/``)."""
    loc = Location.of(where)
    root_meta = loc / "zarr.json"
    version = (
        json.loads(root_meta.read_text()).get("attributes", {}).get("ppfbench_schema")
        if root_meta.is_file()
        else SCHEMA_VERSION
    )
    out = set()
    for child in (loc / "videos").children():
        meta = child / "zarr.json"
        if meta.is_file():
            attrs = json.loads(meta.read_text()).get("attributes", {})
            if version == 1 or attrs.get(VIDEO_COMPLETE):
                out.add(child.name)
    return out


class Store:
    """A validated store, opened read-only. Use :func:`open_store`."""

    def __init__(self, location: Location, root: zarr.Group) -> None:
        self.path = location
        self._root = root
        self.attrs = dict(root.attrs)
        self._videos: dict[str, VideoMeta] = {}

    @property
    def video_ids(self) -> list[str]:
        """All videos in planning order."""
        return list(self.attrs["videos_planned"])

    def video(self, video_id: str) -> VideoMeta:
        """One video's metadata (read from the store once, then kept)."""
        if video_id not in self._videos:
            attrs = dict(self._root[f"videos/{video_id}"].attrs)
            self._videos[video_id] = VideoMeta.from_attrs(attrs)
        return self._videos[video_id]

    def videos(self, split: str | None = None, category: str | None = None) -> list[VideoMeta]:
        """The videos of a split and/or category, in planning order."""
        return [
            meta
            for meta in map(self.video, self.video_ids)
            if split in (None, meta.split) and category in (None, meta.category)
        ]

    def observations(self, video_id: str) -> zarr.Group:
        """The observation arrays of a video (``points``, ``depth``, ``mask``, ``timestamps``)."""
        return self._root[f"videos/{video_id}/obs"]

    def ground_truth(self, video_id: str) -> zarr.Group:
        """The ground-truth arrays of a video: for scoring and training, never for a tracker."""
        return self._root[f"videos/{video_id}/gt"]

    def read(self, video_id: str, name: str, frames: np.ndarray | None = None) -> np.ndarray:
        """Frames of one array, checked against the checksums written with the video.

        Args:
            video_id: the video.
            name: ``"obs/points"``, ``"gt/poses"``, ... (:data:`OBS_ARRAYS`, :data:`GT_ARRAYS`).
            frames: frame indices (default: the whole array).

        Raises:
            StoreError: the data cannot be read, or no longer matches its checksums.
        """
        where = f"{self.path}: video {video_id}"
        try:
            arr = self._root[f"videos/{video_id}/{name}"]
            if frames is None:
                data = arr[...]
            elif (run := _as_slice(frames)) is not None:
                data = arr[run]
            else:
                data = arr.get_orthogonal_selection((np.asarray(frames, dtype=np.int64),))
        except Exception as exc:  # zarr and its codecs raise many types for damaged chunks
            raise StoreError(f"{where}: {name} cannot be read ({type(exc).__name__})") from None
        meta = self.video(video_id)
        if meta.checksum_algorithm not in ALGORITHMS:  # a newer writer's digest
            raise StoreError(
                f"{where}: unknown checksum algorithm {meta.checksum_algorithm!r} (this version"
                f" knows {', '.join(ALGORITHMS)})"
            )
        try:
            verify(meta.checksums, name, data, frames, meta.checksum_algorithm)
        except ChecksumMismatch as exc:
            raise StoreError(f"{where}: {exc}: the data changed after it was written") from None
        return data

    def verify_data(self, video_id: str) -> None:
        """Read every array of a video and check it against its checksums.

        Raises:
            StoreError: in one sentence.
        """
        for group, spec in (("obs", OBS_ARRAYS), ("gt", GT_ARRAYS)):
            for name in spec:
                self.read(video_id, f"{group}/{name}")
        for name in OPTIONAL_GT_ARRAYS:
            if self.has(video_id, f"gt/{name}"):
                self.read(video_id, f"gt/{name}")

    def has(self, video_id: str, name: str) -> bool:
        """Whether a video holds an (optional) array, e.g. ``"gt/canonical_points"``."""
        return f"videos/{video_id}/{name}" in self._root

    def depth_m(self, video_id: str, frame: int) -> np.ndarray:
        """(H, W) float32 depth of one frame in metres (0 = no return)."""
        raw = self.observations(video_id)["depth"][frame]
        return raw.astype(np.float32) * np.float32(self.video(video_id).depth_unit_m)


def _as_slice(frames) -> slice | None:
    """The slice that selects ``frames`` (a non-empty run of indices with one positive step),
    else None. zarr reads a slice in about half the time of the same frames as an index list
    (30 frames of a 480 x 640 mask: 40 against 69 ms, 2-core AMD EPYC), which every
    evaluation job pays for each of its arrays."""
    idx = np.asarray(frames, dtype=np.int64)
    if idx.ndim != 1 or len(idx) == 0 or idx[0] < 0:
        return None
    step = int(idx[1] - idx[0]) if len(idx) > 1 else 1
    if step <= 0 or not np.array_equal(idx, idx[0] + step * np.arange(len(idx))):
        return None
    return slice(int(idx[0]), int(idx[-1]) + 1, step)


def _expected_shape(shape_spec: tuple, dims: dict) -> tuple[int, ...]:
    return tuple(dims[d] if isinstance(d, str) else d for d in shape_spec)


def _validate_video(root: zarr.Group, vid: str) -> None:
    if f"videos/{vid}" not in root:
        raise StoreError(
            f"video {vid} is planned but missing "
            "(run the generate command again to finish the store)"
        )
    group = root[f"videos/{vid}"]
    attrs = dict(group.attrs)
    if root.attrs["ppfbench_schema"] >= 2 and not attrs.get(VIDEO_COMPLETE):
        raise StoreError(
            f"video {vid} was not completely written "
            "(run the generate command again to finish the store)"
        )
    missing = [a for a in VIDEO_ATTRS if a not in attrs]
    if missing:
        raise StoreError(f"video {vid} lacks the attributes {', '.join(missing)}")
    intr = attrs["intrinsics"]
    dims = {
        "T": attrs["n_frames"],
        "N": attrs["n_points"],
        "H": intr["height"],
        "W": intr["width"],
        "K": len(attrs["parts"]),
        "J": len(attrs["joints"]),
    }
    optional = {f"gt/{n}" for n in OPTIONAL_GT_ARRAYS}
    specs = [(f"obs/{n}", v) for n, v in OBS_ARRAYS.items()]
    specs += [(f"gt/{n}", v) for n, v in {**GT_ARRAYS, **OPTIONAL_GT_ARRAYS}.items()]
    for key, (dtype, shape_spec) in specs:
        if key not in group:
            if key in optional:
                continue
            raise StoreError(f"video {vid} has no array {key}")
        arr = group[key]
        if key == "gt/canonical_points":
            dims["M"] = arr.shape[1] if len(arr.shape) == 3 else -1
        want = _expected_shape(shape_spec, dims)
        if tuple(arr.shape) != want or np.dtype(arr.dtype) != np.dtype(dtype):
            raise StoreError(
                f"video {vid} array {key} is {arr.dtype}{list(arr.shape)}, "
                f"expected {dtype}{list(want)}"
            )


def open_store(
    path: str | os.PathLike, require_complete: bool = True, check_videos: bool = True
) -> Store:
    """Open and validate a store.

    Checks the schema version, the root attributes, and (unless ``check_videos`` is false, for
    workers of a driver that has already checked them) for every planned video its group, its
    attributes and the shape and dtype of every array.

    Raises:
        StoreError: with one sentence saying what is wrong.
    """
    loc = Location.of(path)
    if not loc.exists():
        raise StoreError(f"{path} does not exist")
    if not (loc / "zarr.json").is_file():
        raise StoreError(f"{path} is not a Zarr store (it has no zarr.json)")
    try:
        root = zarr.open_group(store=loc.zarr_store(read_only=True), mode="r", zarr_format=3)
    except Exception as exc:  # zarr raises several types for a damaged store
        raise StoreError(f"{path} cannot be opened as a Zarr group: {exc}") from exc
    attrs = dict(root.attrs)
    version = attrs.get("ppfbench_schema")
    if version is None:
        raise StoreError(
            f"{path} is a Zarr store but not a ppfbench store (no ppfbench_schema attribute)"
        )
    if version not in READABLE_VERSIONS:
        readable = ", ".join(str(v) for v in READABLE_VERSIONS)
        raise StoreError(
            f"{path} has schema version {version}; this ppfbench reads versions {readable}"
        )
    for key in ("dataset", "config", "seed", "splits", "videos_planned", "package_version"):
        if key not in attrs:
            raise StoreError(f"{path} lacks the root attribute {key!r}")
    if require_complete and not attrs.get("complete"):
        done = len(completed_videos(loc))
        lock = lock_path(loc)
        advice = (
            f"a ppfbench run holds {lock}: wait for it to finish"
            if lock.exists()
            else "run the same generate command again to finish it"
        )
        raise StoreError(
            f"{path} is incomplete ({done} of {len(attrs['videos_planned'])} videos written); "
            f"{advice}"
        )
    try:
        for vid in attrs["videos_planned"] if check_videos else []:
            _validate_video(root, vid)
    except StoreError as exc:
        raise StoreError(f"{path}: {exc}") from None
    return Store(loc, root)
