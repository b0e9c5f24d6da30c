"""Find the sequence directories under a ReArt root and read each into one checked sequence.

A sequence is one sub-directory holding ``annotations/``: its frames (in file-name order), the
``urdf_metas.json`` entry it uses and the part grouping of its links.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from datasets.reart_errors import fail
from datasets.reart_frames import Frame, parse_frame
from datasets.reart_json import load_json
from datasets.reart_urdf import URDF_METAS, JointSpec, parse_joints, part_tree, urdf_entry

ANNOTATIONS = "annotations"
DEFAULT_FPS = 30.0
MAX_PARTS = 127
"""The most parts a store's int8 part id image holds."""


@dataclass(frozen=True, eq=False)
class Sequence:
    """One sequence, checked: it becomes one video.

    Attributes:
        name: the sequence directory's name (the video's instance id).
        directory: the sequence directory.
        frames: its frames, in file-name order (at least 2).
        urdf_path: the ``urdf_metas.json`` read.
        urdf_id: the frames' ``urdf_id`` (any JSON value), or None.
        category: lower case.
        joints: every joint, fixed ones included.
        part_roots: the root link of every part, in part order.
        part_of_link: the part index of every link.
        fps: frames per second.
    """

    name: str
    directory: Path
    frames: tuple[Frame, ...]
    urdf_path: Path
    urdf_id: object
    category: str
    joints: tuple[JointSpec, ...]
    part_roots: tuple[str, ...]
    part_of_link: dict[str, int]
    fps: float

    def link_track(self, name: str) -> np.ndarray:
        """(T, 4, 4) float64 camera_from_link of the link ``name`` over the sequence, metres."""
        return np.stack([f.link(name).camera_from_link for f in self.frames])


def sequence_dirs(root: Path) -> tuple[list[Path], list[str]]:
    """The sequence directories of ``root`` in name order, and the names of the other
    sub-directories (those without ``annotations/``)."""
    dirs, skipped = [], []
    for child in sorted(root.iterdir()):
        if not child.is_dir():
            continue
        if (child / ANNOTATIONS).is_dir():
            dirs.append(child)
        else:
            skipped.append(child.name)
    return dirs, skipped


def parse_sequence(seq_dir: Path, root: Path, cache: dict) -> Sequence:
    """Read and check the sequence directory ``seq_dir`` of the input directory ``root``.

    Args:
        seq_dir: the sequence directory.
        root: the input directory (shared ``urdf_metas.json``, ``camera_intrinsic.json``).
        cache: ``camera_intrinsic.json`` files read so far (shared by every sequence).
    """
    files = sorted((seq_dir / ANNOTATIONS).glob("*.json"))
    if len(files) < 2:
        fail(f"{seq_dir / ANNOTATIONS} holds {len(files)} frame JSON files; a video needs 2")
    frames = [parse_frame(f, seq_dir, root, cache) for f in files]
    _same(frames, "intrinsics", "camera (width, height or intrinsics)")
    _same(frames, "urdf_id", "instance's urdf_id")
    _same(frames, "fps", "fps")
    cats = {f.category for f in frames} - {None}
    if len(cats) > 1:
        fail(f"{seq_dir}: the frames name several categories ({', '.join(sorted(cats))})")
    for attr, what in (("timestamp", "timestamp"), ("camera_pose", "camera_pose")):
        given = [getattr(f, attr) is not None for f in frames]
        if any(given) and not all(given):
            missing = frames[given.index(False)].path
            fail(f"{missing} has no {what} although other frames of the sequence have one")
    stamps = [f.timestamp for f in frames]
    if stamps[0] is not None and np.any(np.diff(stamps) < 0):
        fail(f"{seq_dir}: the frames' timestamps decrease in file-name order")

    urdf_path = next((d / URDF_METAS for d in (seq_dir, root) if (d / URDF_METAS).is_file()), None)
    if urdf_path is None:
        fail(f"{seq_dir} has no {URDF_METAS}, and neither has {root}")
    entry = urdf_entry(urdf_path, load_json(urdf_path), frames[0].urdf_id)
    joints = parse_joints(urdf_path, entry, frames[0])
    part_roots, part_of_link = part_tree(urdf_path, joints, frames[0])
    if len(part_roots) > MAX_PARTS:
        fail(f"{urdf_path}: {len(part_roots)} parts, more than the store's {MAX_PARTS}")
    for frame in frames:
        have = {link.name for link in frame.links}
        for name in part_of_link:
            if name not in have:
                fail(f"{frame.path}: instances[0].links lacks link {name!r} (of {urdf_path})")
        for name in sorted(have - set(part_of_link)):
            fail(f"{frame.path}: instances[0].links names {name!r}, a link {urdf_path} lacks")
    category = next(iter(cats), None) or entry.get("category") or root.resolve().name
    if not isinstance(category, str) or not category:
        fail(f"{urdf_path}: category is not a name")
    return Sequence(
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


def _same(frames: list[Frame], attr: str, what: str) -> None:
    first = getattr(frames[0], attr)
    for frame in frames[1:]:
        if getattr(frame, attr) != first:
            fail(f"{frame.path}: the {what} differs from that of {frames[0].path}")
