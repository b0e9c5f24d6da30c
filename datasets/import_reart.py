"""Import annotated real RGB-D sequences (ReArt / AKB-48 annotation style) into a ppfbench store.

The real annotations come without the meshes the PROTOCOL.md part frames are defined by, so the
part boxes here are **estimates**: each part's box is the tight axis-aligned box, in the
canonical frame, of every observed point of the part in every frame (each frame's points moved
into the canonical frame by that frame's link transformation). A part seen from one side only
gets a box of what was seen; depth outliers inside a link's polygon (mixed pixels at edges)
inflate its box. The rest state is the first frame's joint state: the canonical frame is the
root link's frame in frame 0, and every joint state is relative to frame 0 (so it is 0 there).

Input layout (what is read; every other key and file is ignored)::

    ROOT/
      urdf_metas.json                  joints, shared by every sequence without its own
      camera_intrinsic.json            optional intrinsics fallback (Open3D layout, see below)
      <sequence>/                      one video per sub-directory holding annotations/
        urdf_metas.json                optional; replaces ROOT's for this sequence
        camera_intrinsic.json          optional; replaces ROOT's for this sequence
        annotations/<frame>.json       one per frame, in file-name order
        <depth PNGs>                   wherever the frames' depth_path say

Sub-directories of ROOT without ``annotations/`` are skipped (listed in the returned summary).

A frame's JSON (``annotations/000000.json``)::

    {
      "depth_path": "depth/000000.png",  # relative to the sequence directory, else to ROOT;
                                         # a 16-bit single-channel PNG, 0 = no depth
      "depth_scale": 0.001,              # optional: metres per depth unit (default millimetres)
      "color_path": "color/000000.png",  # optional, not read (the store holds no colour)
      "width": 640, "height": 480,       # must be the depth PNG's size
      "intrinsics": [[fx, 0, cx], [0, fy, cy], [0, 0, 1]],
      "timestamp": 0.033,                # optional seconds; in every frame or in none
      "fps": 30,                         # optional; 30 when no frame gives it
      "camera_pose": 4x4,                # optional world_from_camera (metres); every frame or
                                         # none (then identity); "world_from_camera" also read
      "instances": [{                    # exactly one: a sequence shows one object
        "category": "box",               # optional (also "category_name")
        "urdf_id": 3,                    # optional: picks the urdf_metas entry with this "id"
        "links": [{
          "link_name": "base_link",      # or "name"
          "transformation": 4x4,         # camera_from_link, metres, rigid
          "segmentation": [[x, y], ...]  # the link's visible region, see below
        }, ...]
      }]
    }

Intrinsics, first found of: ``intrinsics`` as a 3x3 list, a flat row-major list of 9, or an
object with ``fx``, ``fy``, ``cx``, ``cy``; top-level ``fx``, ``fy``, ``cx``, ``cy``; the
sequence's then ROOT's ``camera_intrinsic.json`` (Open3D: ``width``, ``height`` and
``intrinsic_matrix``, 9 numbers column-major). They must not change within a sequence; a non-zero
skew is refused. Pixel coordinates (intrinsics and polygons) follow OpenCV: the centre of pixel
(column u, row v) is at (u, v). ppfbench puts it at (u + 0.5, v + 0.5) (geometry/camera.py), so
the stored ``cx``, ``cy`` are the given ones plus 0.5.

Segmentation: one polygon ``[[x, y], ...]``, several ``[[[x, y], ...], ...]``, or COCO's flat
``[[x1, y1, x2, y2, ...], ...]`` (x = column, y = row, pixels). A link's region is the union of its
polygons, each filled even-odd; a pixel belongs to a polygon when its centre is inside. Where two
links' polygons overlap, the link listed later in ``links`` wins. The instance mask is the union
of all links' regions.

``urdf_metas.json``: ``{"urdf_metas": [entry, ...]}`` (ReArt), a list of entries, or one entry.
Empty entries are skipped. The entry used: the one whose ``id`` equals the instance's
``urdf_id``, else the only one. An entry (each list has one item per joint, ``j``)::

    joint_xyz      [[x, y, z], ...]   joint origin in the parent link's frame, metres (URDF)
    joint_rpy      [[r, p, y], ...]   joint origin rotation, radians, URDF fixed-axis rpy
    joint_types    ["revolute" | "continuous" | "prismatic" | "fixed" | 0 | 1, ...]
                                       (also "types"; codes: 0 revolute, 1 prismatic)
    joint_parents  [link, ...]        (also "parents") link names, or 0-based indices into
    joint_children [link, ...]        (also "children") "link_names", else into the links of
                                       the sequence's first frame
    joint_axis     [[x, y, z], ...]   optional (also "axis"): the axis in the joint frame;
                                       default the joint frame's x axis (URDF's default)
    joint_limits   [[lo, hi] | null, ...]  optional (also "limits"), radians / metres, in the
                                       URDF's joint coordinates
    joint_names    [name, ...]        optional (also "names"); default "joint_<j>"
    link_names     [name, ...]        optional, for integer parents / children
    category       name               optional, used when the frames name none

With no joints the object must have one link. Links joined by a fixed joint form one part (the
fixed joint must indeed hold them rigid). Part order: the root link's part, then the child part
of every moving joint in joint order; a part is named after its root link.

Joint state and axis: URDF semantics, child link frame = joint frame moved by the joint
(rotation by q about the axis, or translation q along it). The axis stored (in the parent part's
frame, as datasets/part_frames.py computes it) must agree within 10 degrees with the motion the
link transformations show, when they show enough of it; otherwise the input is refused (give
``joint_axis``). The joint state is read from the part poses as the scoring reads it
(metrics.joint_errors), relative to frame 0. ``lower`` / ``upper``: the given limits minus the
URDF state of frame 0 (read from the joint origin), widened to hold every observed state; without
limits, the observed range.

Everything is validated before anything is written, and the store is written to a temporary
directory beside ``out`` and renamed into place, so an input that fails (even while the depth is
decoded) leaves ``out`` as it was.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from dataclasses import dataclass
from itertools import product
from pathlib import Path

import numpy as np
from PIL import Image
from scipy.spatial.transform import Rotation

from datasets.part_frames import compute_part_frames
from datasets.partnet_loader import ArticulatedObject, Joint, Part
from datasets.render.base import MeshArrays
from datasets.sampling import sample_object_points
from datasets.splits import TEST_FRACTION, split_instances
from datasets.store import DEPTH_UNIT_M, create_store, write_video
from datasets.video import video_rng
from geometry.camera import Intrinsics, backproject
from geometry.joints import joint_state_from_poses
from geometry.rigid import apply, from_urdf_origin, invert, make_pose, orthonormalise

DATASET = "reart_real"
RENDERER = "real (imported)"
DEFAULT_FPS = 30.0
DEFAULT_DEPTH_SCALE_M = 1e-3
ANNOTATIONS = "annotations"
URDF_METAS = "urdf_metas.json"
CAMERA_INTRINSIC = "camera_intrinsic.json"
JOINT_TYPE_CODES = {0: "revolute", 1: "prismatic"}
AXIS_TOLERANCE_DEG = 10.0
"""Largest angle between the given joint axis and the axis the link transformations show."""
MIN_ROTATION_DEG = 5.0
MIN_TRANSLATION_M = 0.01
"""The axis is checked only when the joint moves at least this far in the sequence."""
FIXED_TOLERANCE_DEG = 2.0
FIXED_TOLERANCE_M = 0.01
"""How far the two links of a fixed joint may move relative to each other."""
_DEPTH_MODES = ("I;16", "I;16L", "I;16B", "I;16N", "I")


class ReartImportError(ValueError):
    """Input that cannot be imported; the message is one sentence naming the file and key."""


ImportError_ = ReartImportError


# --------------------------------------------------------------------------------- parsing


@dataclass(frozen=True, eq=False)
class _Link:
    name: str
    camera_from_link: np.ndarray
    polygons: tuple[np.ndarray, ...]


@dataclass(frozen=True, eq=False)
class _Frame:
    path: Path
    depth_path: Path
    depth_scale: float
    intrinsics: Intrinsics
    category: str | None
    urdf_id: object
    links: tuple[_Link, ...]
    timestamp: float | None
    camera_pose: np.ndarray | None
    fps: float | None

    def link(self, name: str) -> _Link:
        return next(link for link in self.links if link.name == name)


@dataclass(frozen=True, eq=False)
class _JointSpec:
    name: str
    type: str  # revolute, prismatic or fixed
    parent: str  # link names
    child: str
    origin: np.ndarray  # parent_link_from_joint
    axis: np.ndarray  # unit, joint frame
    limits: tuple[float, float] | None


@dataclass(frozen=True, eq=False)
class _Sequence:
    name: str
    directory: Path
    frames: tuple[_Frame, ...]
    urdf_path: Path
    urdf_id: object
    category: str
    joints: tuple[_JointSpec, ...]  # every joint, fixed ones included
    part_roots: tuple[str, ...]
    part_of_link: dict[str, int]
    fps: float


def _fail(message: str) -> None:
    raise ReartImportError(message)


def _load_json(path: Path):
    if not path.is_file():
        _fail(f"{path} does not exist")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        _fail(f"{path} is not valid JSON ({exc})")


def _first_key(data: dict, keys: tuple[str, ...]):
    for key in keys:
        if key in data:
            return key
    return None


def _number(value, path: Path, key: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        _fail(f"{path}: {key} is not a finite number")
    if positive and value <= 0:
        _fail(f"{path}: {key} must be positive")
    return float(value)


def _int(value, path: Path, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        _fail(f"{path}: {key} is not a positive integer")
    return int(value)


def _array(value, shape: tuple[int, ...], path: Path, key: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != shape or not np.all(np.isfinite(arr)):
        _fail(f"{path}: {key} is not a list of {'x'.join(map(str, shape))} finite numbers")
    return arr


def _rigid(value, path: Path, key: str) -> np.ndarray:
    m = _array(value, (4, 4), path, key)
    rot = m[:3, :3]
    if (
        np.abs(rot.T @ rot - np.eye(3)).max() > 1e-3
        or np.linalg.det(rot) <= 0
        or np.abs(m[3] - [0, 0, 0, 1]).max() > 1e-9
    ):
        _fail(f"{path}: {key} is not a rigid transform (rotation with determinant +1, 0 0 0 1)")
    return make_pose(orthonormalise(rot), m[:3, 3])


def _polygon(value, path: Path, key: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.ndim == 1 and len(arr) % 2 == 0:
        arr = arr.reshape(-1, 2)  # COCO's flat list
    if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or not np.all(np.isfinite(arr)):
        _fail(f"{path}: {key} is not a polygon of [x, y] pixel coordinates")
    if len(arr) < 3:
        _fail(f"{path}: {key} is a polygon of fewer than 3 vertices")
    return arr


def _polygons(value, path: Path, key: str) -> tuple[np.ndarray, ...]:
    if not isinstance(value, list) or not value:
        _fail(f"{path}: {key} is not a non-empty list of polygons")
    first = value[0]
    if isinstance(first, list) and len(first) == 2 and all(_is_number(v) for v in first):
        return (_polygon(value, path, key),)  # one polygon of [x, y] vertices
    return tuple(_polygon(p, path, f"{key}[{i}]") for i, p in enumerate(value))


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _intrinsics_from_matrix(k: np.ndarray, path: Path, key: str) -> tuple[float, ...]:
    if abs(k[0, 1]) > 1e-9 * abs(k[0, 0]) or np.abs(k[1:, 0]).max() > 0 or k[2, 1] != 0:
        _fail(f"{path}: {key} has a skew or is not an upper-triangular camera matrix")
    if k[2, 2] != 1:
        _fail(f"{path}: {key} has a last row other than 0 0 1")
    return k[0, 0], k[1, 1], k[0, 2], k[1, 2]


def _intrinsics(
    data: dict, path: Path, seq_dir: Path, root: Path, width: int, height: int, cache: dict
) -> Intrinsics:
    if "intrinsics" in data:
        value = data["intrinsics"]
        if isinstance(value, dict):
            fx, fy, cx, cy = (
                _number(value.get(k), path, f"intrinsics.{k}") for k in ("fx", "fy", "cx", "cy")
            )
        else:
            shape = (9,) if isinstance(value, list) and len(value) == 9 else (3, 3)
            k = _array(value, shape, path, "intrinsics").reshape(3, 3)
            fx, fy, cx, cy = _intrinsics_from_matrix(k, path, "intrinsics")
    elif all(k in data for k in ("fx", "fy", "cx", "cy")):
        fx, fy, cx, cy = (_number(data[k], path, k) for k in ("fx", "fy", "cx", "cy"))
    else:
        found = next(
            (d / CAMERA_INTRINSIC for d in (seq_dir, root) if (d / CAMERA_INTRINSIC).is_file()),
            None,
        )
        if found is None:
            _fail(
                f"{path} has no camera intrinsics (give 'intrinsics', or 'fx', 'fy', 'cx', 'cy', "
                f"or a {CAMERA_INTRINSIC})"
            )
        if found not in cache:
            cam = _load_json(found)
            if not isinstance(cam, dict) or "intrinsic_matrix" not in cam:
                _fail(f"{found} has no 'intrinsic_matrix'")
            k = _array(cam["intrinsic_matrix"], (9,), found, "intrinsic_matrix").reshape(3, 3).T
            size = (cam.get("width", width), cam.get("height", height))
            cache[found] = (_intrinsics_from_matrix(k, found, "intrinsic_matrix"), size)
        (fx, fy, cx, cy), size = cache[found]
        if size != (width, height):
            _fail(f"{found}: width and height {size} differ from {path}'s ({width}, {height})")
    if not (fx > 0 and fy > 0):
        _fail(f"{path}: the focal lengths fx and fy must be positive")
    return Intrinsics(width, height, float(fx), float(fy), float(cx) + 0.5, float(cy) + 0.5)


def _resolve(rel, path: Path, key: str, seq_dir: Path, root: Path) -> Path:
    if not isinstance(rel, str) or not rel:
        _fail(f"{path}: {key} is not a file path")
    for base in (seq_dir, root):
        candidate = base / rel
        if candidate.is_file():
            return candidate
    _fail(f"{path}: {key} {rel!r} names no file (looked in {seq_dir} and {root})")


def _check_depth_header(depth_path: Path, path: Path, width: int, height: int) -> None:
    try:
        with Image.open(depth_path) as img:
            size, mode = img.size, img.mode
    except (OSError, ValueError) as exc:
        _fail(f"{path}: depth_path {depth_path} cannot be read as an image ({exc})")
    if mode not in _DEPTH_MODES:
        _fail(f"{path}: depth_path {depth_path} is a {mode} image, not a 16-bit single channel")
    if size != (width, height):
        _fail(f"{path}: depth_path {depth_path} is {size[0]}x{size[1]}, not {width}x{height}")


def _parse_frame(path: Path, seq_dir: Path, root: Path, cache: dict) -> _Frame:
    data = _load_json(path)
    if not isinstance(data, dict):
        _fail(f"{path} does not hold a JSON object")
    for key in ("width", "height", "depth_path"):
        if key not in data:
            _fail(f"{path} has no {key!r}")
    width, height = _int(data["width"], path, "width"), _int(data["height"], path, "height")
    depth_path = _resolve(data["depth_path"], path, "depth_path", seq_dir, root)
    _check_depth_header(depth_path, path, width, height)
    depth_scale = DEFAULT_DEPTH_SCALE_M
    if "depth_scale" in data:
        depth_scale = _number(data["depth_scale"], path, "depth_scale", positive=True)
    intr = _intrinsics(data, path, seq_dir, root, width, height, cache)

    instances = data.get("instances")
    if not isinstance(instances, list) or len(instances) != 1 or not isinstance(instances[0], dict):
        n = len(instances) if isinstance(instances, list) else "no"
        _fail(f"{path}: 'instances' must list exactly one object, it has {n}")
    inst = instances[0]
    category = inst.get("category", inst.get("category_name"))
    if category is not None and (not isinstance(category, str) or not category):
        _fail(f"{path}: instances[0].category is not a name")
    if "links" not in inst:
        _fail(f"{path}: instances[0] has no 'links'")
    if not isinstance(inst["links"], list) or not inst["links"]:
        _fail(f"{path}: instances[0].links is not a non-empty list")
    links = []
    for i, link in enumerate(inst["links"]):
        where = f"instances[0].links[{i}]"
        if not isinstance(link, dict):
            _fail(f"{path}: {where} is not an object")
        name = link.get("link_name", link.get("name"))
        if not isinstance(name, str) or not name:
            _fail(f"{path}: {where} has no 'link_name' (or 'name')")
        for key in ("transformation", "segmentation"):
            if key not in link:
                _fail(f"{path}: {where} ({name}) has no {key!r}")
        links.append(
            _Link(
                name,
                _rigid(link["transformation"], path, f"{where}.transformation"),
                _polygons(link["segmentation"], path, f"{where}.segmentation"),
            )
        )
    names = [link.name for link in links]
    if len(set(names)) != len(names):
        _fail(f"{path}: instances[0].links names a link twice")

    timestamp = None
    if "timestamp" in data:
        timestamp = _number(data["timestamp"], path, "timestamp")
    pose_key = _first_key(data, ("camera_pose", "world_from_camera"))
    camera_pose = _rigid(data[pose_key], path, pose_key) if pose_key else None
    fps = _number(data["fps"], path, "fps", positive=True) if "fps" in data else None
    return _Frame(
        path, depth_path, depth_scale, intr, category, inst.get("urdf_id"), tuple(links),
        timestamp, camera_pose, fps,
    )  # fmt: skip


def _urdf_entry(path: Path, data, urdf_id) -> dict:
    if isinstance(data, dict) and "urdf_metas" in data:
        data = data["urdf_metas"]
    entries = data if isinstance(data, list) else [data]
    entries = [e for e in entries if e not in ([], {}, None)]
    if not all(isinstance(e, dict) for e in entries):
        _fail(f"{path}: every urdf_metas entry must be an object")
    if urdf_id is not None and any("id" in e for e in entries):
        match = [e for e in entries if e.get("id") == urdf_id]
        if len(match) != 1:
            _fail(f"{path} has {len(match)} entries with id {urdf_id!r} (the frames' urdf_id)")
        return match[0]
    if len(entries) != 1:
        _fail(f"{path} has {len(entries)} entries and the frames give no urdf_id to choose one")
    return entries[0]


def _joint_list(entry: dict, path: Path, keys: tuple[str, ...], n: int | None, required: bool):
    key = _first_key(entry, keys)
    if key is None:
        if required:
            _fail(f"{path} has no {keys[0]!r}")
        return None, None
    value = entry[key]
    if not isinstance(value, list) or (n is not None and len(value) != n):
        _fail(f"{path}: {key} is not a list of one item per joint ({n} joints)")
    return key, value


def _link_ref(value, key: str, j: int, path: Path, link_names: list[str]) -> str:
    if isinstance(value, str) and value:
        return value
    if isinstance(value, int) and not isinstance(value, bool):
        if 0 <= value < len(link_names):
            return link_names[value]
        _fail(f"{path}: {key}[{j}] = {value} is not an index of the {len(link_names)} links")
    _fail(f"{path}: {key}[{j}] is neither a link name nor a link index")


def _parse_joints(path: Path, entry: dict, first_frame: _Frame) -> list[_JointSpec]:
    key, xyz = _joint_list(entry, path, ("joint_xyz",), None, True)
    n = len(xyz)
    _, rpy = _joint_list(entry, path, ("joint_rpy",), n, True)
    tkey, types = _joint_list(entry, path, ("joint_types", "types"), n, True)
    pkey, parents = _joint_list(entry, path, ("joint_parents", "parents"), n, True)
    ckey, children = _joint_list(entry, path, ("joint_children", "children"), n, True)
    akey, axes = _joint_list(entry, path, ("joint_axis", "axis"), n, False)
    lkey, limits = _joint_list(entry, path, ("joint_limits", "limits"), n, False)
    nkey, names = _joint_list(entry, path, ("joint_names", "names"), n, False)
    link_names = entry.get("link_names")
    if link_names is None:
        link_names = [link.name for link in first_frame.links]
    elif not isinstance(link_names, list) or not all(isinstance(s, str) for s in link_names):
        _fail(f"{path}: link_names is not a list of names")
    joints = []
    for j in range(n):
        raw = types[j]
        if isinstance(raw, str) and raw.lower() in ("revolute", "continuous", "prismatic", "fixed"):
            jtype = "revolute" if raw.lower() == "continuous" else raw.lower()
        elif isinstance(raw, int) and not isinstance(raw, bool) and raw in JOINT_TYPE_CODES:
            jtype = JOINT_TYPE_CODES[raw]
        else:
            _fail(
                f"{path}: {tkey}[{j}] = {raw!r} is not revolute, continuous, prismatic, fixed, "
                "0 (revolute) or 1 (prismatic)"
            )
        axis = np.array([1.0, 0.0, 0.0])
        if axes is not None:
            axis = _array(axes[j], (3,), path, f"{akey}[{j}]")
            if np.linalg.norm(axis) < 1e-9:
                _fail(f"{path}: {akey}[{j}] is a zero vector")
            axis = axis / np.linalg.norm(axis)
        lim = None
        if limits is not None and limits[j] is not None:
            lo, hi = _array(limits[j], (2,), path, f"{lkey}[{j}]")
            if lo > hi:
                _fail(f"{path}: {lkey}[{j}] has lower > upper")
            lim = (float(lo), float(hi))
        name = f"joint_{j}"
        if names is not None:
            if not isinstance(names[j], str) or not names[j]:
                _fail(f"{path}: {nkey}[{j}] is not a name")
            name = names[j]
        joints.append(
            _JointSpec(
                name=name,
                type=jtype,
                parent=_link_ref(parents[j], pkey, j, path, link_names),
                child=_link_ref(children[j], ckey, j, path, link_names),
                origin=from_urdf_origin(
                    _array(xyz[j], (3,), path, f"{key}[{j}]"),
                    _array(rpy[j], (3,), path, f"joint_rpy[{j}]"),
                ),
                axis=axis,
                limits=lim,
            )
        )
    if len({jt.name for jt in joints}) != len(joints):
        _fail(f"{path}: two joints have the same name")
    return joints


def _tree(
    path: Path, joints: list[_JointSpec], first_frame: _Frame
) -> tuple[tuple[str, ...], dict[str, int]]:
    """Part roots in part order, and the part of every link."""
    if not joints:
        if len(first_frame.links) != 1:
            _fail(f"{path} has no joints but {first_frame.path} annotates several links")
        return (first_frame.links[0].name,), {first_frame.links[0].name: 0}
    parent_of: dict[str, _JointSpec] = {}
    for jt in joints:
        if jt.child in parent_of:
            _fail(f"{path}: link {jt.child!r} is the child of two joints")
        if jt.child == jt.parent:
            _fail(f"{path}: joint {jt.name!r} joins link {jt.child!r} to itself")
        parent_of[jt.child] = jt
    links = {jt.parent for jt in joints} | {jt.child for jt in joints}
    roots = sorted(links - set(parent_of))
    if len(roots) != 1:
        _fail(f"{path}: the joints form {len(roots)} trees (roots {roots}), not one")
    part_root = {roots[0]: roots[0]}
    queue = [roots[0]]
    while queue:
        link = queue.pop(0)
        for jt in joints:
            if jt.parent == link:
                part_root[jt.child] = part_root[link] if jt.type == "fixed" else jt.child
                queue.append(jt.child)
    if set(part_root) != links:
        _fail(f"{path}: the joints hold a cycle")
    order = (roots[0], *(jt.child for jt in joints if jt.type != "fixed"))
    index = {name: k for k, name in enumerate(order)}
    return order, {link: index[part_root[link]] for link in links}


def _sequence_dirs(root: Path) -> tuple[list[Path], list[str]]:
    dirs, skipped = [], []
    for child in sorted(root.iterdir()):
        if not child.is_dir():
            continue
        if (child / ANNOTATIONS).is_dir():
            dirs.append(child)
        else:
            skipped.append(child.name)
    return dirs, skipped


def _same(frames: list[_Frame], attr: str, what: str) -> None:
    first = getattr(frames[0], attr)
    for frame in frames[1:]:
        if getattr(frame, attr) != first:
            _fail(f"{frame.path}: the {what} differs from that of {frames[0].path}")


def _parse_sequence(seq_dir: Path, root: Path, cache: dict) -> _Sequence:
    files = sorted((seq_dir / ANNOTATIONS).glob("*.json"))
    if len(files) < 2:
        _fail(f"{seq_dir / ANNOTATIONS} holds {len(files)} frame JSON files; a video needs 2")
    frames = [_parse_frame(f, seq_dir, root, cache) for f in files]
    _same(frames, "intrinsics", "camera (width, height or intrinsics)")
    _same(frames, "urdf_id", "instance's urdf_id")
    _same(frames, "fps", "fps")
    cats = {f.category for f in frames} - {None}
    if len(cats) > 1:
        _fail(f"{seq_dir}: the frames name several categories ({', '.join(sorted(cats))})")
    for attr, what in (("timestamp", "timestamp"), ("camera_pose", "camera_pose")):
        given = [getattr(f, attr) is not None for f in frames]
        if any(given) and not all(given):
            missing = frames[given.index(False)].path
            _fail(f"{missing} has no {what} although other frames of the sequence have one")
    stamps = [f.timestamp for f in frames]
    if stamps[0] is not None and np.any(np.diff(stamps) < 0):
        _fail(f"{seq_dir}: the frames' timestamps decrease in file-name order")

    urdf_path = next((d / URDF_METAS for d in (seq_dir, root) if (d / URDF_METAS).is_file()), None)
    if urdf_path is None:
        _fail(f"{seq_dir} has no {URDF_METAS}, and neither has {root}")
    entry = _urdf_entry(urdf_path, _load_json(urdf_path), frames[0].urdf_id)
    joints = _parse_joints(urdf_path, entry, frames[0])
    part_roots, part_of_link = _tree(urdf_path, joints, frames[0])
    if len(part_roots) > 127:
        _fail(f"{urdf_path}: {len(part_roots)} parts, more than the store's 127")
    for frame in frames:
        have = {link.name for link in frame.links}
        for name in part_of_link:
            if name not in have:
                _fail(f"{frame.path}: instances[0].links lacks link {name!r} (of {urdf_path})")
        for name in sorted(have - set(part_of_link)):
            _fail(f"{frame.path}: instances[0].links names {name!r}, a link {urdf_path} lacks")
    category = next(iter(cats), None) or entry.get("category") or root.resolve().name
    if not isinstance(category, str) or not category:
        _fail(f"{urdf_path}: category is not a name")
    return _Sequence(
        name=seq_dir.name,
        directory=seq_dir,
        frames=tuple(frames),
        urdf_path=urdf_path,
        urdf_id=frames[0].urdf_id,
        category=category.lower(),
        joints=tuple(joints),
        part_roots=part_roots,
        part_of_link=part_of_link,
        fps=frames[0].fps or DEFAULT_FPS,
    )


# ------------------------------------------------------------------------------ kinematics


def _link_track(seq: _Sequence, name: str) -> np.ndarray:
    """(T, 4, 4) camera_from_link of one link over the sequence."""
    return np.stack([f.link(name).camera_from_link for f in seq.frames])


def _check_joint(seq: _Sequence, jt: _JointSpec) -> dict:
    """Check a joint against the link motion; returns what was measured."""
    rel = invert(_link_track(seq, jt.parent)) @ _link_track(seq, jt.child)  # parent_from_child
    motion = rel @ invert(rel[0])  # in the parent link's frame
    rotvec = Rotation.from_matrix(motion[:, :3, :3]).as_rotvec()
    angles = np.linalg.norm(rotvec, axis=1)
    shifts = np.linalg.norm(motion[:, :3, 3], axis=1)
    report: dict = {"joint": jt.name, "type": jt.type}
    if jt.type == "fixed":
        if np.degrees(angles.max()) > FIXED_TOLERANCE_DEG or (shifts.max() > FIXED_TOLERANCE_M):
            _fail(
                f"{seq.urdf_path}: joint {jt.name!r} is fixed, but in {seq.directory} link "
                f"{jt.child!r} moves {np.degrees(angles.max()):.1f} deg / {shifts.max():.3f} m "
                f"relative to {jt.parent!r}"
            )
        return report
    axis = jt.origin[:3, :3] @ jt.axis  # parent link frame
    t = int(np.argmax(angles if jt.type == "revolute" else shifts))
    moved = (
        np.degrees(angles[t]) >= MIN_ROTATION_DEG
        if jt.type == "revolute"
        else shifts[t] >= MIN_TRANSLATION_M
    )
    report["checked"] = bool(moved)
    if moved:
        seen = rotvec[t] / angles[t] if jt.type == "revolute" else motion[t, :3, 3] / shifts[t]
        off = float(np.degrees(np.arccos(np.clip(abs(seen @ axis), 0.0, 1.0))))
        report["axis_deviation_deg"] = off
        if off > AXIS_TOLERANCE_DEG:
            _fail(
                f"{seq.urdf_path}: the axis of joint {jt.name!r} is {off:.0f} deg from the "
                f"{'rotation' if jt.type == 'revolute' else 'translation'} that the link "
                f"transformations of {seq.directory} show (give joint_axis)"
            )
        if jt.type == "revolute":
            # M = Trans(p) R Trans(-p): how far the given axis line is from the one seen.
            rot, p = motion[t, :3, :3], jt.origin[:3, 3]
            residual = motion[t, :3, 3] - (np.eye(3) - rot) @ p
            residual -= (residual @ axis) * axis
            report["axis_point_offset_m"] = float(
                np.linalg.norm(residual) / (2 * np.sin(angles[t] / 2))
            )
    return report


def _urdf_state(jt: _JointSpec, rel0: np.ndarray) -> float:
    """The joint's state in URDF coordinates at frame 0 (parent_from_child = origin @ motion)."""
    return float(joint_state_from_poses(jt.origin, rel0, jt.type, jt.axis, np.zeros(3), np.eye(4)))


# -------------------------------------------------------------------------------- writing


def _fill_polygon(poly: np.ndarray, height: int, width: int) -> np.ndarray:
    """Even-odd fill of one polygon at pixel centres (u, v), OpenCV pixel coordinates."""
    mask = np.zeros((height, width), dtype=bool)
    x0, y0 = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    v_lo, v_hi = max(0, math.ceil(y0.min())), min(height - 1, math.floor(y0.max()))
    cols = np.arange(width, dtype=np.float64)
    for v in range(v_lo, v_hi + 1):
        crosses = (y0 <= v) != (y1 <= v)
        if not crosses.any():
            continue
        a, b, c, d = x0[crosses], y0[crosses], x1[crosses], y1[crosses]
        xs = np.sort(a + (v - b) * (c - a) / (d - b))
        mask[v] = np.searchsorted(xs, cols, side="right") % 2 == 1
    return mask


def _read_depth(frame: _Frame) -> tuple[np.ndarray, int]:
    """Depth in store units (uint16) and the number of pixels beyond the store's range."""
    try:
        with Image.open(frame.depth_path) as img:
            raw = np.asarray(img).astype(np.float64)
    except (OSError, ValueError) as exc:
        _fail(f"{frame.path}: depth_path {frame.depth_path} cannot be decoded ({exc})")
    units = np.round(raw * (frame.depth_scale / DEPTH_UNIT_M))
    beyond = units > np.iinfo(np.uint16).max
    units[beyond | (units < 0)] = 0
    return units.astype(np.uint16), int(beyond.sum())


def _box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(8, 3) corners of the axis-aligned box [lo, hi]."""
    return np.array(
        [[(lo, hi)[i][axis] for axis, i in enumerate(c)] for c in product((0, 1), repeat=3)]
    )


def _video(seq: _Sequence, n_points: int, seed: int, split: str, vid: str):
    frames, intr = seq.frames, seq.frames[0].intrinsics
    T, K, H, W = len(frames), len(seq.part_roots), intr.height, intr.width
    links = np.stack([_link_track(seq, name) for name in seq.part_roots], axis=1)  # (T, K, 4, 4)
    rest = invert(links[0, 0]) @ links[0]  # object_from_link at rest (frame 0)

    depth = np.zeros((T, H, W), np.uint16)
    part_image = np.full((T, H, W), -1, np.int8)
    lo, hi = np.full((K, 3), np.inf), np.full((K, 3), -np.inf)
    beyond = 0
    for t, frame in enumerate(frames):
        depth[t], n_beyond = _read_depth(frame)
        beyond += n_beyond
        for link in frame.links:  # a later link wins where polygons overlap
            region = np.zeros((H, W), dtype=bool)
            for poly in link.polygons:
                region |= _fill_polygon(poly, H, W)
            part_image[t][region] = seq.part_of_link[link.name]
        depth_m = depth[t].astype(np.float32) * np.float32(DEPTH_UNIT_M)
        for k in range(K):
            pixels = np.argwhere((part_image[t] == k) & (depth[t] > 0))
            if len(pixels):
                cam = backproject(depth_m, pixels, intr).astype(np.float64)
                canonical = apply(rest[k] @ invert(links[t, k]), cam)
                lo[k] = np.minimum(lo[k], canonical.min(axis=0))
                hi[k] = np.maximum(hi[k], canonical.max(axis=0))
    for k, name in enumerate(seq.part_roots):
        if not np.isfinite(lo[k]).all():
            _fail(f"{seq.directory}: part {name!r} has no pixel with depth in any frame")

    def parent_from_joint(jt: _JointSpec) -> np.ndarray:
        root = seq.part_roots[seq.part_of_link[jt.parent]]
        root_from_link = invert(_link_track(seq, root)[0]) @ _link_track(seq, jt.parent)[0]
        return root_from_link @ jt.origin

    moving = [jt for jt in seq.joints if jt.type != "fixed"]
    parts = tuple(
        Part(
            name,
            name,
            tuple(n for n in seq.part_of_link if seq.part_of_link[n] == k),
            MeshArrays(apply(invert(rest[k]), _box_corners(lo[k], hi[k])), np.zeros((0, 3), int)),
        )
        for k, name in enumerate(seq.part_roots)
    )
    joints = tuple(
        Joint(
            jt.name,
            jt.type,
            seq.part_of_link[jt.parent],
            seq.part_of_link[jt.child],
            parent_from_joint(jt),
            jt.axis,
            0.0,
            0.0,
        )  # fmt: skip
        for jt in moving
    )
    obj = ArticulatedObject(seq.category, seq.name, seq.directory, seq.urdf_path, parts, joints)
    pf = compute_part_frames(obj, rest)
    poses = links @ pf.link_from_part[None]

    states = np.zeros((T, len(moving)))
    described = []
    for j, (jt, joint) in enumerate(zip(moving, joints, strict=True)):
        p, c = joint.parent, joint.child
        rest_pc = invert(poses[0, p]) @ poses[0, c]
        states[:, j] = joint_state_from_poses(
            poses[:, p], poses[:, c], jt.type, pf.axis_direction[j], pf.axis_point[j], rest_pc
        )
        states[0, j] = 0.0  # exactly, by definition of the rest state
        lower, upper = float(states[:, j].min()), float(states[:, j].max())
        if jt.limits is not None:
            rel0 = invert(_link_track(seq, jt.parent)[0]) @ _link_track(seq, jt.child)[0]
            q0 = _urdf_state(jt, rel0)
            lower, upper = min(lower, jt.limits[0] - q0), max(upper, jt.limits[1] - q0)
        described.append(  # the keys of datasets.video.kinematic_description
            {
                "name": joint.name,
                "type": joint.type,
                "parent": p,
                "child": c,
                "axis_direction": [float(x) for x in pf.axis_direction[j]],
                "axis_point": [float(x) for x in pf.axis_point[j]],
                "lower": lower,
                "upper": upper,
            }
        )

    rng = video_rng(seed, seq.category, seq.name, 0)
    points = np.empty((T, n_points, 3), np.float32)
    labels = np.empty((T, n_points), np.uint8)
    for t, frame in enumerate(frames):
        depth_m = depth[t].astype(np.float32) * np.float32(DEPTH_UNIT_M)
        try:
            points[t], labels[t] = sample_object_points(
                depth_m, part_image[t], K, n_points, intr, rng
            )
        except ValueError as exc:
            _fail(f"{frame.path}: no pixel of the object's polygons has a depth ({exc})")

    stamps = [f.timestamp for f in frames]
    timestamps = np.array(stamps) if stamps[0] is not None else np.arange(T) / seq.fps
    camera_poses = (
        np.stack([f.camera_pose for f in frames])
        if frames[0].camera_pose is not None
        else np.broadcast_to(np.eye(4), (T, 4, 4))
    )
    attrs = {
        "video_id": vid,
        "category": seq.category,
        "instance_id": seq.name,
        "split": split,
        "video_index": 0,
        "n_frames": T,
        "n_points": n_points,
        "fps": seq.fps,
        "parts": list(seq.part_roots),
        "joints": described,
        "intrinsics": intr.to_dict(),
        "depth_unit_m": DEPTH_UNIT_M,
        "renderer": RENDERER,
        "source": {
            "format": "reart",
            "sequence": seq.name,
            "urdf_metas": str(seq.urdf_path.resolve()),
            "urdf_id": seq.urdf_id if isinstance(seq.urdf_id, int | str) else None,
        },
        "part_frames": "estimated: boxes of the observed points over all frames, rest = frame 0",
    }
    obs = {
        "points": points,
        "depth": depth,
        "mask": part_image >= 0,
        "timestamps": timestamps,
    }
    gt = {
        "part_labels": labels,
        "part_id_image": part_image,
        "poses": poses,
        "extents": np.broadcast_to(pf.extents, (T, K, 3)),
        "joint_states": states,
        "camera_poses": camera_poses,
        "object_pose": np.eye(4),
    }
    return attrs, obs, gt, beyond


def _package_version() -> str:
    from datasets.generate import package_version  # late: generate imports the whole pipeline

    return package_version()


def _video_id(category: str, sequence: str) -> str:
    return f"{category}-{sequence}-00"  # datasets.generate.video_id(category, sequence, 0)


def import_reart(
    root: Path,
    out: Path,
    n_points: int = 3072,
    seed: int = 0,
    test_fraction: float = TEST_FRACTION,
    overwrite: bool = False,
) -> dict:
    """Import every sequence under ``root`` as one video of a new store at ``out``.

    Args:
        root: the input directory (layout in the module docstring).
        out: the store to write (a local directory).
        n_points: points sampled per frame.
        seed: seeds the point sampling (per sequence, by category and sequence name).
        test_fraction: share of each category's sequences in the test split.
        overwrite: replace an existing ``out``.

    Returns:
        A summary: ``store``, ``videos`` (ids in order), ``frames``, ``skipped`` (sub-directories
        without annotations), ``depth_beyond_range_px`` (depth beyond the store's 6.5535 m,
        stored as 0) and ``joint_checks`` (per video, what the axis check measured).

    Raises:
        ReartImportError: input that cannot be imported (``out`` is then left as it was).
    """
    root, out = Path(root), Path(out)
    if isinstance(n_points, bool) or not isinstance(n_points, int) or n_points < 1:
        _fail(f"n_points must be a positive integer, not {n_points!r}")
    if not 0.0 <= test_fraction <= 1.0:
        _fail(f"test_fraction must lie in [0, 1], not {test_fraction!r}")
    if not root.is_dir():
        _fail(f"{root} is not a directory")
    if out.exists() and not overwrite:
        _fail(f"{out} exists; pass overwrite=True to replace it")
    if not out.parent.is_dir():
        _fail(f"cannot write {out}: {out.parent} is not a directory")

    seq_dirs, skipped = _sequence_dirs(root)
    if not seq_dirs:
        _fail(f"{root} has no sequence directory (a sub-directory holding {ANNOTATIONS}/)")
    cache: dict = {}
    sequences = [_parse_sequence(d, root, cache) for d in seq_dirs]
    checks = {
        _video_id(s.category, s.name): [_check_joint(s, jt) for jt in s.joints] for s in sequences
    }

    by_category: dict[str, list[str]] = {}
    for s in sequences:
        by_category.setdefault(s.category, []).append(s.name)
    splits = {c: split_instances(c, names, test_fraction) for c, names in by_category.items()}
    split_of = {(c, n): name for c, sp in splits.items() for name in sp for n in sp[name]}
    planned = [_video_id(s.category, s.name) for s in sequences]
    if len(set(planned)) != len(planned):
        _fail(f"{root}: two sequences give the same video id")

    tmp = out.parent / f".{out.name}.importing-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    beyond = 0
    try:
        store = create_store(
            tmp,
            {
                "dataset": DATASET,
                "config": {
                    "importer": "reart",
                    "root": str(root.resolve()),
                    "n_points": n_points,
                    "seed": seed,
                    "test_fraction": test_fraction,
                },
                "seed": seed,
                "package_version": _package_version(),
                "splits": splits,
                "videos_planned": planned,
            },
        )
        for s, vid in zip(sequences, planned, strict=True):
            attrs, obs, gt, n_beyond = _video(
                s, n_points, seed, split_of[(s.category, s.name)], vid
            )
            beyond += n_beyond
            write_video(tmp, vid, attrs, obs, gt)
        store.attrs["complete"] = True
        if out.is_dir():
            shutil.rmtree(out)
        elif out.exists():
            out.unlink()
        os.replace(tmp, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {
        "store": str(out),
        "videos": planned,
        "frames": sum(len(s.frames) for s in sequences),
        "skipped": skipped,
        "depth_beyond_range_px": beyond,
        "joint_checks": checks,
    }


__all__ = ["ImportError_", "ReartImportError", "import_reart"]
