"""Read one frame's annotation JSON (``<sequence>/annotations/<frame>.json``) of the ReArt layout.

What a frame holds and how each key is read is in :mod:`datasets.import_reart`'s docstring.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from datasets.reart_errors import fail
from datasets.reart_json import array, first_key, load_json, number, polygons, positive_int, rigid
from geometry.camera import Intrinsics

DEFAULT_DEPTH_SCALE_M = 1e-3
"""Metres per depth unit when a frame gives no ``depth_scale`` (millimetres)."""
CAMERA_INTRINSIC = "camera_intrinsic.json"
DEPTH_MODES = ("I;16", "I;16L", "I;16B", "I;16N", "I")
"""PIL modes of a 16-bit single-channel depth PNG."""


@dataclass(frozen=True, eq=False)
class Link:
    """One annotated link of a frame.

    Attributes:
        name: the link's name.
        camera_from_link: (4, 4) float64 rigid transform, metres.
        polygons: the link's visible region, (V, 2) float64 [x, y] pixel vertices per polygon
            (OpenCV pixel coordinates: pixel centres at integers).
    """

    name: str
    camera_from_link: np.ndarray
    polygons: tuple[np.ndarray, ...]


@dataclass(frozen=True, eq=False)
class Frame:
    """One frame's annotation, checked.

    Attributes:
        path: the frame's JSON file.
        depth_path: its depth PNG (16-bit, single channel; its size checked).
        depth_scale: metres per depth unit.
        intrinsics: the camera (ppfbench's pixel-centre convention: cx, cy + 0.5).
        category: the instance's category, or None.
        urdf_id: the instance's ``urdf_id`` (any JSON value), or None.
        links: the annotated links, in the file's order.
        timestamp: seconds, or None.
        camera_pose: (4, 4) float64 world_from_camera, metres, or None.
        fps: frames per second, or None.
    """

    path: Path
    depth_path: Path
    depth_scale: float
    intrinsics: Intrinsics
    category: str | None
    urdf_id: object
    links: tuple[Link, ...]
    timestamp: float | None
    camera_pose: np.ndarray | None
    fps: float | None

    def link(self, name: str) -> Link:
        """The link called ``name``."""
        return next(link for link in self.links if link.name == name)


def parse_frame(path: Path, seq_dir: Path, root: Path, cache: dict) -> Frame:
    """Read and check the frame JSON ``path`` of the sequence directory ``seq_dir`` under ``root``.

    Args:
        path: the frame's JSON file.
        seq_dir: its sequence directory (relative paths are looked up there, then in ``root``).
        root: the input directory.
        cache: ``camera_intrinsic.json`` files read so far (shared by every frame of an import).
    """
    data = load_json(path)
    if not isinstance(data, dict):
        fail(f"{path} does not hold a JSON object")
    for key in ("width", "height", "depth_path"):
        if key not in data:
            fail(f"{path} has no {key!r}")
    width = positive_int(data["width"], path, "width")
    height = positive_int(data["height"], path, "height")
    depth_path = _resolve(data["depth_path"], path, "depth_path", seq_dir, root)
    _check_depth_header(depth_path, path, width, height)
    depth_scale = DEFAULT_DEPTH_SCALE_M
    if "depth_scale" in data:
        depth_scale = number(data["depth_scale"], path, "depth_scale", positive=True)
    intr = _intrinsics(data, path, seq_dir, root, width, height, cache)

    instances = data.get("instances")
    if not isinstance(instances, list) or len(instances) != 1 or not isinstance(instances[0], dict):
        n = len(instances) if isinstance(instances, list) else "no"
        fail(f"{path}: 'instances' must list exactly one object, it has {n}")
    inst = instances[0]
    category = inst.get("category", inst.get("category_name"))
    if category is not None and (not isinstance(category, str) or not category):
        fail(f"{path}: instances[0].category is not a name")
    if "links" not in inst:
        fail(f"{path}: instances[0] has no 'links'")
    if not isinstance(inst["links"], list) or not inst["links"]:
        fail(f"{path}: instances[0].links is not a non-empty list")
    links = [
        _parse_link(link, path, f"instances[0].links[{i}]") for i, link in enumerate(inst["links"])
    ]
    names = [link.name for link in links]
    if len(set(names)) != len(names):
        fail(f"{path}: instances[0].links names a link twice")

    timestamp = None
    if "timestamp" in data:
        timestamp = number(data["timestamp"], path, "timestamp")
    pose_key = first_key(data, ("camera_pose", "world_from_camera"))
    camera_pose = rigid(data[pose_key], path, pose_key) if pose_key else None
    fps = number(data["fps"], path, "fps", positive=True) if "fps" in data else None
    return Frame(
        path, depth_path, depth_scale, intr, category, inst.get("urdf_id"), tuple(links),
        timestamp, camera_pose, fps,
    )  # fmt: skip


def _parse_link(link, path: Path, where: str) -> Link:
    if not isinstance(link, dict):
        fail(f"{path}: {where} is not an object")
    name = link.get("link_name", link.get("name"))
    if not isinstance(name, str) or not name:
        fail(f"{path}: {where} has no 'link_name' (or 'name')")
    for key in ("transformation", "segmentation"):
        if key not in link:
            fail(f"{path}: {where} ({name}) has no {key!r}")
    return Link(
        name,
        rigid(link["transformation"], path, f"{where}.transformation"),
        polygons(link["segmentation"], path, f"{where}.segmentation"),
    )


def _resolve(rel, path: Path, key: str, seq_dir: Path, root: Path) -> Path:
    if not isinstance(rel, str) or not rel:
        fail(f"{path}: {key} is not a file path")
    for base in (seq_dir, root):
        candidate = base / rel
        if candidate.is_file():
            return candidate
    fail(f"{path}: {key} {rel!r} names no file (looked in {seq_dir} and {root})")


def _check_depth_header(depth_path: Path, path: Path, width: int, height: int) -> None:
    try:
        with Image.open(depth_path) as img:
            size, mode = img.size, img.mode
    except (OSError, ValueError) as exc:
        fail(f"{path}: depth_path {depth_path} cannot be read as an image ({exc})")
    if mode not in DEPTH_MODES:
        fail(f"{path}: depth_path {depth_path} is a {mode} image, not a 16-bit single channel")
    if size != (width, height):
        fail(f"{path}: depth_path {depth_path} is {size[0]}x{size[1]}, not {width}x{height}")


def _intrinsics_from_matrix(k: np.ndarray, path: Path, key: str) -> tuple[float, ...]:
    if abs(k[0, 1]) > 1e-9 * abs(k[0, 0]) or np.abs(k[1:, 0]).max() > 0 or k[2, 1] != 0:
        fail(f"{path}: {key} has a skew or is not an upper-triangular camera matrix")
    if k[2, 2] != 1:
        fail(f"{path}: {key} has a last row other than 0 0 1")
    return k[0, 0], k[1, 1], k[0, 2], k[1, 2]


def _intrinsics(
    data: dict, path: Path, seq_dir: Path, root: Path, width: int, height: int, cache: dict
) -> Intrinsics:
    if "intrinsics" in data:
        value = data["intrinsics"]
        if isinstance(value, dict):
            fx, fy, cx, cy = (
                number(value.get(k), path, f"intrinsics.{k}") for k in ("fx", "fy", "cx", "cy")
            )
        else:
            shape = (9,) if isinstance(value, list) and len(value) == 9 else (3, 3)
            k = array(value, shape, path, "intrinsics").reshape(3, 3)
            fx, fy, cx, cy = _intrinsics_from_matrix(k, path, "intrinsics")
    elif all(k in data for k in ("fx", "fy", "cx", "cy")):
        fx, fy, cx, cy = (number(data[k], path, k) for k in ("fx", "fy", "cx", "cy"))
    else:
        found = next(
            (d / CAMERA_INTRINSIC for d in (seq_dir, root) if (d / CAMERA_INTRINSIC).is_file()),
            None,
        )
        if found is None:
            fail(
                f"{path} has no camera intrinsics (give 'intrinsics', or 'fx', 'fy', 'cx', 'cy', "
                f"or a {CAMERA_INTRINSIC})"
            )
        if found not in cache:
            cam = load_json(found)
            if not isinstance(cam, dict) or "intrinsic_matrix" not in cam:
                fail(f"{found} has no 'intrinsic_matrix'")
            k = array(cam["intrinsic_matrix"], (9,), found, "intrinsic_matrix").reshape(3, 3).T
            size = (cam.get("width", width), cam.get("height", height))
            cache[found] = (_intrinsics_from_matrix(k, found, "intrinsic_matrix"), size)
        (fx, fy, cx, cy), size = cache[found]
        if size != (width, height):
            fail(f"{found}: width and height {size} differ from {path}'s ({width}, {height})")
    if not (fx > 0 and fy > 0):
        fail(f"{path}: the focal lengths fx and fy must be positive")
    return Intrinsics(width, height, float(fx), float(fy), float(cx) + 0.5, float(cy) + 0.5)
